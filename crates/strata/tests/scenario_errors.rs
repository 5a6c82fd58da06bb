//! A scenario file with several mistakes reports them all at once, each at its own line, and
//! the work estimate of a run is each controller's own (PANOC's iterations counted).

use strata::scenario::{Scenario, ScenarioError};

const ROBOT: &str = include_str!("../../../scenarios/robot/nmpc_setpoint.toml");

/// The 1-based line of `text` that starts with `start`.
fn line_of(text: &str, start: &str) -> usize {
    text.lines()
        .position(|l| l.starts_with(start))
        .map(|i| i + 1)
        .unwrap_or_else(|| panic!("no line starts with {start}"))
}

fn build_error(text: &str) -> ScenarioError {
    match Scenario::from_toml_str(text, "errors.toml").and_then(|s| s.build()) {
        Err(e) => e,
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

/// Field and line of every error.
fn fields_and_lines(error: &ScenarioError) -> Vec<(String, Option<usize>)> {
    error
        .errors()
        .into_iter()
        .map(|e| match e {
            ScenarioError::Invalid {
                field, location, ..
            } => (field.clone(), location.map(|(line, _)| line)),
            other => panic!("{other:?}"),
        })
        .collect()
}

#[test]
fn every_error_of_a_file_is_reported_with_its_own_line() {
    let text = ROBOT
        .replace("state = { phi = 0.0,", "state = { phi = 0.0, theta = 1.0,")
        .replace("T2 = [-10.0, 10.0]", "T3 = [-10.0, 10.0]")
        .replace(
            "kind = \"nmpc\" ",
            "kind = \"nmpc\"\ntolerance = -1.0\nhessian = \"newton\"\nspeed = 3\n",
        );
    let error = build_error(&text);
    let found = fields_and_lines(&error);
    let expected = [
        ("initial.state.theta", line_of(&text, "state = ")),
        ("bounds.input.T3", line_of(&text, "T3 = ")),
        ("controller.hessian", line_of(&text, "hessian = ")),
        ("controller.speed", line_of(&text, "speed = ")),
    ];
    for (field, line) in expected {
        assert!(
            found.contains(&(field.to_string(), Some(line))),
            "{field} at line {line} in {found:?}"
        );
    }
    // Each error on its own line of the message, the later ones with their line and column.
    let message = error.to_string();
    assert!(message.lines().count() >= expected.len(), "{message}");
    let speed = line_of(&text, "speed = ");
    assert!(
        message.contains(&format!(
            "\n{speed}:9: field `controller.speed`: unknown key"
        )),
        "{message}"
    );
}

#[test]
fn an_unknown_key_is_reported_at_its_own_line_not_at_the_header() {
    let text = ROBOT.replace("kind = \"nmpc\" ", "kind = \"nmpc\"\nmax_iteration = 5\n");
    let error = build_error(&text);
    assert_eq!(
        fields_and_lines(&error),
        [(
            "controller.max_iteration".to_string(),
            Some(line_of(&text, "max_iteration ="))
        )]
    );
    let message = error.to_string();
    assert!(
        message.contains("unknown key") && message.contains("max_iterations"),
        "{message}"
    );
}

#[test]
fn the_number_of_errors_reported_is_bounded() {
    let many: String = (0..50).map(|i| format!("unknown_{i:02} = 1\n")).collect();
    let text = ROBOT.replace("kind = \"nmpc\" ", &format!("kind = \"nmpc\"\n{many}"));
    match build_error(&text) {
        ScenarioError::Several { errors, omitted } => {
            assert_eq!(errors.len(), strata::scenario::limits::MAX_REPORTED_ERRORS);
            assert_eq!(omitted, 50 - errors.len());
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn panoc_iterations_count_in_the_work_estimate() {
    // Within its own limit, PANOC's iteration cap makes the run too long; the SQP's cap
    // (max_iterations, not used by PANOC) does not.
    let text = ROBOT.replace(
        "kind = \"nmpc\" ",
        "kind = \"nmpc\"\nnlp_solver = \"panoc\"\npanoc_max_iterations = 1000000\n",
    );
    let text = text.replace("duration = 10.0", "duration = 10000.0");
    match build_error(&text) {
        ScenarioError::Invalid { field, problem, .. } => {
            assert_eq!(field, "controller", "{problem}");
            assert!(problem.contains("model steps"), "{problem}");
        }
        other => panic!("{other:?}"),
    }
    let sqp = ROBOT.replace(
        "kind = \"nmpc\" ",
        "kind = \"nmpc\"\npanoc_max_iterations = 1000000\n",
    );
    assert!(
        Scenario::from_toml_str(&sqp, "sqp.toml")
            .and_then(|s| s.build())
            .is_ok()
    );
}
