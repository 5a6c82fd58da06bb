//! Every shipped scenario ends every step with a status that counts as solved, unless its
//! experiment expects otherwise (the chapter's scenarios whose published behaviour includes
//! samples with no feasible candidate).
//!
//! A step counts as solved when its status is `solved` (the optimiser converged) or `open`
//! (the controller holds or schedules inputs and optimises nothing). Every other status
//! (`max_iterations`, `not_converged`, `no_feasible_candidate`, `infeasible`,
//! `numerical_failure`, `out_of_time`, `degraded_estimate`) is unsolved: the input applied is
//! a fallback, a last iterate or computed on a degraded estimate.

use super::{Check, Experiment, ExperimentResult};
use crate::scenario::Scenario;
use crate::sim::UnsolvedSteps;
use crate::strata_error::StrataError;

/// The experiment.
pub(super) const SCENARIOS_SOLVED: Experiment = Experiment {
    id: "scenarios-solved",
    title: "Every shipped scenario solves every step (statuses solved or open)",
    run,
};

/// Every scenario file under `scenarios/`, with its path relative to that directory (the
/// campaigns `cstr/*_sweep.toml` are many runs each: experiment `ekf-cstr-campaign`).
const SCENARIOS: [(&str, &str); 41] = [
    (
        "cstr/epsac_fig2.toml",
        include_str!("../../../../scenarios/cstr/epsac_fig2.toml"),
    ),
    (
        "cstr/hold_disturbances.toml",
        include_str!("../../../../scenarios/cstr/hold_disturbances.toml"),
    ),
    (
        "cstr/lmga_two_inputs.toml",
        include_str!("../../../../scenarios/cstr/lmga_two_inputs.toml"),
    ),
    (
        "cstr/lmga_two_inputs_prioritised.toml",
        include_str!("../../../../scenarios/cstr/lmga_two_inputs_prioritised.toml"),
    ),
    (
        "robot/epsac_setpoint.toml",
        include_str!("../../../../scenarios/robot/epsac_setpoint.toml"),
    ),
    (
        "robot/epsac_setpoint_r027.toml",
        include_str!("../../../../scenarios/robot/epsac_setpoint_r027.toml"),
    ),
    (
        "robot/open_loop.toml",
        include_str!("../../../../scenarios/robot/open_loop.toml"),
    ),
    (
        "two_tank/fig05.toml",
        include_str!("../../../../scenarios/two_tank/fig05.toml"),
    ),
    (
        "two_tank/fig05_sequential.toml",
        include_str!("../../../../scenarios/two_tank/fig05_sequential.toml"),
    ),
    (
        "two_tank/fig06.toml",
        include_str!("../../../../scenarios/two_tank/fig06.toml"),
    ),
    (
        "two_tank/fig06_grid.toml",
        include_str!("../../../../scenarios/two_tank/fig06_grid.toml"),
    ),
    (
        "two_tank/fig07.toml",
        include_str!("../../../../scenarios/two_tank/fig07.toml"),
    ),
    (
        "two_tank/fig07_sequential.toml",
        include_str!("../../../../scenarios/two_tank/fig07_sequential.toml"),
    ),
    (
        "two_tank/fig08.toml",
        include_str!("../../../../scenarios/two_tank/fig08.toml"),
    ),
    (
        "two_tank/fig08_grid.toml",
        include_str!("../../../../scenarios/two_tank/fig08_grid.toml"),
    ),
    (
        "two_tank/fig09.toml",
        include_str!("../../../../scenarios/two_tank/fig09.toml"),
    ),
    (
        "two_tank/fig10.toml",
        include_str!("../../../../scenarios/two_tank/fig10.toml"),
    ),
    (
        "two_tank/fig11.toml",
        include_str!("../../../../scenarios/two_tank/fig11.toml"),
    ),
    (
        "two_tank/fig12.toml",
        include_str!("../../../../scenarios/two_tank/fig12.toml"),
    ),
    (
        "two_tank/fig13.toml",
        include_str!("../../../../scenarios/two_tank/fig13.toml"),
    ),
    (
        "two_tank/fig14.toml",
        include_str!("../../../../scenarios/two_tank/fig14.toml"),
    ),
    (
        "two_tank/fig15.toml",
        include_str!("../../../../scenarios/two_tank/fig15.toml"),
    ),
    (
        "two_tank/fig16.toml",
        include_str!("../../../../scenarios/two_tank/fig16.toml"),
    ),
    (
        "two_tank/fig16_weight_exponent.toml",
        include_str!("../../../../scenarios/two_tank/fig16_weight_exponent.toml"),
    ),
    (
        "two_tank/open_loop.toml",
        include_str!("../../../../scenarios/two_tank/open_loop.toml"),
    ),
    (
        "unseen/chemostat_epsac.toml",
        include_str!("../../../../scenarios/unseen/chemostat_epsac.toml"),
    ),
    (
        "unseen/chemostat_lmga.toml",
        include_str!("../../../../scenarios/unseen/chemostat_lmga.toml"),
    ),
    (
        "unseen/exothermic_cstr_epsac.toml",
        include_str!("../../../../scenarios/unseen/exothermic_cstr_epsac.toml"),
    ),
    (
        "unseen/exothermic_cstr_lmga.toml",
        include_str!("../../../../scenarios/unseen/exothermic_cstr_lmga.toml"),
    ),
    (
        "unseen/quadruple_tank_epsac.toml",
        include_str!("../../../../scenarios/unseen/quadruple_tank_epsac.toml"),
    ),
    (
        "unseen/quadruple_tank_lmga.toml",
        include_str!("../../../../scenarios/unseen/quadruple_tank_lmga.toml"),
    ),
    (
        "cstr/nmpc_fig2.toml",
        include_str!("../../../../scenarios/cstr/nmpc_fig2.toml"),
    ),
    (
        "cstr/nmpc_setpoint_n20.toml",
        include_str!("../../../../scenarios/cstr/nmpc_setpoint_n20.toml"),
    ),
    (
        "cstr/nmpc_setpoint_n200.toml",
        include_str!("../../../../scenarios/cstr/nmpc_setpoint_n200.toml"),
    ),
    (
        "equations/cstr_epsac_fig2.toml",
        include_str!("../../../../scenarios/equations/cstr_epsac_fig2.toml"),
    ),
    (
        "equations/quadruple_tank_epsac.toml",
        include_str!("../../../../scenarios/equations/quadruple_tank_epsac.toml"),
    ),
    (
        "robot/nmpc_setpoint.toml",
        include_str!("../../../../scenarios/robot/nmpc_setpoint.toml"),
    ),
    (
        "equations/two_tank_fig06.toml",
        include_str!("../../../../scenarios/equations/two_tank_fig06.toml"),
    ),
    (
        "cstr/epsac_ekf_fig2.toml",
        include_str!("../../../../scenarios/cstr/epsac_ekf_fig2.toml"),
    ),
    (
        "cstr/epsac_ekf_feed_step.toml",
        include_str!("../../../../scenarios/cstr/epsac_ekf_feed_step.toml"),
    ),
    (
        "cstr/nmpc_ekf_fig2.toml",
        include_str!("../../../../scenarios/cstr/nmpc_ekf_fig2.toml"),
    ),
];

/// Scenarios whose published behaviour includes unsolved steps, with the number expected
/// and why.
const EXPECTED_UNSOLVED: [(&str, usize, &str); 3] = [
    (
        "cstr/nmpc_setpoint_n200.toml",
        3,
        "NMPC with λ = 0, N2 = 200: on the setpoint the optima form a manifold (two inputs, one \
         tracked output) and the SQP reaches its 50-iteration cap walking along it at a \
         predicted cost below 1e-9 (checked in nmpc-cstr-setpoint)",
    ),
    (
        "cstr/nmpc_fig2.toml",
        3,
        "NMPC with λ = 0, N2 = 200: the same flat optimum after the setpoint changes",
    ),
    (
        "cstr/nmpc_ekf_fig2.toml",
        1,
        "NMPC with λ = 0, N2 = 200 on the EKF's estimate: at 320 s the SQP stalls 50 iterations \
         at a KKT residual of 9e-6 (tolerance 1e-6) with a predicted decrease of 8e-11, in the \
         approach to the 1.09 mol/l setpoint near the gain's change of sign",
    ),
];

/// The `description` of the shipped scenario whose `name` is `name` (a human title for its
/// figures), `None` when no shipped scenario has that name.
pub fn scenario_description(name: &str) -> Option<String> {
    SCENARIOS.iter().find_map(|(_, text)| {
        let table: toml::Table = toml::from_str(text).ok()?;
        let named = table.get("name").and_then(|v| v.as_str()) == Some(name);
        named
            .then(|| table.get("description").and_then(|v| v.as_str()))
            .flatten()
            .map(str::to_string)
    })
}

fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    for (file, text) in SCENARIOS {
        let name = format!("scenarios-solved/{file}");
        let mut built = Scenario::from_toml_str(text, file).and_then(|s| s.build())?;
        let outcome = built.run(&mut |_, _| {});
        let unsolved = UnsolvedSteps::of(&outcome.trajectory);
        let expected = EXPECTED_UNSOLVED.iter().find(|(f, _, _)| *f == file);
        let (limit, reason) = match expected {
            Some((_, n, why)) => (*n, *why),
            None => (
                0,
                "a shipped scenario must solve every step (statuses solved or open)",
            ),
        };
        let detail = match (&outcome.error, unsolved.first) {
            (Some(e), _) => format!("stopped early: {e}"),
            (None, None) => format!("{} steps, all solved or open", outcome.trajectory.len()),
            (None, Some(k)) => format!(
                "{} of {} steps unsolved ({}); the first at step {k}",
                unsolved.total(),
                outcome.trajectory.len(),
                unsolved.describe()
            ),
        };
        let measured = if outcome.error.is_some() {
            f64::NAN
        } else {
            unsolved.total() as f64
        };
        let check = if limit == 0 {
            Check::at_most(&format!("{name}/unsolved-steps"), 0.0, measured)
        } else {
            Check::absolute(
                &format!("{name}/unsolved-steps"),
                limit as f64,
                measured,
                0.0,
            )
        };
        result.checks.push(check.with_detail(detail).chosen(reason));
    }
    Ok(result)
}
