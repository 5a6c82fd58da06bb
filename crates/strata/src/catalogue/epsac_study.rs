//! Nonlinear EPSAC experiments of the NMPC-vs-EPSAC study: the robot setpoint (SPEC B.5), the
//! CSTR Fig. 2 scenario (SPEC B.6). The `G` construction is checked in `epsac_g_vectors`.

use std::f64::consts::FRAC_PI_2;

use super::{Check, Experiment, ExperimentResult};
use crate::control::ControlStatus;
use crate::scenario::Scenario;
use crate::sim::{EventAction, SimOutcome, Summary, percentile};
use crate::strata_error::StrataError;

/// The robot setpoint experiment.
pub(super) const ROBOT: Experiment = Experiment {
    id: "epsac-robot",
    title: "Nonlinear EPSAC on the 1R-1P robot: setpoint phi = pi/2, r = 0.8, N2 = 10, Nu = 2",
    run: run_robot,
};

/// The CSTR Fig. 2 experiment.
pub(super) const CSTR: Experiment = Experiment {
    id: "epsac-cstr-fig2",
    title: "Nonlinear EPSAC (LTV, N2 = 3, Nu = 1) on the CSTR: the study's Fig. 2 scenario",
    run: run_cstr,
};

const ROBOT_SCENARIOS: [(&str, &str); 2] = [
    (
        "epsac_setpoint.toml",
        include_str!("../../../../scenarios/robot/epsac_setpoint.toml"),
    ),
    (
        "epsac_setpoint_r027.toml",
        include_str!("../../../../scenarios/robot/epsac_setpoint_r027.toml"),
    ),
];

const CSTR_SCENARIO: &str = include_str!("../../../../scenarios/cstr/epsac_fig2.toml");

/// Settling requirement on the robot: within 1 % of the setpoint at the end of the run (SPEC
/// B.5 reports the responses but no settling numbers).
const ROBOT_SETTLING: f64 = 0.01;
/// The study's steady-state requirement on c_B, mol/l.
const C_B_TOLERANCE: f64 = 0.02;

/// The check recorded when a scenario stops with an error.
fn run_failed(name: &str, error: &crate::error::SimError) -> Check {
    Check::holds(&format!("{name}/runs"), false)
        .with_detail(error.to_string())
        .chosen("the scenario must run to its end")
}

fn iteration_note(name: &str, outcome: &SimOutcome) -> String {
    let steps = &outcome.trajectory.steps;
    let mut iterations: Vec<usize> = steps.iter().map(|s| s.iterations).collect();
    iterations.sort_unstable();
    let converged = steps
        .iter()
        .filter(|s| s.status == ControlStatus::Solved)
        .count();
    let median = percentile(&iterations, 0.5).unwrap_or(0);
    let max = iterations.last().copied().unwrap_or(0);
    format!(
        "{name}: EPSAC iterations per sample median {median}, max {max}; converged (Σδu² < ε) at {converged} of {} samples",
        steps.len()
    )
}

fn run_robot() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    for (file, text) in ROBOT_SCENARIOS {
        let mut built = Scenario::from_toml_str(text, file)?.build()?;
        let outcome = built.run(&mut |_, _| {});
        let name = built.name.clone();
        if let Some(error) = &outcome.error {
            result.checks.push(run_failed(&name, error));
            continue;
        }
        let last = outcome.trajectory.steps.last();
        let phi = last.map_or(f64::NAN, |s| s.outputs[0]);
        let r = last.map_or(f64::NAN, |s| s.outputs[1]);
        let time = last.map_or(f64::NAN, |s| s.time);
        result.checks.push(
            Check::relative(&format!("{name}/phi-final"), FRAC_PI_2, phi, ROBOT_SETTLING)
                .with_detail(format!(
                    "φ at the last sample (t = {time:.1} s) within 1 % of π/2"
                ))
                .published("SPEC B.5: setpoint φ = π/2; the 1 % band at the end of the run is chosen (the study gives no settling numbers)"),
        );
        result.checks.push(
            Check::relative(&format!("{name}/r-final"), 0.8, r, ROBOT_SETTLING)
                .with_detail(format!(
                    "r at the last sample (t = {time:.1} s) within 1 % of 0.8 m"
                ))
                .published(
                    "SPEC B.5: setpoint r = 0.8 m; the 1 % band at the end of the run is chosen",
                ),
        );
        let summary = Summary::of(&outcome.trajectory, &built.bounds);
        result.checks.push(
            Check::at_most(
                &format!("{name}/bound-violations"),
                0.0,
                summary.total_violations() as f64,
            )
            .with_detail(format!(
                "samples outside the torque bounds or the φ, r ranges (counted by the simulator); {}",
                summary.describe_violations("")
            ))
            .published("SPEC B.5 constraints: φ ∈ [0°, 270°], r ∈ [0.27, 1] m, T1 ∈ [−20, 20] N m, T2 ∈ [−10, 10] N m; none may be violated"),
        );
        result.notes.push(iteration_note(&name, &outcome));
        result.figures.push(built.figure(&name, &outcome));
    }
    Ok(result)
}

fn run_cstr() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let mut built = Scenario::from_toml_str(CSTR_SCENARIO, "epsac_fig2.toml")?.build()?;
    let outcome = built.run(&mut |_, _| {});
    let name = built.name.clone();
    if let Some(error) = &outcome.error {
        result.checks.push(run_failed(&name, error));
        return Ok(result);
    }
    let trajectory = &outcome.trajectory;
    result
        .checks
        .extend(segment_checks(&built, &outcome, &name));
    let summary = Summary::of(trajectory, &built.bounds);
    let input_violations: usize = summary
        .violations
        .iter()
        .filter(|v| v.bound.starts_with("u."))
        .map(|v| v.count)
        .sum();
    result.checks.push(
        Check::at_most(
            &format!("{name}/input-bound-violations"),
            0.0,
            input_violations as f64,
        )
        .with_detail(format!(
            "samples with V̇/V_R outside [3, 35] 1/h or Q̇_K outside [−9000, 0] kJ/h; {}",
            summary.describe_violations("u.")
        ))
        .published("SPEC B.6 input constraints 3 ≤ V̇/V_R ≤ 35 1/h, −9000 ≤ Q̇_K ≤ 0 kJ/h; none may be violated"),
    );
    result.notes.push(iteration_note(&name, &outcome));
    let q_k = trajectory.info.input_index("Q_K").unwrap_or(1);
    let q_bounds = built.bounds.input[q_k];
    let at_bound = trajectory
        .steps
        .iter()
        .filter(|s| {
            let q = s.input[q_k];
            (q - q_bounds.low).abs() < 1e-6 || (q - q_bounds.high).abs() < 1e-6
        })
        .count();
    result.notes.push(format!(
        "{name}: with λ = 0 and Nu = 1 (the study's settings) Q̇_K sits on one of its bounds at {at_bound} of {} samples (after setpoint changes and disturbances).",
        trajectory.len()
    ));
    result
        .figures
        .push(built.figure(&name, &outcome).with_panels(&[
            "y.c_B",
            "y.theta",
            "u.dilution",
            "u.Q_K",
        ]));
    Ok(result)
}

/// `|c_B − reference|` at the last sample before every event after 0 and before the end of
/// the run, against the study's 0.02 mol/l (SPEC B.6), for the Fig. 2 scenario of any
/// controller.
pub fn segment_checks(
    built: &crate::scenario::BuiltScenario,
    outcome: &SimOutcome,
    name: &str,
) -> Vec<Check> {
    let mut checks = Vec::new();
    let trajectory = &outcome.trajectory;
    // The requirement is on the plant's c_B: the true state, which is the measured output
    // when there is no measurement noise.
    let c_b_output = trajectory.info.output_index("c_B").unwrap_or(1);
    let c_b_state = trajectory.info.state_index("c_B").unwrap_or(1);
    // Segment ends: every event time after 0, and the end of the run.
    let mut ends: Vec<(f64, String)> = Vec::new();
    for event in built.simulation.events() {
        if event.time <= 0.0 {
            continue;
        }
        let label = match &event.action {
            EventAction::SetReference { value, .. } => format!("c_B reference → {value}"),
            EventAction::SetPlantParameter { name, value, .. } => format!("{name} → {value:.5e}"),
        };
        match ends.iter_mut().find(|(t, _)| (t - event.time).abs() < 1e-9) {
            Some(entry) => entry.1 = format!("{}, {label}", entry.1),
            None => ends.push((event.time, label)),
        }
    }
    ends.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The segments are those of the planned run: a trajectory that stops early leaves its
    // later segments not measured (NaN, failing), not missing.
    let ts = built.simulation.plant().sample_time();
    let end_time = built.simulation.steps() as f64 * ts;
    ends.retain(|(t, _)| *t < end_time - 1e-9);
    ends.push((end_time, "end of run".into()));
    let mut start = 0.0;
    for (end, label) in &ends {
        // The sample judged is the last one of the segment, one sample time before its end.
        let last = trajectory
            .steps
            .iter()
            .rev()
            .find(|s| s.time < *end - 1e-9 && s.time >= start)
            .filter(|s| s.time >= *end - ts - 1e-9);
        let Some(sample) = last else {
            checks.push(
                Check::at_most(
                    &format!("{name}/c_B-error-before-{end:.0}s"),
                    C_B_TOLERANCE,
                    f64::NAN,
                )
                .with_detail(format!(
                    "not measured: no sample in the last {ts:.0} s before {end:.0} s ({label}); {} of {} samples recorded",
                    trajectory.len(),
                    built.simulation.steps()
                ))
                .published("SPEC B.6: steady-state offset of c_B at most 0.02 mol/l (the study's requirement, Fig. 2 scenario)"),
            );
            start = *end;
            continue;
        };
        let error = (sample.state[c_b_state] - sample.reference[c_b_output]).abs();
        // First time from which c_B stays within the tolerance until the segment ends.
        let segment: Vec<_> = trajectory
            .steps
            .iter()
            .filter(|s| s.time >= start && s.time < *end - 1e-9)
            .collect();
        let settled = segment
            .iter()
            .rposition(|s| (s.state[c_b_state] - s.reference[c_b_output]).abs() > C_B_TOLERANCE)
            .map_or(Some(start), |i| segment.get(i + 1).map(|s| s.time));
        let settled = settled.map_or("never".to_string(), |t| format!("{:.0} s", t - start));
        checks.push(
            Check::at_most(
                &format!("{name}/c_B-error-before-{end:.0}s"),
                C_B_TOLERANCE,
                error,
            )
            .with_detail(format!(
                "|c_B − reference| at t = {:.0} s, the last sample before the next event ({label}); segment from {start:.0} s, reference {}, within 0.02 mol/l from {settled} after the segment start on",
                sample.time, sample.reference[c_b_output]
            ))
            .published("SPEC B.6: steady-state offset of c_B at most 0.02 mol/l (the study's requirement, Fig. 2 scenario)"),
        );
        start = *end;
    }
    checks
}
