//! The documented maximums of scenario files: each shipped scenario with one value pushed over
//! its limit is refused with an error naming the field, the value and the limit; sizes that
//! overflow are errors, not panics; and the estimated work of a run is bounded.

use std::path::Path;

use strata::scenario::limits::{
    MAX_CONTROL_HORIZON, MAX_EVENTS, MAX_GENERATIONS, MAX_GRID_POINTS, MAX_ITERATIONS,
    MAX_POPULATION, MAX_PREDICTION_HORIZON, MAX_QUOTED_CHARS,
};
use strata::scenario::{Scenario, ScenarioError};

fn shipped(relative: &str) -> toml::Table {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(relative);
    let text = std::fs::read_to_string(&path).expect("shipped scenario");
    text.parse().expect("shipped scenario parses")
}

/// Sets `value` at the dotted `path` of `table`, creating tables on the way.
fn set(table: &mut toml::Table, path: &str, value: toml::Value) {
    let mut keys: Vec<&str> = path.split('.').collect();
    let last = keys.pop().expect("a key");
    let mut here = table;
    for key in keys {
        here = here
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("a table");
    }
    here.insert(last.to_string(), value);
}

fn build(table: &toml::Table) -> Result<(), ScenarioError> {
    let text = toml::to_string(table).expect("serialises");
    Scenario::from_toml_str(&text, "test.toml")?
        .build()
        .map(|_| ())
}

/// The error of `file` with `value` at `path`: its field and its message.
fn refused(file: &str, path: &str, value: toml::Value) -> (String, String) {
    let mut table = shipped(file);
    set(&mut table, path, value);
    match build(&table) {
        Err(error @ ScenarioError::Invalid { .. }) => {
            let ScenarioError::Invalid { field, .. } = &error else {
                unreachable!()
            };
            (field.clone(), error.to_string())
        }
        other => panic!("{file} with {path} over its limit: {other:?}"),
    }
}

fn int(v: usize) -> toml::Value {
    toml::Value::Integer(i64::try_from(v).expect("fits"))
}

#[test]
fn every_shipped_scenario_is_within_the_limits() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut count = 0;
    for dir in std::fs::read_dir(&root).expect("scenarios/") {
        let dir = dir.expect("entry").path();
        for file in std::fs::read_dir(&dir).expect("a directory") {
            let file = file.expect("entry").path();
            if file.extension().is_some_and(|e| e == "toml") {
                let text = std::fs::read_to_string(&file).expect("readable");
                if text.contains("\n[sweep]") {
                    // A campaign: every variant is built.
                    let sweep = strata::sweep::Sweep::from_toml_str(&text, "sweep.toml")
                        .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
                    assert!(!sweep.is_empty());
                    count += 1;
                    continue;
                }
                let scenario =
                    Scenario::from_toml_str(&text, &file.display().to_string()).expect("parses");
                if let Err(e) = scenario.build() {
                    panic!("{}: {e}", file.display());
                }
                count += 1;
            }
        }
    }
    assert!(count >= 30, "{count} scenarios");
}

#[test]
fn prediction_horizon_over_its_limit_names_the_field_and_the_limit() {
    let (field, message) = refused(
        "robot/epsac_setpoint.toml",
        "problem.prediction_horizon",
        int(MAX_PREDICTION_HORIZON + 1),
    );
    assert_eq!(field, "problem.prediction_horizon");
    assert!(
        message.contains("10001") && message.contains("10000"),
        "{message}"
    );
}

#[test]
fn the_largest_integer_as_a_horizon_is_an_error_not_a_panic() {
    for key in [
        "prediction_horizon",
        "control_horizon",
        "first_sample",
        "block",
    ] {
        let (field, _) = refused(
            "robot/epsac_setpoint.toml",
            &format!("problem.{key}"),
            toml::Value::Integer(i64::MAX),
        );
        assert_eq!(field, format!("problem.{key}"));
    }
}

#[test]
fn control_horizon_and_block_have_limits() {
    let (field, message) = refused(
        "robot/epsac_setpoint.toml",
        "problem.control_horizon",
        int(MAX_CONTROL_HORIZON + 1),
    );
    assert_eq!(field, "problem.control_horizon");
    assert!(message.contains("1000"), "{message}");
    // block ≤ N2 (here N2 = prediction_horizon of the file).
    let mut table = shipped("robot/epsac_setpoint.toml");
    let n2 = table["problem"]["prediction_horizon"]
        .as_integer()
        .expect("N2");
    set(
        &mut table,
        "problem.control_horizon",
        toml::Value::Integer(1),
    );
    set(&mut table, "problem.block", toml::Value::Integer(n2 + 1));
    match build(&table) {
        Err(ScenarioError::Invalid { field, .. }) => assert_eq!(field, "problem.block"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn ga_sizes_have_limits() {
    for (key, limit) in [
        ("population", MAX_POPULATION),
        ("generations", MAX_GENERATIONS),
    ] {
        let (field, message) = refused(
            "two_tank/fig05.toml",
            &format!("controller.{key}"),
            int(limit + 1),
        );
        assert_eq!(field, format!("controller.{key}"));
        assert!(message.contains(&limit.to_string()), "{message}");
    }
    let (field, _) = refused(
        "two_tank/fig06_grid.toml",
        "controller.grid_points",
        int(MAX_GRID_POINTS + 1),
    );
    assert_eq!(field, "controller.grid_points");
    let (field, _) = refused(
        "two_tank/fig05.toml",
        "controller.grid_comparison_points",
        int(MAX_GRID_POINTS + 1),
    );
    assert_eq!(field, "controller.grid_comparison_points");
}

#[test]
fn iterations_have_limits() {
    let (field, message) = refused(
        "robot/epsac_setpoint.toml",
        "controller.epsac.max_iterations",
        int(MAX_ITERATIONS + 1),
    );
    assert_eq!(field, "controller.max_iterations");
    assert!(message.contains("10000"), "{message}");
    let (field, _) = refused(
        "robot/nmpc_setpoint.toml",
        "controller.max_iterations",
        int(MAX_ITERATIONS + 1),
    );
    assert_eq!(field, "controller.max_iterations");
}

#[test]
fn events_have_a_limit() {
    let mut table = shipped("two_tank/open_loop.toml");
    let event: toml::Value = toml::from_str::<toml::Table>("t = 1.0")
        .map(toml::Value::Table)
        .expect("event");
    set(
        &mut table,
        "events",
        toml::Value::Array(vec![event; MAX_EVENTS + 1]),
    );
    match build(&table) {
        Err(e @ ScenarioError::Invalid { .. }) => {
            let message = e.to_string();
            assert!(message.starts_with("field `events"), "{message}");
            assert!(message.contains("100000"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_work_of_a_run_is_bounded_and_the_message_says_what_to_reduce() {
    // Each value within its own limit, together far above the work limit.
    let mut table = shipped("two_tank/fig05.toml");
    set(&mut table, "duration", toml::Value::Float(100_000.0));
    set(&mut table, "problem.prediction_horizon", int(1000));
    set(&mut table, "controller.population", int(1000));
    set(&mut table, "controller.generations", int(1000));
    match build(&table) {
        Err(e @ ScenarioError::Invalid { .. }) => {
            let message = e.to_string();
            assert!(message.contains("model steps"), "{message}");
            assert!(message.contains("reduce duration"), "{message}");
            assert!(message.contains("--allow-large"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // Asked for on purpose, the same run builds (each size within its own limit)...
    let text = toml::to_string(&table).expect("serialises");
    let large = Scenario::from_toml_str(&text, "large.toml").expect("parses");
    assert!(large.clone().allow_large(true).build().is_ok());
    // ... but a size over its own limit is still refused.
    set(&mut table, "controller.population", int(MAX_POPULATION + 1));
    let text = toml::to_string(&table).expect("serialises");
    let over = Scenario::from_toml_str(&text, "over.toml").expect("parses");
    assert!(over.allow_large(true).build().is_err());
    // The same file with the shipped sizes builds.
    build(&shipped("two_tank/fig05.toml")).expect("shipped sizes build");
    // EPSAC at the horizon limits is refused by the work estimate, not allocated.
    let mut table = shipped("robot/epsac_setpoint.toml");
    set(
        &mut table,
        "problem.prediction_horizon",
        int(MAX_PREDICTION_HORIZON),
    );
    set(
        &mut table,
        "problem.control_horizon",
        int(MAX_CONTROL_HORIZON),
    );
    set(&mut table, "duration", toml::Value::Float(1000.0));
    match build(&table) {
        Err(ScenarioError::Invalid { field, problem, .. }) => {
            assert_eq!(field, "controller", "{problem}");
            assert!(problem.contains("model steps"), "{problem}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn parse_errors_and_quoted_values_are_cut() {
    let long = "x".repeat(1_000_000);
    let text = format!("name = \"{long}");
    let (message, location) = match Scenario::from_toml_str(&text, "long.toml") {
        Err(e) => (e.to_string(), e.location()),
        Ok(_) => panic!("an unterminated string parses"),
    };
    assert!(message.len() < 2_000, "{} bytes", message.len());
    assert_eq!(location.map(|(line, _)| line), Some(1), "{message}");
    assert!(message.contains('…'), "{message}");
    // An unknown state name of a megabyte, quoted in the problem.
    let mut table = shipped("two_tank/open_loop.toml");
    set(
        &mut table,
        &format!("initial.state.{}", "z".repeat(1_000_000)),
        toml::Value::Float(1.0),
    );
    match build(&table) {
        Err(e @ ScenarioError::Invalid { .. }) => {
            let message = e.to_string();
            assert!(
                message.chars().count() < 4 * MAX_QUOTED_CHARS + 200,
                "{} characters",
                message.chars().count()
            );
        }
        other => panic!("{other:?}"),
    }
}
