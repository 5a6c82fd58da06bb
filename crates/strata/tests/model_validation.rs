//! The model validations registered in `strata reproduce` also pass as tests.

use strata::catalogue::experiments;

fn run(id: &str) {
    let experiment = experiments()
        .into_iter()
        .find(|e| e.id == id)
        .unwrap_or_else(|| panic!("experiment {id} is registered"));
    let result = (experiment.run)().unwrap_or_else(|e| panic!("{id} runs: {e}"));
    assert!(!result.checks.is_empty());
    let failed: Vec<_> = result.checks.iter().filter(|c| !c.pass).collect();
    for c in &result.checks {
        eprintln!(
            "{}: expected {} measured {} ({})",
            c.name, c.expected, c.measured, c.detail
        );
    }
    assert!(failed.is_empty(), "failed checks: {failed:#?}");
}

#[test]
fn cstr_steady_states_linearisation_and_step_responses() {
    run("cstr-model");
}

#[test]
fn two_tank_equilibrium_relation() {
    run("two-tank-model");
}

#[test]
fn robot_step_responses_from_rest() {
    run("robot-model");
}
