//! The papers' experiments as data: each experiment runs, measures and compares with the
//! published numbers. `strata reproduce` runs every entry of [`experiments`].

mod check;
mod epsac_study;
mod experiment;
mod lexicographic;
mod model_checks;

pub use check::Check;
pub use experiment::{Experiment, ExperimentResult};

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
        lexicographic::TWO_INPUTS,
        epsac_study::PREDICTION_MATRIX,
        epsac_study::ROBOT,
        epsac_study::CSTR,
    ]
}
