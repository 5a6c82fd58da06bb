//! The papers' experiments as data: each experiment runs, measures and compares with the
//! published numbers. `strata reproduce` runs every entry of [`experiments`].

mod check;
mod ekf_study;
mod epsac_g_vectors;
mod epsac_moving;
mod epsac_study;
mod equations_equivalence;
mod experiment;
mod lexicographic;
mod model_checks;
mod nmpc_study;
mod scenario_runs;
mod scenarios_solved;
mod study_problems;
mod two_tank_problem;
mod unseen_plants;

pub use crate::sim::{UnsolvedSteps, counts_as_solved};
pub use check::{Check, Source, SourceKind, passes};
pub use experiment::{Experiment, ExperimentResult};
pub use scenarios_solved::scenario_description;
// Checks as functions of the runs they measure, so that a corrupted run can be shown to fail
// them (tests/check_mutations.rs).
pub use epsac_study::segment_checks;
pub use nmpc_study::first_move_check;
pub use scenarios_solved::solved_check;
pub use study_problems::{CSTR_OPERATING_INPUT, CSTR_OPERATING_STATE, cstr_bounds, robot_bounds};
pub use two_tank_problem::{two_tank_bounds, two_tank_goals, two_tank_order_a, two_tank_order_b};
pub use unseen_plants::setpoint_checks;

/// The experiments whose id contains `only` (all without it); every id when none does.
pub fn select_experiments(only: Option<&str>) -> Result<Vec<Experiment>, Vec<&'static str>> {
    let registry = experiments();
    let list: Vec<Experiment> = registry
        .iter()
        .filter(|e| only.is_none_or(|o| e.id.contains(o)))
        .copied()
        .collect();
    if list.is_empty() {
        return Err(registry.iter().map(|e| e.id).collect());
    }
    Ok(list)
}

/// Every registered experiment, in report order.
pub fn experiments() -> Vec<Experiment> {
    vec![
        model_checks::CSTR,
        model_checks::TWO_TANK,
        model_checks::ROBOT,
        lexicographic::ORDERS,
        lexicographic::HORIZON_ONE,
        lexicographic::UNMEETABLE,
        lexicographic::SETPOINTS,
        lexicographic::GA_VERSUS_GRID,
        lexicographic::EXACT_LEVELS,
        lexicographic::TWO_INPUTS,
        epsac_g_vectors::PREDICTION_MATRIX,
        epsac_study::ROBOT,
        epsac_study::CSTR,
        nmpc_study::ROBOT,
        nmpc_study::CSTR_SETPOINT,
        nmpc_study::CSTR_FIG2,
        ekf_study::CSTR_EKF,
        ekf_study::CSTR_CAMPAIGN,
        ekf_study::CSTR_CAMPAIGN_NMPC,
        equations_equivalence::EQUIVALENCE,
        unseen_plants::UNSEEN_PLANTS,
        scenarios_solved::SCENARIOS_SOLVED,
    ]
}
