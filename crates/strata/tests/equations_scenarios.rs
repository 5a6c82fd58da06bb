//! The shipped equation scenarios run, and equation plants work with every controller kind,
//! with `[model]` overrides, plant parameter events, time units and output expressions.

use strata::model::DiscreteModel;
use strata::scenario::Scenario;
use strata::sim::SimOutcome;

const CSTR: &str = include_str!("../../../scenarios/equations/cstr_epsac_fig2.toml");
const TWO_TANK: &str = include_str!("../../../scenarios/equations/two_tank_fig06.toml");
const QUADRUPLE: &str = include_str!("../../../scenarios/equations/quadruple_tank_epsac.toml");

/// Steady-state tolerance of the study on c_B, mol/l (SPEC B.6).
const C_B_TOLERANCE: f64 = 0.02;
/// Tracking tolerance on the quadruple-tank levels, V (1 % of the 7 V reference).
const LEVEL_TOLERANCE: f64 = 0.07;

fn run(text: &str) -> SimOutcome {
    let mut built = Scenario::from_toml_str(text, "test.toml")
        .and_then(|s| s.build())
        .unwrap();
    built.run(&mut |_, _| {})
}

/// `text` with its `[controller]` section (the last one in the file) replaced.
/// The scenario text with its problem and controller sections replaced.
fn with_controller(text: &str, controller: &str) -> String {
    let start = text
        .find("\n[problem]")
        .or_else(|| text.find("\n[controller]"))
        .unwrap();
    format!("{}\n{controller}", &text[..start])
}

fn last_output(outcome: &SimOutcome, name: &str) -> f64 {
    let i = outcome.trajectory.info.output_index(name).unwrap();
    outcome.trajectory.steps.last().unwrap().outputs[i]
}

#[test]
fn the_cstr_as_equations_tracks_c_b_under_epsac() {
    let outcome = run(CSTR);
    assert!(outcome.error.is_none());
    assert_eq!(outcome.trajectory.len(), 180);
    assert!((last_output(&outcome, "c_B") - 1.09).abs() < C_B_TOLERANCE);
}

#[test]
fn the_two_tanks_as_difference_equations_meet_the_fig6_goals() {
    let outcome = run(TWO_TANK);
    assert!(outcome.error.is_none());
    let y1 = outcome.trajectory.output_mean("y1", 100.0, 150.0).unwrap();
    let y2 = outcome.trajectory.output_mean("y2", 100.0, 150.0).unwrap();
    assert!((40.0..=60.0).contains(&y1), "{y1}");
    assert!((29.0..=31.0).contains(&y2), "{y2}");
}

#[test]
fn the_quadruple_tank_tracks_both_level_steps() {
    let outcome = run(QUADRUPLE);
    assert!(outcome.error.is_none());
    assert!((last_output(&outcome, "y1") - 7.0).abs() < LEVEL_TOLERANCE);
    assert!((last_output(&outcome, "y2") - 5.8).abs() < LEVEL_TOLERANCE);
    // The outputs are kc·h (an output expression), not the states.
    let step = outcome.trajectory.steps.last().unwrap();
    assert!((step.outputs[0] - 0.5 * step.state[0]).abs() < 1e-12);
}

#[test]
fn hold_and_schedule_drive_an_equation_plant() {
    let hold = with_controller(QUADRUPLE, "[controller]\nkind = \"hold\"\n");
    let outcome = run(&hold);
    assert!(outcome.error.is_none());
    assert!(
        outcome
            .trajectory
            .steps
            .iter()
            .all(|s| s.input == vec![3.0, 3.0])
    );
    let schedule = with_controller(
        QUADRUPLE,
        "[controller]\nkind = \"schedule\"\n[[controller.points]]\nt = 0.0\ninput = { v1 = 3.0, v2 = 3.0 }\n[[controller.points]]\nt = 500.0\ninput = { v1 = 4.0, v2 = 3.0 }\n",
    );
    let outcome = run(&schedule);
    assert!(outcome.error.is_none());
    let late = outcome.trajectory.steps.last().unwrap();
    assert!((late.input[0] - 4.0).abs() < 1e-12);
    // More flow into tank 1: its level rises above the initial steady state.
    assert!(late.outputs[0] > 6.2);
}

#[test]
fn lmga_and_psmga_drive_an_equation_plant() {
    let goals = "[[problem.levels]]\ngoals = [{ name = \"g1\", output = \"y1\", range = [6.5, 7.5] }]\n[[problem.levels]]\ngoals = [{ name = \"g2\", output = \"y2\", setpoint = 6.0, smoothing = 0.9 }]\n";
    for kind in ["lmga", "psmga"] {
        let controller = format!(
            "[problem]\nprediction_horizon = 10\nstair_constant = 0.85\n{goals}\n[estimator]\nkind = \"one_step_compensation\"\nstate = \"plant_state\"\n\n[controller]\nkind = \"{kind}\"\npopulation = 10\ngenerations = 10\ncrossover = 0.9\nmutation_variance = 0.25\nseed = 1\n"
        );
        let text = with_controller(QUADRUPLE, &controller)
            .replace("duration = 1500.0", "duration = 500.0")
            .replace("t = 800.0", "t = 8000.0")
            .replace("t = 1200.0", "t = 12000.0");
        let first = run(&text);
        assert!(first.error.is_none(), "{kind}");
        // Seeded: the same run twice gives the same trajectory.
        let second = run(&text);
        assert!(first.trajectory.same_run(&second.trajectory), "{kind}");
        let y1 = last_output(&first, "y1");
        assert!((6.4..=7.6).contains(&y1), "{kind}: y1 = {y1}");
    }
}

#[test]
fn model_overrides_and_parameter_events_reach_the_right_model() {
    let scenario = Scenario::from_toml_str(
        &QUADRUPLE.replace(
            "[model]                          # the controller's model: the same equations, 4 substeps\nsubsteps = 4",
            "[model]\nsubsteps = 4\n[model.parameters]\ngamma1 = \"+\"\nk2 = 3.4",
        ),
        "test.toml",
    )
    .unwrap();
    let plant = scenario.plant().unwrap();
    let value = |m: &dyn DiscreteModel, name: &str| {
        m.parameters()
            .into_iter()
            .find(|p| p.name == name)
            .unwrap()
            .value
    };
    assert!((value(plant.plant.as_ref(), "gamma1") - 0.70).abs() < 1e-15);
    assert!((value(plant.model.as_ref(), "gamma1") - 0.75).abs() < 1e-15);
    assert!((value(plant.model.as_ref(), "k2") - 3.4).abs() < 1e-15);
    // The event at 1200 s moves the plant's gamma1 to the "-" end, 0.65.
    let built = scenario.build().unwrap();
    let event = built
        .simulation
        .events()
        .iter()
        .find(|e| (e.time - 1200.0).abs() < 1e-9)
        .unwrap();
    match &event.action {
        strata::sim::EventAction::SetPlantParameter { name, value, .. } => {
            assert_eq!(name, "gamma1");
            assert!((value - 0.65).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_time_unit_scales_the_integration() {
    // dx/dt = -x over one sample of 60 s: in minutes that is one time unit.
    let text = |unit: &str| {
        format!(
            "name = \"t\"\nduration = 60.0\n[plant]\nkind = \"equations\"\ntime_unit = \"{unit}\"\nsample_time = 60.0\nsubsteps = 100\nstates = [{{ name = \"x\" }}]\ninputs = [{{ name = \"u\" }}]\n[plant.der]\nx = \"-x + u\"\n[initial]\nstate = {{ x = 1.0 }}\ninput = {{ u = 0.0 }}\n[controller]\nkind = \"hold\"\n"
        )
    };
    let plant = |unit: &str| {
        Scenario::from_toml_str(&text(unit), "t.toml")
            .unwrap()
            .plant()
            .unwrap()
            .plant
    };
    let minutes = plant("min").next_state(&[1.0], &[0.0])[0];
    assert!((minutes - (-1.0f64).exp()).abs() < 1e-9, "{minutes}");
    let seconds = plant("s").next_state(&[1.0], &[0.0])[0];
    assert!((seconds - (-60.0f64).exp()).abs() < 1e-9, "{seconds}");
}
