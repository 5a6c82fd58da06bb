//! Two inputs on the CSTR: one vector individual, or input by input (SPEC A.5).

use strata::control::{ControlStatus, Observation};
use strata::scenario::Scenario;

const EQUAL: &str = include_str!("../../../scenarios/cstr/lmga_two_inputs.toml");
const ORDERED: &str = include_str!("../../../scenarios/cstr/lmga_two_inputs_prioritised.toml");

fn first_step(text: &str) -> strata::control::ControlOutput {
    let built = Scenario::from_toml_str(text, "cstr.toml")
        .expect("parses")
        .build()
        .expect("builds");
    let mut controller = built.controller;
    let x = built.simulation.initial_state().to_vec();
    let u = built.simulation.initial_input().to_vec();
    let obs = Observation {
        step: 0,
        time: 0.0,
        outputs: &x,
        plant_state: strata::observation::PlantState::new(&x),
        previous_input: &u,
        reference: &[f64::NAN; 4],
        measured_disturbances: &[],
    };
    controller.compute(&obs).expect("step")
}

fn diagnostic(out: &strata::control::ControlOutput, name: &str) -> f64 {
    out.diagnostics
        .iter()
        .find(|(n, _)| *n == name)
        .map_or(f64::NAN, |(_, v)| *v)
}

#[test]
fn equal_priority_is_one_ga_run_and_prioritised_inputs_are_two() {
    let equal = first_step(EQUAL);
    let ordered = first_step(ORDERED);
    assert_eq!(equal.status, ControlStatus::Solved);
    assert_eq!(ordered.status, ControlStatus::Solved);
    // M·(1 + generations) evaluations per GA run.
    assert!((diagnostic(&equal, "evaluations") - 210.0).abs() < 0.5);
    assert!((diagnostic(&ordered, "evaluations") - 420.0).abs() < 0.5);
    // From c_B = 0.80 below g2, both raise c_B by lowering the dilution rate.
    for out in [&equal, &ordered] {
        assert!(out.input[0] < 32.4, "{:?}", out.input);
        assert!((out.input[0] - 32.4).abs() <= 2.0 + 1e-9);
        assert!((out.input[1] + 4730.0).abs() <= 500.0 + 1e-9);
    }
}
