//! Bad settings give a clear error naming the field; a step without any feasible individual
//! returns a status and the safest feasible input, never a panic.

mod lmga_support;

use strata::control::lmga::{LmgaController, LmgaSettings};
use strata::control::{ControlStatus, Controller, Observation};
use strata::problem::OutputLimit;
use strata::scenario::{Scenario, ScenarioError};

const FIG06: &str = include_str!("../../../scenarios/two_tank/fig06.toml");
const FIG15: &str = include_str!("../../../scenarios/two_tank/fig15.toml");

fn build_error(text: &str) -> ScenarioError {
    let scenario = match Scenario::from_toml_str(text, "test.toml") {
        Ok(s) => s,
        Err(e) => return e,
    };
    match scenario.build() {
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

fn replaced(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the scenario");
    text.replacen(from, to, 1)
}

#[test]
fn the_chapter_scenarios_build() {
    for text in [FIG06, FIG15] {
        let scenario = Scenario::from_toml_str(text, "test.toml").expect("parses");
        assert!(scenario.build().is_ok());
    }
}

#[test]
fn bad_settings_name_the_field() {
    let cases = [
        (
            "range = [40.0, 60.0]",
            "range = [60.0, 40.0]",
            "problem.levels[0].goals[0].range",
        ),
        (
            "smoothing = 0.95",
            "smoothing = 1.0",
            "problem.levels[2].goals[0].smoothing",
        ),
        (
            "smoothing = 0.95",
            "smoothing = -0.5",
            "problem.levels[2].goals[0].smoothing",
        ),
        (
            "stair_constant = 0.85",
            "stair_constant = 0.0",
            "problem.stair_constant",
        ),
        (
            "stair_constant = 0.85",
            "stair_constant = -1.0",
            "problem.stair_constant",
        ),
        ("population = 10", "population = 1", "controller.population"),
        (
            "generations = 20",
            "generations = 0",
            "controller.generations",
        ),
        ("crossover = 0.9", "crossover = 1.5", "controller.crossover"),
        (
            "crossover = 0.9",
            "crossover = -0.1",
            "controller.crossover",
        ),
        (
            "mutation_variance = 5.0",
            "mutation_variance = -5.0",
            "controller.mutation_variance",
        ),
        (
            "output = \"y1\", range",
            "output = \"y9\", range",
            "problem.levels[0].goals[0].output.y9",
        ),
        (
            "prediction_horizon = 20",
            "prediction_horizon = 0",
            "problem.prediction_horizon",
        ),
    ];
    for (from, to, field) in cases {
        let error = build_error(&replaced(FIG06, from, to));
        assert_eq!(field_of(&error), field, "{to}: {error}");
        let message = error.to_string();
        assert!(message.contains("accepted"), "{message}");
    }
}

#[test]
fn negative_weights_and_lmga_levels_are_rejected() {
    let negative = replaced(FIG15, "weight = 30.0", "weight = -30.0");
    assert_eq!(
        field_of(&build_error(&negative)),
        "problem.levels[2].goals[0].weight"
    );
    let lmga = replaced(FIG15, "kind = \"psmga\"", "kind = \"lmga\"");
    assert_eq!(field_of(&build_error(&lmga)), "problem.levels[2].goals");
    let unknown = replaced(FIG06, "seed = 1", "seed = 1\npopulaton = 10");
    assert!(matches!(
        build_error(&unknown),
        ScenarioError::Invalid { .. } | ScenarioError::Parse { .. }
    ));
}

#[test]
fn no_feasible_individual_returns_the_safest_input() {
    let mut c = LmgaController::new(
        lmga_support::problem(&lmga_support::order_a(), 20),
        LmgaSettings::default(),
    )
    .expect("controller");
    // u(k−1) = 95 % is 15 % above the bound: no move within ±5 %/s reaches [20, 80].
    let obs = Observation {
        step: 0,
        time: 0.0,
        outputs: &[50.0, 30.0],
        plant_state: strata::observation::PlantState::new(&[50.0, 30.0]),
        previous_input: &[95.0],
        reference: &[f64::NAN; 2],
        measured_disturbances: &[],
    };
    let out = c.compute(&obs).expect("a status, not an error");
    assert_eq!(out.status, ControlStatus::NoFeasibleCandidate);
    assert!((out.input[0] - 80.0).abs() < 1e-12, "{:?}", out.input);
}

#[test]
fn hard_output_bounds_that_cannot_be_met_give_a_status() {
    let mut problem = lmga_support::problem(&lmga_support::order_a(), 20);
    // Every prediction from y1 = 80 leaves y1 ≤ 10 at once: all individuals die.
    problem.bounds.output[0] = strata::problem::Interval {
        low: 0.0,
        high: 10.0,
    };
    // Soft, the same bound is not lethal: the GA finds feasible individuals.
    let mut soft = LmgaController::new(problem.clone(), LmgaSettings::default()).expect("soft");
    problem.output_limits = vec![OutputLimit::Hard; 2];
    let mut c = LmgaController::new(problem, LmgaSettings::default()).expect("controller");
    let obs = Observation {
        step: 0,
        time: 0.0,
        outputs: &[80.0, 0.0],
        plant_state: strata::observation::PlantState::new(&[80.0, 0.0]),
        previous_input: &[30.0],
        reference: &[f64::NAN; 2],
        measured_disturbances: &[],
    };
    let out = c.compute(&obs).expect("a status, not an error");
    assert_eq!(out.status, ControlStatus::NoFeasibleCandidate);
    assert!((out.input[0] - 30.0).abs() < 1e-12);
    let out = soft.compute(&obs).expect("a status, not an error");
    assert_eq!(out.status, ControlStatus::Solved);
}
