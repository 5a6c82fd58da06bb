//! The real-time iteration of NMPC (`nlp_solver = "rti"`) and EPSAC with one iteration per
//! sample: the preparation changes when the work is done, not the answer; the model's runtime parameters changing in between discard
//! it; the closed-loop cost is the converged SQP's on the benchmarks of the peers' report; the
//! run records both phases; what it cannot do is refused by name.

use strata::control::{ControlOutput, Controller, Observation};
use strata::error::ControlError;
use strata::scenario::{Scenario, ScenarioError};
use strata::sim::{RunComparison, Trajectory, comparison_weights};

const ROBOT: &str = include_str!("../../../scenarios/robot/nmpc_setpoint.toml");
const CSTR_N20: &str = include_str!("../../../scenarios/cstr/nmpc_setpoint_n20.toml");
const DO_MPC: &str = include_str!("../../../bench/peers/dompc_cstr.toml");

/// `text` with `setting` in its `[controller.nmpc]` table (added at the end when it has none).
fn with_nmpc(text: &str, setting: &str) -> String {
    if text.contains("[controller.nmpc]\n") {
        text.replacen(
            "[controller.nmpc]\n",
            &format!("[controller.nmpc]\n{setting}\n"),
            1,
        )
    } else {
        format!("{text}\n[controller.nmpc]\n{setting}\n")
    }
}

fn rti(text: &str) -> String {
    with_nmpc(text, "nlp_solver = \"rti\"")
}

/// A controller whose preparation is never called: its feedback prepares for itself.
struct Unprepared(Box<dyn Controller>);

impl Controller for Unprepared {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn compute_into(
        &mut self,
        observation: &Observation<'_>,
        output: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        self.0.compute_into(observation, output)
    }
}

/// The closed loop of `text`, with the preparation called after every step or never.
fn run(text: &str, prepared: bool) -> Trajectory {
    let built = Scenario::from_toml_str(text, "rti.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let outcome = if prepared {
        let mut controller = built.controller;
        built.simulation.run(controller.as_mut())
    } else {
        let mut controller = Unprepared(built.controller);
        built.simulation.run(&mut controller)
    };
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.trajectory
}

/// `strata compare`'s closed-loop cost with the scenario's own weights.
fn cost(text: &str, t: &Trajectory) -> f64 {
    let built = Scenario::from_toml_str(text, "rti.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let (gamma, lambda) = comparison_weights(
        built.problem.as_ref().map(|p| &p.objective),
        t.info.output_dim(),
        t.info.input_dim(),
    );
    RunComparison::of(t, &built.bounds, &gamma, &lambda).cost
}

fn all_solved(t: &Trajectory) -> bool {
    t.steps
        .iter()
        .all(|s| s.status == strata::control::ControlStatus::Solved)
}

#[test]
fn the_preparation_changes_when_the_work_is_done_not_the_input() {
    // The default estimator runs the model in parallel: the estimate is the prepared
    // prediction bit for bit, so the feedback is the QP alone — and the same QP.
    for (name, text) in [("robot", ROBOT), ("cstr n20", CSTR_N20), ("do-mpc", DO_MPC)] {
        let text = rti(text);
        let prepared = run(&text, true);
        let unprepared = run(&text, false);
        assert!(prepared.same_run(&unprepared), "{name}");
        assert!(all_solved(&prepared), "{name}");
        assert!(
            prepared
                .steps
                .iter()
                .all(|s| s.preparation_time_us.is_finite()
                    && s.preparation_time_us <= s.compute_time_us),
            "{name}: every step records its preparation"
        );
        assert!(
            unprepared
                .steps
                .iter()
                .all(|s| s.preparation_time_us.is_nan()),
            "{name}: no preparation recorded when none ran"
        );
    }
}

#[test]
fn a_measured_disturbance_between_preparation_and_feedback_discards_the_preparation() {
    // theta0 changes (measured) at t = 200 s: the model the next sample predicts with is not
    // the one the preparation linearised; the feedback linearises again, as without it.
    let text = format!(
        "{}\n[[events]]\nt = 200.0\nplant = {{ theta0 = 100.0 }}\nmeasured = true\n",
        rti(CSTR_N20)
    );
    let prepared = run(&text, true);
    let unprepared = run(&text, false);
    assert!(prepared.same_run(&unprepared));
    assert!(all_solved(&prepared));
}

#[test]
fn rti_reaches_the_converged_sqp_cost_on_the_peer_benchmarks() {
    // One Gauss-Newton QP per sample from the shifted plan: on these problems the closed
    // loop it gives costs what the converged SQP's does, within 0.01 %.
    for (name, text) in [("robot", ROBOT), ("cstr n20", CSTR_N20), ("do-mpc", DO_MPC)] {
        let sqp = run(text, true);
        let rti_text = rti(text);
        let one = run(&rti_text, true);
        assert!(all_solved(&one), "{name}");
        let (a, b) = (cost(text, &sqp), cost(text, &one));
        let relative = (b - a).abs() / a;
        assert!(
            relative <= 1e-4,
            "{name}: SQP {a}, RTI {b}, {relative:e} apart"
        );
        assert!(one.steps.iter().all(|s| s.iterations == 1), "{name}");
    }
}

#[test]
fn with_an_estimator_that_corrects_the_prediction_the_feedback_rolls_out_from_the_estimate() {
    // The EKF's estimate is not the model's prediction: the feedback rolls the plan out from
    // it (the prepared G kept). The loop tracks the reference changes as the SQP's does.
    let text = rti(include_str!("../../../scenarios/cstr/nmpc_ekf_fig2.toml"));
    let t = run(&text, true);
    assert!(all_solved(&t));
    let last = t.steps.last().expect("steps");
    let c_b = t.info.output_index("c_B").expect("c_B");
    assert!(
        (last.outputs[c_b] - last.reference[c_b]).abs() < 0.02,
        "c_B {} against {}",
        last.outputs[c_b],
        last.reference[c_b]
    );
}

fn field(text: &str) -> String {
    match Scenario::from_toml_str(text, "rti.toml").and_then(|s| s.build()) {
        Ok(_) => panic!("the scenario should be rejected"),
        Err(ScenarioError::Invalid { field, .. }) => field,
        Err(other) => format!("other: {other}"),
    }
}

#[test]
fn what_the_real_time_iteration_cannot_do_is_refused_by_name() {
    assert_eq!(
        field(&with_nmpc(
            CSTR_N20,
            "nlp_solver = \"rti\"\nhessian = \"bfgs\""
        )),
        "controller.hessian"
    );
    // Priority levels with RTI: tests/lexicographic.rs.
}

#[test]
fn compare_reports_the_feedback_phase_of_a_prepared_run() {
    let build = |text: &str| {
        Scenario::from_toml_str(text, "rti.toml")
            .and_then(|s| s.build())
            .expect("builds")
    };
    let scenarios = vec![
        ("sqp.toml".to_string(), build(ROBOT)),
        ("rti.toml".to_string(), build(&rti(ROBOT))),
    ];
    let comparison =
        strata::scenario::Comparison::run(scenarios, &mut |_, _, _| {}).expect("compares");
    let json: serde_json::Value = serde_json::from_str(&comparison.json()).expect("json");
    let runs = json["runs"].as_array().expect("runs");
    assert_eq!(runs[0]["prepared"], false);
    assert_eq!(runs[1]["prepared"], true);
    let feedback = runs[1]["feedback_time_us"]["median"]
        .as_f64()
        .expect("feedback");
    let step = runs[1]["step_time_us"]["median"].as_f64().expect("step");
    assert!(
        feedback > 0.0 && feedback < step,
        "{feedback} against {step}"
    );
}

#[test]
fn a_non_finite_measurement_between_two_samples_outdates_the_preparation() {
    // Sample 2's measurement is NaN: the input is held (status numerical_failure) and the
    // preparation made after sample 1 is not used for sample 3; with or without the
    // preparation the inputs are the same bits.
    let text = rti(CSTR_N20);
    let online = |prepare: bool| {
        let scenario = Scenario::from_toml_str(&text, "rti.toml").expect("parses");
        let mut online = strata::online::OnlineController::from_scenario(scenario).expect("builds");
        let good = [
            2.140210530131945,
            1.0903043613295518,
            114.1910844205971,
            112.90659291081488,
        ];
        let mut inputs = Vec::new();
        for k in 0..6 {
            let y = if k == 2 { [f64::NAN; 4] } else { good };
            let out = online.step(&y, None).expect("steps");
            inputs.push((out.status, out.input.clone()));
            if prepare {
                online.prepare().expect("prepares");
            }
        }
        inputs
    };
    let (prepared, unprepared) = (online(true), online(false));
    assert_eq!(
        prepared[2].0,
        strata::control::ControlStatus::NumericalFailure
    );
    for (k, (a, b)) in prepared.iter().zip(&unprepared).enumerate() {
        assert_eq!(a.0, b.0, "status at {k}");
        assert!(
            a.1.iter()
                .zip(&b.1)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "input at {k}: {:?} against {:?}",
            a.1,
            b.1
        );
    }
}

/// `text` (a scenario whose `[controller]` is EPSAC or has an `[controller.epsac]` table run
/// as EPSAC) with one EPSAC iteration per sample.
fn epsac_once(text: &str) -> String {
    let text = text.replacen("kind = \"nmpc\"", "kind = \"epsac\"", 1);
    let text = replace_in_epsac(&text, "max_iterations = ", "max_iterations = 1 #");
    assert!(text.contains("kind = \"epsac\""), "an EPSAC scenario");
    text
}

/// Replaces the first `from` after `[controller.epsac]` (or in the file when it has none).
fn replace_in_epsac(text: &str, from: &str, to: &str) -> String {
    let start = text.find("[controller.epsac]").unwrap_or(0);
    let at = text[start..].find(from).map(|i| start + i);
    match at {
        Some(i) => format!("{}{}{}", &text[..i], to, &text[i + from.len()..]),
        None => panic!("`{from}` not in the EPSAC settings"),
    }
}

#[test]
fn epsac_with_one_iteration_prepares_and_gives_the_same_inputs() {
    // EPSAC with max_iterations = 1 splits its sample as RTI does: the base response, G and
    // the QP's Hessian before the measurement, the QP after it. With the default estimator
    // (EPSAC's model in parallel) the estimate is the prediction bit for bit: the same run.
    for (name, text) in [
        (
            "robot, LTI",
            include_str!("../../../scenarios/robot/epsac_setpoint.toml"),
        ),
        (
            "cstr Fig. 2, LTV",
            include_str!("../../../scenarios/cstr/epsac_fig2.toml"),
        ),
    ] {
        let text = epsac_once(text);
        let prepared = run(&text, true);
        let unprepared = run(&text, false);
        assert!(prepared.same_run(&unprepared), "{name}");
        assert!(
            prepared.steps.iter().all(|s| s.iterations == 1),
            "{name}: one iteration"
        );
        assert!(
            prepared
                .steps
                .iter()
                .skip(1)
                .all(|s| s.preparation_time_us.is_finite()),
            "{name}: every step after the first records its preparation"
        );
        assert!(
            unprepared
                .steps
                .iter()
                .all(|s| s.preparation_time_us.is_nan()),
            "{name}"
        );
    }
}

#[test]
fn epsac_iterated_to_convergence_prepares_nothing() {
    let text = include_str!("../../../scenarios/robot/epsac_setpoint.toml");
    let prepared = run(text, true);
    assert!(
        prepared
            .steps
            .iter()
            .all(|s| s.preparation_time_us.is_nan()),
        "the iterated EPSAC has no preparation phase"
    );
}

/// A preparation assumes that the answer is applied. Where another input was applied
/// (`set_applied_input`: manual mode, a clipping actuator), its rate rows and its predicted
/// state start from the wrong `u(t−1)`: the feedback does not use it, and answers as a
/// controller that never prepared.
#[test]
fn a_preparation_for_another_applied_input_is_not_used() {
    use strata::online::OnlineController;
    let text = rti(CSTR_N20);
    let build = || {
        OnlineController::from_scenario(Scenario::from_toml_str(&text, "rti.toml").unwrap())
            .unwrap()
    };
    let (mut prepared, mut unprepared) = (build(), build());
    let y = [2.14, 1.09, 114.2, 112.9];
    let first = prepared.step(&y, None).unwrap().input.clone();
    assert_eq!(unprepared.step(&y, None).unwrap().input, first);
    assert!(prepared.prepare().unwrap());
    let other = [first[0] - 3.0, first[1] + 500.0];
    prepared.set_applied_input(&other).unwrap();
    unprepared.set_applied_input(&other).unwrap();
    let a = prepared.step(&y, None).unwrap().input.clone();
    let b = unprepared.step(&y, None).unwrap().input.clone();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
}
