//! Helpers of the experiments that run the shipped scenario files (the NMPC and the EKF
//! studies): a scenario text run to its end, a variant of it with one line replaced, the
//! median step time of a run and a step's diagnostic by name.

use super::Check;
use crate::control::ControlStatus;
use crate::error::{ControlError, SimError};
use crate::scenario::{BuiltScenario, Scenario};
use crate::sim::{SimOutcome, StepRecord, Trajectory, percentile};
use crate::strata_error::StrataError;

/// Replaces the first `from` of a scenario text, or fails.
pub(super) fn variant(text: &str, from: &str, to: &str) -> Result<String, StrataError> {
    if !text.contains(from) {
        return Err(StrataError::Sim(SimError::Controller {
            step: 0,
            source: ControlError::InvalidSetting {
                field: "scenario".into(),
                value: from.into(),
                accepted: "a scenario line to replace".into(),
            },
        }));
    }
    Ok(text.replacen(from, to, 1))
}

/// A finished run.
pub(super) struct Run {
    pub(super) built: BuiltScenario,
    pub(super) outcome: SimOutcome,
}

/// Runs the scenario `text` (read from `file`) to its end; a run stopped early is an error.
pub(super) fn run(text: &str, file: &str) -> Result<Run, StrataError> {
    let mut built = Scenario::from_toml_str(text, file)?.build()?;
    let outcome = built.run(&mut |_, _| {});
    if let Some(error) = outcome.error.clone() {
        return Err(StrataError::Sim(error));
    }
    Ok(Run { built, outcome })
}

/// How many samples of the planned run (all its steps, not only those recorded) fall in
/// `[from, to)` seconds: the size of a window a check needs in full.
pub(super) fn planned_samples(built: &BuiltScenario, from: f64, to: f64) -> usize {
    let ts = built.simulation.plant().sample_time();
    (0..built.simulation.steps())
        .map(|k| k as f64 * ts)
        .filter(|t| *t >= from - 1e-9 && *t < to - 1e-9)
        .count()
}

/// The median controller time per step of a run, µs.
pub(super) fn median_time(t: &Trajectory) -> f64 {
    let mut times: Vec<f64> = t.steps.iter().map(|s| s.compute_time_us).collect();
    times.sort_by(f64::total_cmp);
    percentile(&times, 0.5).unwrap_or(f64::NAN)
}

/// A diagnostic of one step by name (NaN when absent).
pub(super) fn diagnostic(step: &StepRecord, name: &str) -> f64 {
    step.diagnostics
        .iter()
        .find(|(n, _)| *n == name)
        .map_or(f64::NAN, |(_, v)| *v)
}

/// The check `NAME/nmpc-every-step-solved`: the number of NMPC steps of `t` that did not end
/// `solved` (the iteration cap, a stall, a failure), at most 0; NaN for a run without steps.
/// The detail gives the SQP iterations per step and, for those steps, their last iteration's
/// state.
pub(super) fn nmpc_every_step_solved(name: &str, t: &Trajectory) -> Check {
    let unsolved: Vec<_> = t
        .steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .collect();
    let iterations: Vec<f64> = t.steps.iter().map(|s| s.iterations as f64).collect();
    let median = percentile(&iterations, 50.0).unwrap_or(f64::NAN);
    let largest = iterations.iter().fold(0.0f64, |m, v| m.max(*v));
    let bfgs: f64 = t
        .steps
        .iter()
        .map(|s| diagnostic(s, "bfgs_iterations"))
        .filter(|v| v.is_finite())
        .sum();
    let steps: Vec<String> = unsolved
        .iter()
        .map(|s| {
            format!(
                "{:.0} s {} after {} iterations, KKT {:.1e}, predicted decrease {:.1e}, cost {:.1e}",
                s.time,
                s.status.as_str(),
                s.iterations,
                diagnostic(s, "kkt"),
                diagnostic(s, "predicted_decrease"),
                diagnostic(s, "objective")
            )
        })
        .collect();
    let measured = if t.steps.is_empty() {
        f64::NAN
    } else {
        unsolved.len() as f64
    };
    Check::at_most(&format!("{name}/nmpc-every-step-solved"), 0.0, measured)
        .with_detail(format!(
            "{} of {} steps ended `solved`; SQP iterations per step median {median} and at most {largest}, {bfgs} of them with the hybrid's BFGS Hessian{}",
            t.len() - unsolved.len(),
            t.len(),
            if steps.is_empty() {
                String::new()
            } else {
                format!("; unsolved: {}", steps.join("; "))
            }
        ))
        .chosen("every NMPC step converges, none at the iteration cap: the hybrid Gauss-Newton/BFGS Hessian where Gauss-Newton is slow and the proximal term where λ = 0 leaves a valley of optima (docs/nmpc.md)")
}
