//! Shared helpers: run an embedded scenario file, steady-state means, goal checks.

use crate::error::SimError;
use crate::figure::Figure;
use crate::scenario::Scenario;
use crate::sim::Trajectory;
use crate::strata_error::StrataError;

/// The window of the steady-state checks for Figs 6 and 8 (seconds, chosen here: the last
/// 50 s of the chapter's 150 s plots).
pub(super) const WINDOW: (f64, f64) = (100.0, 150.0);
/// The window for the setpoint steady states of Figs 13, 14, 16: the last 10 s of the chapter's
/// 100-150 s plots, because y2 (the slow second tank) still creeps towards equilibrium before.
pub(super) const LATE_WINDOW: (f64, f64) = (140.0, 150.0);
/// Steady-state tolerance chosen here, in % of full scale (the chapter prints two decimals;
/// the GA's steady state varies by a few hundredths between seeds).
pub(super) const STEADY_TOLERANCE: f64 = 0.1;

/// A finished run: its trajectory and its chapter-style figure (Y1, Y2, U panels).
pub(super) struct Run {
    pub trajectory: Trajectory,
    pub figure: Figure,
}

/// Parses, builds and runs a scenario text; `stem` names the figure file.
pub(super) fn run_scenario(text: &str, file: &str, stem: &str) -> Result<Run, StrataError> {
    let scenario = Scenario::from_toml_str(text, file)?;
    let mut built = scenario.build()?;
    let outcome = built.run(&mut |_, _| {});
    if let Some(error) = outcome.error.clone() {
        return Err(StrataError::Sim(error));
    }
    let figure = built.figure(stem, &outcome);
    Ok(Run {
        trajectory: outcome.trajectory,
        figure,
    })
}

/// Mean of an output over `[from, to)` seconds, NaN when unavailable.
pub(super) fn mean(trajectory: &Trajectory, output: &str, window: (f64, f64)) -> f64 {
    trajectory
        .output_mean(output, window.0, window.1)
        .unwrap_or(f64::NAN)
}

/// Whether an output stays inside `[low, high]` at every sample of the window.
pub(super) fn always_inside(
    trajectory: &Trajectory,
    output: &str,
    low: f64,
    high: f64,
    window: (f64, f64),
) -> bool {
    let Some(i) = trajectory.info.output_index(output) else {
        return false;
    };
    trajectory
        .steps
        .iter()
        .filter(|s| s.time >= window.0 && s.time < window.1)
        .all(|s| s.outputs[i] >= low && s.outputs[i] <= high)
}

/// Inputs `u(k)` of the first `samples` samples.
pub(super) fn first_inputs(trajectory: &Trajectory, samples: usize) -> Vec<f64> {
    trajectory
        .steps
        .iter()
        .take(samples)
        .map(|s| s.input[0])
        .collect()
}

/// Moves `Δu(k) = u(k) − u(k−1)` of the first `samples` samples.
pub(super) fn first_moves(trajectory: &Trajectory, samples: usize) -> Vec<f64> {
    let mut previous = trajectory.initial_input[0];
    first_inputs(trajectory, samples)
        .into_iter()
        .map(|u| {
            let d = u - previous;
            previous = u;
            d
        })
        .collect()
}

/// A diagnostic column of the trajectory (NaN where missing).
pub(super) fn diagnostic(trajectory: &Trajectory, name: &str) -> Vec<f64> {
    trajectory
        .steps
        .iter()
        .map(|s| {
            s.diagnostics
                .iter()
                .find(|(n, _)| *n == name)
                .map_or(f64::NAN, |(_, v)| *v)
        })
        .collect()
}

/// Inserts `line` right after the `[controller]` header of a scenario text (a variant of an
/// embedded scenario for one check); fails if the header is missing.
pub(super) fn with_controller_line(text: &str, line: &str) -> Result<String, StrataError> {
    with_section_line(text, "[controller]", line)
}

/// Inserts `line` right after the `header` line (e.g. `[problem]`) of a scenario text; fails if
/// the header is missing.
pub(super) fn with_section_line(
    text: &str,
    header: &str,
    line: &str,
) -> Result<String, StrataError> {
    let header = format!("{header}\n");
    if !text.contains(&header) {
        return Err(StrataError::Sim(SimError::Controller {
            step: 0,
            source: crate::error::ControlError::InvalidSetting {
                field: header.trim().into(),
                value: "missing".into(),
                accepted: format!("a scenario with a {} table", header.trim()),
            },
        }));
    }
    Ok(text.replacen(&header, &format!("{header}{line}\n"), 1))
}

/// `value` with 3 decimals, for details.
pub(super) fn f3(value: f64) -> String {
    format!("{value:.3}")
}
