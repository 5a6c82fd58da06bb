//! Scenario files that say something that would not happen as written are refused naming the
//! field (or, for an event after the end of the run, built with a warning).

use strata::scenario::{Scenario, ScenarioError};

const CSTR: &str = include_str!("../../../scenarios/cstr/epsac_fig2.toml");
const FIG06: &str = include_str!("../../../scenarios/two_tank/fig06.toml");

fn field_of(text: &str) -> String {
    match Scenario::from_toml_str(text, "strict.toml").and_then(|s| s.build()) {
        Err(ScenarioError::Invalid { field, .. }) => field,
        Err(other) => panic!("not a field error: {other}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

#[test]
fn an_event_that_changes_nothing_is_refused() {
    assert_eq!(
        field_of(&format!("{CSTR}\n[[events]]\nt = 500.0\n")),
        "events[5]"
    );
}

#[test]
fn two_events_changing_one_thing_at_one_time_are_refused() {
    let text = format!("{CSTR}\n[[events]]\nt = 400.0\nreference = {{ c_B = 0.85 }}\n");
    assert_eq!(field_of(&text), "events[5].reference.c_B");
    let text = format!("{CSTR}\n[[events]]\nt = 1100.0\nplant = {{ theta0 = 99.0 }}\n");
    assert_eq!(field_of(&text), "events[5].plant.theta0");
    // Two things at one time, or one thing at two times, are fine.
    let text = format!("{CSTR}\n[[events]]\nt = 400.0\nplant = {{ theta0 = 99.0 }}\n");
    assert!(
        Scenario::from_toml_str(&text, "ok.toml")
            .unwrap()
            .build()
            .is_ok()
    );
}

#[test]
fn an_event_after_the_end_is_a_warning() {
    let text = format!("{CSTR}\n[[events]]\nt = 9000.0\nreference = {{ c_B = 0.9 }}\n");
    let built = Scenario::from_toml_str(&text, "late.toml")
        .unwrap()
        .build()
        .expect("a late event is valid");
    assert_eq!(built.warnings.len(), 1);
    assert!(built.warnings[0].contains("events[5]") && built.warnings[0].contains("never happens"));
    let shipped = Scenario::from_toml_str(CSTR, "fig2.toml")
        .unwrap()
        .build()
        .unwrap();
    assert!(shipped.warnings.is_empty());
}

#[test]
fn duplicate_goal_names_are_refused() {
    let text = FIG06.replacen("name = \"g2\"", "name = \"g1\"", 1);
    assert_ne!(text, FIG06);
    assert_eq!(field_of(&text), "problem.levels[1].goals[0].name");
}

#[test]
fn integration_keys_on_a_discrete_plant_are_refused() {
    let text = FIG06.replacen(
        "kind = \"two_tank\"",
        "kind = \"two_tank\"\nsubsteps = 4",
        1,
    );
    assert_ne!(text, FIG06);
    assert_eq!(field_of(&text), "plant.substeps");
    let text = FIG06.replacen(
        "kind = \"two_tank\"",
        "kind = \"two_tank\"\nintegrator = \"euler\"",
        1,
    );
    assert_eq!(field_of(&text), "plant.integrator");
}

#[test]
fn a_tracking_controller_with_no_reference_is_refused() {
    let text = CSTR.replacen("reference = { c_B = 1.09 }\n", "", 1);
    assert_ne!(text, CSTR);
    // The events still set references: accepted.
    assert!(
        Scenario::from_toml_str(&text, "ok.toml")
            .unwrap()
            .build()
            .is_ok()
    );
    let none = text
        .replace("[[events]]\nt = 400.0\nreference = { c_B = 0.8 }\n", "")
        .replace("[[events]]\nt = 2300.0\nreference = { c_B = 1.09 }\n", "");
    assert_eq!(field_of(&none), "initial.reference");
    let nmpc = include_str!("../../../scenarios/cstr/nmpc_fig2.toml")
        .replacen("reference = { c_B = 1.09 }\n", "", 1)
        .replace("[[events]]\nt = 400.0\nreference = { c_B = 0.8 }\n", "")
        .replace("[[events]]\nt = 2300.0\nreference = { c_B = 1.09 }\n", "");
    assert_eq!(field_of(&nmpc), "initial.reference");
}
