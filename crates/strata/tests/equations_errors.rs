//! Equation plants in scenario files: every kind of mistake gives `ScenarioError::Invalid`
//! naming the field, the column where it applies and what is accepted; nothing panics.

use strata::scenario::{Scenario, ScenarioError};

/// A small valid two-tank plant written as equations, with a hold controller; `{PLANT}` is
/// replaced by extra `[plant]` keys and `{TABLES}` by the expression tables.
const TEMPLATE: &str = r#"
name = "t"
duration = 10.0
[plant]
kind = "equations"
sample_time = 1.0
states = [{ name = "h1", unit = "cm" }, { name = "h2", unit = "cm" }]
inputs = [{ name = "u", unit = "V" }]
{PLANT}
[plant.parameters]
A1 = 28.0
A2 = 32.0
a1 = 0.071
a2 = 0.057
g = 981.0
k = 3.33
{TABLES}
[initial]
state = { h1 = 12.0, h2 = 12.0 }
input = { u = 3.0 }
[controller]
kind = "hold"
"#;

const GOOD: &str = r#"
[plant.let]
q1 = "a1*sqrt(2*g*h1)"
[plant.der]
h1 = "(k*u - q1)/A1"
h2 = "(q1 - a2*sqrt(2*g*h2))/A2"
"#;

fn scenario(plant: &str, tables: &str) -> String {
    TEMPLATE
        .replace("{PLANT}", plant)
        .replace("{TABLES}", tables)
}

fn error(plant: &str, tables: &str) -> (String, String, String) {
    let text = scenario(plant, tables);
    let result = Scenario::from_toml_str(&text, "test.toml").and_then(|s| s.build());
    match result {
        Err(ScenarioError::Invalid {
            field,
            problem,
            accepted,
            ..
        }) => (field, problem, accepted),
        Err(other) => panic!("expected Invalid, got {other}"),
        Ok(_) => panic!("expected an error for:\n{text}"),
    }
}

#[test]
fn the_valid_plant_builds_and_runs() {
    let mut built = Scenario::from_toml_str(&scenario("", GOOD), "test.toml")
        .and_then(|s| s.build())
        .unwrap();
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none());
    assert_eq!(outcome.trajectory.len(), 10);
}

#[test]
fn unknown_name_points_at_the_column_and_lists_known_names() {
    let tables = GOOD.replace("(k*u - q1)/A1", "(k*u - q1)/A3");
    let (field, problem, accepted) = error("", &tables);
    assert_eq!(field, "plant.der.h1");
    assert!(problem.contains("column 12"), "{problem}");
    assert!(problem.contains("unknown name `A3`"), "{problem}");
    assert!(problem.contains("line "), "{problem}");
    assert!(accepted.contains("h1, h2, u, A1"), "{accepted}");
}

#[test]
fn syntax_error_points_at_the_column() {
    let tables = GOOD.replace("(k*u - q1)/A1", "(k*u - * q1)/A1");
    let (field, problem, _) = error("", &tables);
    assert_eq!(field, "plant.der.h1");
    assert!(problem.contains("column 8"), "{problem}");
}

#[test]
fn a_state_without_an_equation() {
    let tables = GOOD.replace("h2 = \"(q1 - a2*sqrt(2*g*h2))/A2\"", "");
    let (field, problem, accepted) = error("", &tables);
    assert_eq!(field, "plant.der.h2");
    assert!(problem.contains("no equation"), "{problem}");
    assert!(accepted.contains("h1, h2"), "{accepted}");
}

#[test]
fn an_equation_for_an_unknown_state() {
    let tables = format!("{GOOD}h3 = \"0\"\n");
    let (field, problem, _) = error("", &tables);
    assert_eq!(field, "plant.der.h3");
    assert!(problem.contains("not a state"), "{problem}");
}

#[test]
fn a_name_used_twice() {
    let (field, problem, _) = error("", &GOOD.replace("q1 = ", "k = "));
    assert_eq!(field, "plant.let.k");
    assert!(problem.contains("already a parameter"), "{problem}");
    let plant = "outputs = [{ name = \"h1\" }, { name = \"h1\" }]";
    let (field, _, _) = error(plant, GOOD);
    assert_eq!(field, "plant.outputs[1].name");
}

#[test]
fn a_forward_reference_or_cycle_in_let() {
    let tables = GOOD.replace(
        "q1 = \"a1*sqrt(2*g*h1)\"",
        "q1 = \"q2*2\"\nq2 = \"a1*sqrt(2*g*h1)\"",
    );
    let (field, problem, accepted) = error("", &tables);
    assert_eq!(field, "plant.let.q1");
    assert!(problem.contains("column 1"), "{problem}");
    assert!(problem.contains("later let"), "{problem}");
    assert!(accepted.contains("file order"), "{accepted}");
    let (_, problem, _) = error("", &GOOD.replace("a1*sqrt(2*g*h1)", "q1 + 1"));
    assert!(problem.contains("refers to itself"), "{problem}");
}

#[test]
fn a_name_that_shadows_a_function_or_constant() {
    let (field, problem, _) = error("", &GOOD.replace("q1 = ", "exp = "));
    assert_eq!(field, "plant.let.exp");
    assert!(problem.contains("built-in function"), "{problem}");
    let plant = "outputs = [{ name = \"h1\" }]";
    let text = scenario(plant, GOOD).replace("name = \"h2\"", "name = \"pi\"");
    let err = Scenario::from_toml_str(&text, "t.toml")
        .and_then(|s| s.build())
        .unwrap_err();
    assert!(err.to_string().contains("plant.states[1].name"), "{err}");
}

#[test]
fn a_function_used_as_a_value_or_an_unknown_function() {
    let (_, problem, _) = error("", &GOOD.replace("sqrt(2*g*h1)", "sqrt"));
    assert!(problem.contains("is a function"), "{problem}");
    let (_, problem, accepted) = error("", &GOOD.replace("sqrt(2*g*h1)", "squareroot(h1)"));
    assert!(problem.contains("not a function"), "{problem}");
    assert!(accepted.contains("sqrt"), "{accepted}");
}

#[test]
fn a_unit_with_control_characters() {
    let text = scenario("", GOOD).replace("unit = \"cm\" }, {", "unit = \"c\\u0007m\" }, {");
    let err = Scenario::from_toml_str(&text, "t.toml")
        .and_then(|s| s.build())
        .unwrap_err();
    let message = err.to_string();
    assert!(message.contains("plant.states[0].unit"), "{message}");
    assert!(message.contains("U+0007"), "{message}");
}

#[test]
fn a_parameter_string_that_is_not_a_number() {
    let text = scenario("", GOOD).replace("k = 3.33", "k = \"three\"");
    let err = Scenario::from_toml_str(&text, "t.toml")
        .and_then(|s| s.build())
        .unwrap_err();
    let message = err.to_string();
    assert!(message.contains("plant.parameters.k"), "{message}");
    assert!(message.contains("not a number"), "{message}");
    // A number written as a string is read as that number.
    let text = scenario("", GOOD).replace("k = 3.33", "k = \"3.33\"");
    assert!(
        Scenario::from_toml_str(&text, "t.toml")
            .and_then(|s| s.build())
            .is_ok()
    );
}

#[test]
fn a_very_long_or_very_deep_expression_is_a_clear_error() {
    let long = format!("h1{}", "+h1".repeat(40_000));
    let (field, problem, _) = error("", &GOOD.replace("(k*u - q1)/A1", &long));
    assert_eq!(field, "plant.der.h1");
    assert!(problem.contains("limit of 10000"), "{problem}");
    let deep = format!("{}h1{}", "(".repeat(3_000), ")".repeat(3_000));
    let (_, problem, _) = error("", &GOOD.replace("(k*u - q1)/A1", &deep));
    assert!(problem.contains("nested more than 256"), "{problem}");
    let deep = format!("{}h1{}", "(".repeat(10_000), ")".repeat(10_000));
    let (_, problem, _) = error("", &GOOD.replace("(k*u - q1)/A1", &deep));
    assert!(problem.contains("limit"), "{problem}");
}

#[test]
fn ten_thousand_states_is_a_documented_limit() {
    let states: Vec<String> = (0..10_000)
        .map(|i| format!("{{ name = \"x{i}\" }}"))
        .collect();
    let text = scenario("", GOOD).replace(
        "states = [{ name = \"h1\", unit = \"cm\" }, { name = \"h2\", unit = \"cm\" }]",
        &format!("states = [{}]", states.join(", ")),
    );
    let err = Scenario::from_toml_str(&text, "t.toml")
        .and_then(|s| s.build())
        .unwrap_err();
    let message = err.to_string();
    assert!(message.contains("plant.states"), "{message}");
    assert!(message.contains("limit of 1000"), "{message}");
}

#[test]
fn the_wrong_table_for_the_kind() {
    let (field, _, accepted) = error("", &GOOD.replace("[plant.der]", "[plant.next]"));
    assert_eq!(field, "plant.next");
    assert!(accepted.contains("difference_equations"), "{accepted}");
}

#[test]
fn outputs_must_not_depend_on_inputs() {
    let plant = "outputs = [{ name = \"level\", unit = \"V\" }]";
    let tables = format!("{GOOD}[plant.output]\nlevel = \"h1 + u\"\n");
    let (field, problem, _) = error(plant, &tables);
    assert_eq!(field, "plant.output.level");
    assert!(problem.contains("input"), "{problem}");
    assert!(problem.contains("column 6"), "{problem}");
}

#[test]
fn equation_fields_on_a_built_in_plant_are_refused() {
    let text = r#"
name = "t"
duration = 10.0
[plant]
kind = "two_tank"
[plant.der]
y1 = "0"
[initial]
state = { y1 = 1.0, y2 = 1.0 }
input = { u = 20.0 }
[controller]
kind = "hold"
"#;
    let err = Scenario::from_toml_str(text, "t.toml")
        .and_then(|s| s.build())
        .unwrap_err();
    assert!(err.to_string().contains("plant.der"), "{err}");
}

#[test]
fn uncertainty_of_an_unknown_parameter_or_outside_the_interval() {
    let (field, _, _) = error("uncertainty = { nope = 1.0 }", GOOD);
    assert_eq!(field, "plant.uncertainty.nope");
    let (field, problem, _) = error("uncertainty = { k = [4.0, 5.0] }", GOOD);
    assert_eq!(field, "plant.uncertainty.k");
    assert!(problem.contains("does not contain"), "{problem}");
}

#[test]
fn a_missing_sample_time_and_an_unknown_time_unit() {
    let text = scenario("", GOOD).replace("sample_time = 1.0\n", "");
    let err = Scenario::from_toml_str(&text, "t.toml")
        .and_then(|s| s.build())
        .unwrap_err();
    assert!(err.to_string().contains("plant.sample_time"), "{err}");
    let (field, _, accepted) = error("time_unit = \"days\"", GOOD);
    assert_eq!(field, "plant.time_unit");
    assert!(accepted.contains("min"), "{accepted}");
}

#[test]
fn non_finite_values_stop_the_run_naming_the_step() {
    // sqrt of a negative level: the tank empties below zero under a negative inflow.
    let text = scenario("", GOOD).replace("input = { u = 3.0 }", "input = { u = -300.0 }");
    let mut built = Scenario::from_toml_str(&text, "t.toml")
        .and_then(|s| s.build())
        .unwrap();
    let outcome = built.run(&mut |_, _| {});
    let error = outcome.error.expect("the run stops").to_string();
    assert!(error.contains("h1"), "{error}");
    assert!(error.contains("step"), "{error}");
}
