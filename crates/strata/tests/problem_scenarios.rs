//! One problem for every controller, in scenario files: `[problem]`, hard/soft output bounds,
//! `[estimator]`, per-kind controller keys, time budgets, and the errors of each.

use strata::control::ControlStatus;
use strata::scenario::{Scenario, ScenarioError};

const FIG06: &str = include_str!("../../../scenarios/two_tank/fig06.toml");
const ROBOT: &str = include_str!("../../../scenarios/robot/epsac_setpoint.toml");
const CSTR: &str = include_str!("../../../scenarios/cstr/epsac_fig2.toml");

fn replaced(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the scenario");
    text.replacen(from, to, 1)
}

fn build_error(text: &str) -> ScenarioError {
    match Scenario::from_toml_str(text, "test.toml").and_then(|s| s.build()) {
        Ok(_) => panic!("the scenario should be rejected"),
        Err(e) => e,
    }
}

fn field_of(error: &ScenarioError) -> String {
    match error {
        ScenarioError::Invalid { field, .. } => field.clone(),
        other => format!("parse: {other}"),
    }
}

fn run(text: &str) -> strata::sim::Trajectory {
    let mut built = Scenario::from_toml_str(text, "test.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.trajectory
}

#[test]
fn one_file_runs_with_epsac_or_the_ga_by_changing_the_kind() {
    let epsac = run(ROBOT);
    let ga = run(&replaced(ROBOT, "kind = \"epsac\" ", "kind = \"lmga\"  "));
    for t in [&epsac, &ga] {
        assert_eq!(t.len(), 100);
        assert!(t.steps.iter().all(|s| s.status == ControlStatus::Solved));
    }
    // Both move the arm towards the setpoint φ = π/2, r = 0.8 from φ = 0, r = 0.5.
    let last = |t: &strata::sim::Trajectory| t.steps[t.len() - 1].outputs.clone();
    for y in [last(&epsac), last(&ga)] {
        assert!((y[0] - std::f64::consts::FRAC_PI_2).abs() < 0.1, "{y:?}");
        assert!((y[1] - 0.8).abs() < 0.05, "{y:?}");
    }
    // A key of the other controller's sub-table is never read.
    let noisy = replaced(ROBOT, "population = 20", "population = 1");
    assert!(run(&noisy).same_signals(&epsac));
}

#[test]
fn moved_keys_say_where_they_went() {
    let old = replaced(
        FIG06,
        "[controller]\n",
        "[controller]\nprediction_horizon = 20\n",
    );
    let error = build_error(&old);
    assert_eq!(field_of(&error), "controller.prediction_horizon");
    assert!(
        error.to_string().contains("[problem] prediction_horizon"),
        "{error}"
    );
    for (key, target) in [
        ("output_penalty = true", "soft = false"),
        ("compensation = false", "[estimator]"),
        ("slack_weight = 1.0", "weight"),
    ] {
        let error = build_error(&replaced(
            FIG06,
            "[controller]\n",
            &format!("[controller]\n{key}\n"),
        ));
        assert!(error.to_string().contains(target), "{key}: {error}");
    }
}

#[test]
fn output_limits_are_checked_by_name_and_weight() {
    let unknown = replaced(
        FIG06,
        "y2 = [0.0, 100.0]",
        "y3 = { range = [0.0, 100.0], soft = false }",
    );
    assert_eq!(field_of(&build_error(&unknown)), "bounds.output.y3");
    for weight in ["-1.0", "nan", "0.0"] {
        let bad = replaced(
            FIG06,
            "y2 = [0.0, 100.0]",
            &format!("y2 = {{ range = [0.0, 100.0], soft = true, weight = {weight} }}"),
        );
        assert_eq!(
            field_of(&build_error(&bad)),
            "bounds.output.y2.weight",
            "{weight}"
        );
    }
    let hard_with_weight = replaced(
        FIG06,
        "y2 = [0.0, 100.0]",
        "y2 = { range = [0.0, 100.0], soft = false, weight = 1.0 }",
    );
    assert_eq!(
        field_of(&build_error(&hard_with_weight)),
        "bounds.output.y2.weight"
    );
    let typo = replaced(
        FIG06,
        "y2 = [0.0, 100.0]",
        "y2 = { range = [0.0, 100.0], sof = false }",
    );
    assert_eq!(field_of(&build_error(&typo)), "bounds.output.y2.sof");
}

#[test]
fn hard_output_bounds_the_chapter_never_reaches_change_nothing() {
    // The chapter's levels stay inside [0, 100] %: declared hard (the lethal penalty on the
    // predictions), the bounds kill no individual the GA keeps, bit for bit.
    let hard = replaced(
        &replaced(
            FIG06,
            "y1 = [0.0, 100.0]",
            "y1 = { range = [0.0, 100.0], soft = false }",
        ),
        "y2 = [0.0, 100.0]",
        "y2 = { range = [0.0, 100.0], soft = false }",
    );
    assert!(run(&hard).same_signals(&run(FIG06)));
}

#[test]
fn estimators_are_checked_against_the_model_and_the_controller() {
    // The robot's outputs (φ, r) are not its four states.
    let outputs = replaced(
        ROBOT,
        "[controller]\n",
        "[estimator]\nkind = \"outputs_as_states\"\n\n[controller]\n",
    );
    assert_eq!(field_of(&build_error(&outputs)), "estimator.kind");
    let unknown = replaced(
        FIG06,
        "[controller]\n",
        "[estimator]\nkind = \"kalman\"\n\n[controller]\n",
    );
    assert_eq!(field_of(&build_error(&unknown)), "estimator.kind");
    let filter = replaced(
        FIG06,
        "[controller]\n",
        "[estimator]\nkind = \"output_disturbance\"\nfilter = 1.5\n\n[controller]\n",
    );
    assert_eq!(field_of(&build_error(&filter)), "estimator.filter");
    let misplaced = replaced(
        FIG06,
        "[controller]\n",
        "[estimator]\nkind = \"state_feedback\"\nfilter = 0.5\n\n[controller]\n",
    );
    assert_eq!(field_of(&build_error(&misplaced)), "estimator.filter");
}

#[test]
fn the_default_estimators_can_be_written_out_without_changing_a_bit() {
    let lmga = replaced(
        FIG06,
        "[controller]\n",
        "[estimator]\nkind = \"one_step_compensation\"\nstate = \"outputs\"\n\n[controller]\n",
    );
    assert!(run(&lmga).same_signals(&run(FIG06)));
    let epsac = replaced(
        CSTR,
        "[controller]\n",
        "[estimator]\nkind = \"output_disturbance\"\nfilter = 0.0\n\n[controller]\n",
    );
    assert!(run(&epsac).same_signals(&run(CSTR)));
    // Another estimator gives another loop: state feedback instead of the model in parallel.
    let feedback = replaced(
        CSTR,
        "[controller]\n",
        "[estimator]\nkind = \"state_feedback\"\n\n[controller]\n",
    );
    assert!(!run(&feedback).same_signals(&run(CSTR)));
}

#[test]
fn an_objective_the_controller_cannot_solve_is_an_error() {
    let levels =
        "[[problem.levels]]\ngoals = [{ name = \"g\", output = \"r\", range = [0.5, 0.9] }]\n";
    let prioritised = replaced(
        ROBOT,
        "[problem.tracking]\n",
        &format!("{levels}[problem.unused]\n"),
    );
    // An unknown sub-table of [problem] is an error of its own …
    assert!(field_of(&build_error(&prioritised)).starts_with("problem"));
    let text = ROBOT.replace(
        "[problem.tracking]\noutput_weights = { phi = 1.0, r = 1.0 }      # gamma (the study: 1)\nmove_weights = { T1 = 0.01, T2 = 0.01 }      # lambda (a choice: not given in the study)\n",
        levels,
    );
    assert_ne!(text, ROBOT, "the tracking section was replaced");
    // … while EPSAC solves priority levels exactly (docs/goals-and-priorities.md).
    let built = Scenario::from_toml_str(&text, "test.toml").and_then(|s| s.build());
    assert!(built.is_ok(), "{:?}", built.err());
    let stair = replaced(CSTR, "control_horizon = 1 ", "stair_constant = 0.85 ");
    assert_eq!(field_of(&build_error(&stair)), "problem.parametrization");
    let none = replaced(FIG06, "[[problem.levels]]", "[[problem.nothing]]");
    assert!(field_of(&build_error(&none)).starts_with("problem"));
}

#[test]
fn time_budgets_are_validated_and_reported_as_a_status() {
    for budget in ["0.0", "-1.0", "nan"] {
        let bad = replaced(
            FIG06,
            "seed = 1",
            &format!("seed = 1\nmax_duration = {budget}"),
        );
        assert_eq!(
            field_of(&build_error(&bad)),
            "controller.max_duration",
            "{budget}"
        );
    }
    // A nanosecond: the GA stops before its first generation and applies the best of the
    // initial population, a feasible input.
    let tight = replaced(FIG06, "seed = 1", "seed = 1\nmax_duration = 1e-9");
    let t = run(&tight);
    assert!(t.steps.iter().all(|s| s.status == ControlStatus::OutOfTime));
    assert!(t.steps.iter().all(|s| s.iterations == 0));
    let mut previous = t.initial_input[0];
    for s in &t.steps {
        let u = s.input[0];
        assert!((20.0..=80.0).contains(&u) && (u - previous).abs() <= 5.0 + 1e-12);
        previous = u;
    }
    let tight = replaced(
        CSTR,
        "max_iterations = 10",
        "max_iterations = 10\nmax_duration = 1e-9",
    );
    let t = run(&tight);
    assert!(t.steps.iter().any(|s| s.status == ControlStatus::OutOfTime));
    assert!(t.steps.iter().all(|s| s.iterations <= 1));
}

#[test]
fn move_blocking_holds_each_move_for_its_block() {
    let blocked = replaced(
        CSTR,
        "control_horizon = 1 ",
        "control_horizon = 2\nblock = 2 ",
    );
    let blocked = replaced(
        &blocked,
        "prediction_horizon = 3 ",
        "prediction_horizon = 6 ",
    );
    let t = run(&blocked);
    assert!(t.steps.iter().all(|s| matches!(
        s.status,
        ControlStatus::Solved | ControlStatus::MaxIterations
    )));
    let too_long = replaced(
        CSTR,
        "control_horizon = 1 ",
        "control_horizon = 2\nblock = 2 ",
    );
    assert_eq!(field_of(&build_error(&too_long)), "problem.block");
}

#[test]
fn a_rate_bound_must_allow_holding_the_input() {
    let bad = replaced(FIG06, "u = [-5.0, 5.0]", "u = [1.0, 5.0]");
    let error = build_error(&bad);
    assert_eq!(field_of(&error), "bounds.input_rate.u");
    assert!(error.to_string().contains("low ≤ 0 ≤ high"), "{error}");
}

#[test]
fn input_scales_fill_in_the_bound_widths_and_name_unknown_inputs() {
    for kind in ["epsac", "nmpc"] {
        let file = replaced(ROBOT, "kind = \"epsac\" ", &format!("kind = \"{kind}\" "));
        let table = format!("[controller.{kind}]");
        let with = |scales: &str| {
            if kind == "epsac" {
                replaced(&file, "[controller.epsac]", &format!("{table}\n{scales}"))
            } else {
                replaced(
                    &file,
                    "[controller.lmga]",
                    &format!("{table}\n{scales}\n[controller.lmga]"),
                )
            }
        };
        let default = run(&file);
        // The widths of the torque bounds are the defaults, so naming them, or one of them,
        // changes nothing.
        for scales in [
            "input_scaling = { T1 = 40.0, T2 = 20.0 }",
            "input_scaling = { T2 = 20.0 }",
        ] {
            assert!(
                run(&with(scales)).same_signals(&default),
                "{kind}: {scales}"
            );
        }
        let error = build_error(&with("input_scaling = { T3 = 1.0 }"));
        assert_eq!(
            field_of(&error),
            "controller.input_scaling.T3",
            "{kind}: {error}"
        );
        let error = build_error(&with("input_scaling = { T1 = -1.0 }"));
        assert!(
            error.to_string().contains("input_scaling"),
            "{kind}: {error}"
        );
    }
}
