//! End-to-end tests of the `strata` binary: outputs of `run`, the `reproduce` contract, and the
//! bad-input paths (clear message, exit status 2, nothing written).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn strata(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .output()
        .expect("the strata binary runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("strata-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary directory");
    dir
}

fn repo_file(relative: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
        .display()
        .to_string()
}

const VALID: &str = r#"
name = "tank"
duration = 20.0
[plant]
kind = "two_tank"
[initial]
state = { y1 = 80.0, y2 = 0.0 }
input = { u = 20.0 }
[bounds.input]
u = [20.0, 80.0]
[controller]
kind = "hold"
"#;

/// Writes a scenario, runs it, and returns (exit code, stderr, whether the out dir exists).
fn run_text(name: &str, text: &str) -> (i32, String, bool) {
    let dir = temp_dir(name);
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).expect("scenario written");
    let out = dir.join("out");
    let output = strata(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stderr).to_string(),
        out.exists(),
    )
}

fn assert_bad_input(name: &str, text: &str, must_mention: &[&str]) {
    let (code, stderr, out_exists) = run_text(name, text);
    assert_eq!(code, 2, "{name}: exit status 2 expected, stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{name}: panic: {stderr}");
    assert!(
        stderr.contains("scenario.toml"),
        "{name}: names the file: {stderr}"
    );
    for m in must_mention {
        assert!(
            stderr.contains(m),
            "{name}: message should mention `{m}`: {stderr}"
        );
    }
    assert!(!out_exists, "{name}: nothing may be written on bad input");
}

#[test]
fn run_writes_the_three_outputs() {
    let dir = temp_dir("valid");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, VALID).unwrap();
    let out = dir.join("out");
    let output = strata(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,x.y1,x.y2,y.y1,y.y2,u.u,ref.y1,ref.y2,status,iterations,compute_us,feedback_us,preparation_us"
    );
    assert_eq!(lines.count(), 20);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"], "tank");
    assert_eq!(summary["steps"], 20);
    assert_eq!(summary["final_inputs"]["u"], 20.0);
    assert!(summary["final_outputs"]["y1"].as_f64().unwrap() < 80.0);
    for key in ["median", "p95", "max"] {
        assert!(summary["compute_time_us"][key].as_f64().is_some());
    }
    assert_eq!(summary["violations"]["u.u.low"], 0);
    let svg = std::fs::read_to_string(out.join("plot.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("y1 [%]") && svg.contains("u [%]"));
}

#[test]
fn every_shipped_open_loop_scenario_runs() {
    for file in [
        "scenarios/two_tank/open_loop.toml",
        "scenarios/robot/open_loop.toml",
        "scenarios/cstr/hold_disturbances.toml",
    ] {
        let out = temp_dir(&file.replace('/', "_"));
        let output = strata(&["run", &repo_file(file), "--out", out.to_str().unwrap()]);
        assert!(
            output.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        assert!(out.join("plot.svg").exists());
    }
}

#[test]
fn missing_file() {
    let dir = temp_dir("missing");
    let out = dir.join("out");
    let output = strata(&[
        "run",
        "/nonexistent/scenario.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("/nonexistent/scenario.toml"), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn unknown_plant() {
    assert_bad_input(
        "unknown-plant",
        &VALID.replace("two_tank", "three_tank"),
        &["plant.kind", "three_tank", "two_tank, robot, cstr"],
    );
}

#[test]
fn unknown_field_names_the_line() {
    assert_bad_input(
        "unknown-field",
        &VALID.replace("duration = 20.0", "duration = 20.0\nspeed = 3"),
        &["scenario.toml:4:1: unknown field `speed`", "4 | speed = 3"],
    );
}

#[test]
fn wrong_dimension_of_a_bound() {
    assert_bad_input(
        "wrong-dimension",
        &VALID.replace("u = [20.0, 80.0]", "u = [20.0]"),
        &[&format!(
            "scenario.toml:{}:5: invalid length 1",
            VALID.lines().position(|l| l == "u = [20.0, 80.0]").unwrap() + 1
        )],
    );
}

#[test]
fn missing_state() {
    assert_bad_input(
        "missing-state",
        &VALID.replace("y1 = 80.0, ", ""),
        &["initial.state.y1", "missing"],
    );
}

#[test]
fn nan_initial_state() {
    assert_bad_input(
        "nan",
        &VALID.replace("y1 = 80.0", "y1 = nan"),
        &["initial.state.y1", "finite"],
    );
}

#[test]
fn lower_bound_above_upper_bound() {
    assert_bad_input(
        "low-above-high",
        &VALID.replace("u = [20.0, 80.0]", "u = [80.0, 20.0]"),
        &["bounds.input.u", "low ≤ high"],
    );
}

#[test]
fn negative_sample_time() {
    assert_bad_input(
        "negative-ts",
        &VALID.replace(
            "kind = \"two_tank\"",
            "kind = \"robot\"\nsample_time = -0.1",
        ),
        &["plant.sample_time", "> 0"],
    );
}

#[test]
fn unknown_parameter_and_signal() {
    assert_bad_input(
        "unknown-parameter",
        &VALID.replace("[initial]", "[plant.parameters]\nzeta = 1.0\n[initial]"),
        &["plant.parameters", "zeta", "a, b"],
    );
    assert_bad_input(
        "unknown-signal",
        &VALID.replace("u = [20.0, 80.0]", "v = [20.0, 80.0]"),
        &["bounds.input.v", "u"],
    );
}

#[test]
fn every_error_of_a_file_is_printed_on_its_own_line_with_its_location() {
    let text = VALID
        .replace("y2 = 0.0", "y3 = 0.0")
        .replace("kind = \"hold\"", "kind = \"hold\"\nspeed = 3");
    let (code, stderr, _) = run_text("several-errors", &text);
    assert_eq!(code, 2, "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("scenario.toml:7:") && l.contains("initial.state.y3")),
        "{stderr}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.contains("scenario.toml:13:9: field `controller.speed`: unknown key")),
        "{stderr}"
    );
}

#[test]
fn unknown_controller() {
    assert_bad_input(
        "unknown-controller",
        &VALID.replace("kind = \"hold\"", "kind = \"pid\""),
        &["controller.kind", "pid", "hold"],
    );
}

#[test]
fn problem_estimator_and_controller_errors_name_the_section() {
    let problem = "[problem]\nprediction_horizon = 5\n[problem.tracking]\n\n";
    let epsac = VALID.replace(
        "[controller]\nkind = \"hold\"",
        &format!("{problem}[controller]\nkind = \"epsac\""),
    );
    assert_bad_input(
        "old-key",
        &epsac.replace(
            "kind = \"epsac\"",
            "kind = \"epsac\"\nprediction_horizon = 5",
        ),
        &["controller.prediction_horizon", "[problem]"],
    );
    assert_bad_input(
        "hard-soft-unknown-output",
        &epsac.replace(
            "[problem]",
            "[bounds.output]\ny9 = { range = [0.0, 1.0], soft = false }\n\n[problem]",
        ),
        &["bounds.output.y9", "y1, y2"],
    );
    assert_bad_input(
        "negative-slack-weight",
        &epsac.replace(
            "[problem]",
            "[bounds.output]\ny1 = { range = [0.0, 100.0], weight = -1.0 }\n\n[problem]",
        ),
        &["bounds.output.y1.weight", "> 0"],
    );
    assert_bad_input(
        "time-budget",
        &epsac.replace("kind = \"epsac\"", "kind = \"epsac\"\nmax_duration = 0.0"),
        &["controller.max_duration", "seconds"],
    );
    assert_bad_input(
        "estimator",
        &epsac.replace(
            "[controller]",
            "[estimator]\nkind = \"luenberger\"\n\n[controller]",
        ),
        &["estimator.kind", "output_disturbance", "ekf"],
    );
    let levels =
        "[[problem.levels]]\ngoals = [{ name = \"g\", output = \"y1\", range = [40.0, 60.0] }]\n";
    // NMPC solves priority levels with its SQP, not with PANOC: the error names the setting
    // and what solves them.
    assert_bad_input(
        "levels-panoc",
        &epsac.replace("[problem.tracking]\n", levels).replace(
            "kind = \"epsac\"",
            "kind = \"nmpc\"\nnlp_solver = \"panoc\"",
        ),
        &["controller.nlp_solver", "sqp with priority levels"],
    );
    assert_bad_input(
        "no-problem",
        &VALID.replace("kind = \"hold\"", "kind = \"epsac\""),
        &["problem", "missing"],
    );
}

#[test]
fn non_finite_plant_state_keeps_what_was_simulated() {
    // A dilution rate far outside the physical range makes one RK4 step per sample unstable:
    // the state overflows after some samples.
    let text = r#"
name = "blow-up"
duration = 3600.0
[plant]
kind = "cstr"
substeps = 1
[initial]
state = { c_A = 2.14, c_B = 1.09, theta = 114.2, theta_K = 112.9 }
input = { dilution = 100000.0, Q_K = -1113.5 }
[controller]
kind = "hold"
"#;
    let dir = temp_dir("blow-up");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let output = strata(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("at step") && stderr.contains("plant state `"),
        "{stderr}"
    );
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows > 0 && rows < 180, "{rows} rows");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["completed"], false);
    assert!(out.join("plot.svg").exists());
}

#[test]
fn reproduce_writes_report_and_checks() {
    let out = temp_dir("reproduce");
    let output = strata(&[
        "reproduce",
        "--out",
        out.to_str().unwrap(),
        "--only",
        "model",
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stdout)
    );
    // Off a terminal, one plain line per finished experiment on stderr.
    let stderr = String::from_utf8_lossy(&output.stderr);
    let progress: Vec<&str> = stderr.lines().filter(|l| l.starts_with('[')).collect();
    assert!(!progress.is_empty(), "{stderr}");
    let total = progress.len();
    for (k, line) in progress.iter().enumerate() {
        assert!(
            line.starts_with(&format!("[{}/{total}] ", k + 1))
                && line.contains("model … ")
                && line.ends_with(" s"),
            "{line}"
        );
    }
    let checks: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("checks.json")).unwrap()).unwrap();
    let list = checks.as_array().unwrap();
    assert!(list.len() >= 15);
    for c in list {
        for key in [
            "name",
            "expected",
            "measured",
            "tolerance",
            "pass",
            "comparison",
            "detail",
            "experiment",
            "source",
            "source_detail",
        ] {
            assert!(c.get(key).is_some(), "{key} missing in {c}");
        }
        assert_eq!(c["pass"], true, "{c}");
        let source = c["source"].as_str().unwrap();
        assert!(
            ["published", "derived", "fitted", "chosen"].contains(&source),
            "source {source} in {c}"
        );
        assert!(!c["source_detail"].as_str().unwrap().is_empty(), "{c}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    // One compact table: the expected value with its comparison, then its source.
    assert!(report.contains("| check | expected | measured | pass | source | detail |"));
    assert!(report.contains("docs/checks.md"));
    // No link to a path of the machine that wrote the report (the test's folder is outside
    // the source tree: the document is named, not linked).
    assert!(!report.contains("](/"), "absolute link in the report");
    assert!(!report.contains(env!("CARGO_MANIFEST_DIR")));
    assert!(!report.contains("chosen: chosen:"));
    // For a newcomer: the introduction, the glossary of the orders, a guide per experiment.
    for text in [
        "## What this report is",
        "Priority order [A]",
        "Priority order [B]",
        "docs/goals-and-priorities.md",
        "Plant: van de Vusse CSTR. Controller: none (open loop).",
    ] {
        assert!(report.contains(text), "`{text}` missing from the report");
    }
}

#[test]
fn plants_lists_every_plant() {
    let output = strata(&["plants"]);
    assert!(output.status.success());
    let text = String::from_utf8_lossy(&output.stdout);
    for name in [
        "two_tank",
        "robot",
        "cstr",
        "k30",
        "9.043e9",
        "printed_coriolis",
    ] {
        assert!(text.contains(name), "{name} missing");
    }
}

#[test]
fn plants_lists_a_scenario_files_equation_plant() {
    let file = repo_file("scenarios/equations/quadruple_tank_epsac.toml");
    let output = strata(&["plants", "--file", &file]);
    assert!(output.status.success());
    let text = String::from_utf8_lossy(&output.stdout);
    for expected in [
        "quadruple_tank (kind = \"equations\")",
        "sample time 5 s",
        "states: h1 [cm], h2 [cm], h3 [cm], h4 [cm]",
        "outputs: y1 [V], y2 [V]",
        "gamma1             0.7 ± 0.05",
    ] {
        assert!(text.contains(expected), "{expected} missing in\n{text}");
    }
    // The units the file gives in its comments, also for the lines of a commented family.
    for (name, unit) in [
        ("A1", "cm^2"),
        ("A3", "cm^2"),
        ("kc", "V/cm"),
        ("k2", "cm^3/(V s)"),
    ] {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("{name} listed in\n{text}"));
        assert!(line.contains(unit), "{name}: {unit} in `{line}`");
    }
    let file = repo_file("scenarios/cstr/epsac_fig2.toml");
    let output = strata(&["plants", "--file", &file]);
    assert!(output.status.success());
    assert!(String::from_utf8_lossy(&output.stdout).contains("cstr (kind = \"cstr\")"));
}

#[test]
fn an_equation_scenario_runs_and_writes_its_outputs() {
    let out = temp_dir("equations-run").join("out");
    let file = repo_file("scenarios/equations/two_tank_fig06.toml");
    let output = strata(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(csv.starts_with("t,x.y1,x.y2,y.y1,y.y2,u.u,"));
    assert_eq!(csv.lines().count(), 151);
    assert!(out.join("summary.json").exists() && out.join("plot.svg").exists());
}

#[test]
fn a_bad_equation_names_field_line_and_column_and_writes_nothing() {
    let text = r#"
name = "bad"
duration = 10.0
[plant]
kind = "equations"
sample_time = 1.0
states = [{ name = "h", unit = "cm" }]
inputs = [{ name = "u", unit = "V" }]
[plant.parameters]
A = 28.0
[plant.der]
h = "(u - sqrt(h))/B"
[initial]
state = { h = 1.0 }
input = { u = 1.0 }
[controller]
kind = "hold"
"#;
    let (code, stderr, written) = run_text("bad-equation", text);
    assert_eq!(code, 2, "{stderr}");
    assert!(!written);
    for expected in [
        "plant.der.h",
        "line 12 of the file",
        "column 15",
        "unknown name `B`",
        "known names: h, u, A",
    ] {
        assert!(stderr.contains(expected), "{expected} missing in {stderr}");
    }
}

/// The robot EPSAC scenario capped at one iteration per step: steps end `max_iterations`.
fn capped_robot() -> String {
    let text = std::fs::read_to_string(repo_file("scenarios/robot/epsac_setpoint.toml"))
        .expect("robot scenario");
    let from = "max_iterations = 10 ";
    assert!(text.contains(from), "`{from}` not in the robot scenario");
    text.replacen(from, "max_iterations = 1  ", 1)
}

#[test]
fn unsolved_steps_are_reported_and_strict_exits_4() {
    let dir = temp_dir("unsolved");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, capped_robot()).expect("scenario written");
    let out = dir.join("out");
    let args = [
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let loose = strata(&args);
    assert_eq!(loose.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&loose.stderr);
    assert!(
        stderr.contains("warning:") && stderr.contains("max_iterations = "),
        "{stderr}"
    );
    assert!(stderr.contains("the first is step 0"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let unsolved = summary["unsolved_steps"].as_u64().expect("unsolved_steps");
    assert!(unsolved > 0);
    assert_eq!(summary["first_unsolved_step"].as_u64(), Some(0));
    assert!(summary.get("steps").is_some(), "existing fields kept");
    let strict = strata(&[&args[..], &["--strict"]].concat());
    assert_eq!(strict.status.code(), Some(4));
    assert!(out.join("trajectory.csv").exists());
}

#[test]
fn a_solved_run_has_no_warning_and_zero_unsolved_steps() {
    let dir = temp_dir("solved");
    let file = dir.join("scenario.toml");
    std::fs::write(&file, VALID).expect("scenario written");
    let out = dir.join("out");
    let output = strata(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--strict",
    ]);
    assert_eq!(output.status.code(), Some(0));
    assert!(!String::from_utf8_lossy(&output.stderr).contains("warning"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["unsolved_steps"].as_u64(), Some(0));
    assert!(summary["first_unsolved_step"].is_null());
}

#[test]
fn reproduce_with_an_unknown_id_exits_2_lists_the_ids_and_writes_nothing() {
    let dir = temp_dir("unknown-id");
    let out = dir.join("report");
    let output = strata(&[
        "reproduce",
        "--only",
        "no-such-id",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    for id in [
        "cstr-model",
        "epsac-cstr-fig2",
        "unseen-plants",
        "scenarios-solved",
    ] {
        assert!(stderr.contains(id), "{stderr}");
    }
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn help_of_help_works() {
    let output = strata(&["help", "--help"]);
    assert_eq!(output.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&output.stdout).contains("Usage: strata help"));
}

#[test]
fn errors_in_controller_and_problem_point_at_the_documents() {
    let base = VALID.replace(
        "[controller]\nkind = \"hold\"",
        "[problem]\nprediction_horizon = 5\n[[problem.levels]]\ngoals = [{ output = \"y1\", range = [40.0, 60.0] }]\n[controller]\nkind = \"lmga\"",
    );
    assert!(base.contains("kind = \"lmga\""));
    let cases = [
        (
            base.replace("kind = \"lmga\"", "kind = \"lmga\"\npopulation = 1"),
            "docs/goals-and-priorities.md",
        ),
        (
            base.replace("kind = \"lmga\"", "kind = \"lmga\"\nmutation_scale = 0.0"),
            "docs/goals-and-priorities.md",
        ),
        (
            base.replace("prediction_horizon = 5", "prediction_horizon = 0"),
            "docs/problem.md",
        ),
    ];
    for (k, (text, doc)) in cases.iter().enumerate() {
        let (code, stderr, written) = run_text(&format!("doc-hint-{k}"), text);
        assert_eq!(code, 2, "{stderr}");
        assert!(stderr.contains(doc), "{stderr}");
        assert!(!written);
    }
}

#[test]
fn compare_writes_the_table_the_json_and_the_overlay() {
    let dir = temp_dir("compare");
    let out = dir.join("out");
    let output = strata(&[
        "compare",
        &repo_file("scenarios/robot/epsac_setpoint.toml"),
        &repo_file("scenarios/robot/nmpc_setpoint.toml"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("compare.json")).expect("compare.json"),
    )
    .expect("json");
    let runs = json["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0]["controller"], "epsac_lti");
    assert_eq!(runs[1]["controller"], "nmpc_sqp");
    let (a, b) = (
        runs[0]["cost"].as_f64().expect("cost"),
        runs[1]["cost"].as_f64().expect("cost"),
    );
    assert!(a > 0.0 && (a - b).abs() < 0.01 * a, "costs {a} and {b}");
    assert!((runs[0]["time_ratio_to_first"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    let md = std::fs::read_to_string(out.join("compare.md")).expect("compare.md");
    assert!(md.contains("| run |") && md.contains("nmpc_sqp"));
    let svg = std::fs::read_to_string(out.join("compare.svg")).expect("compare.svg");
    assert!(svg.starts_with("<svg") && svg.contains("reference"));
    // Scenarios of different plants cannot be compared: exit 2, nothing written.
    let bad = dir.join("bad");
    let output = strata(&[
        "compare",
        &repo_file("scenarios/robot/epsac_setpoint.toml"),
        &repo_file("scenarios/two_tank/fig06.toml"),
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("one plant"));
    assert!(!bad.exists());
}

#[test]
fn a_scenario_file_over_16_mib_is_refused_and_nothing_is_written() {
    let dir = temp_dir("too-large");
    let file = dir.join("large.toml");
    let mut text = VALID.to_string();
    text.push_str(&format!("# {}\n", "x".repeat(17 * 1024 * 1024)));
    std::fs::write(&file, &text).expect("written");
    let out = dir.join("out");
    for command in ["run", "compare"] {
        let output = strata(&[
            command,
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{command}: {stderr}");
        assert!(stderr.contains("large.toml"), "{stderr}");
        assert!(stderr.contains("16 MiB"), "{stderr}");
        assert!(stderr.len() < 2_000, "{} bytes", stderr.len());
        assert!(!out.exists(), "{command} wrote {}", out.display());
    }
    let output = strata(&["plants", "--file", file.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "plants --file: {stderr}");
    assert!(stderr.contains("large.toml"), "{stderr}");
    assert!(stderr.contains("16 MiB"), "{stderr}");
    assert!(output.stdout.is_empty(), "plants --file printed a listing");
}

#[test]
fn a_300_kb_value_gives_a_short_message() {
    // As an unknown state name, and as an unterminated string (a parse error).
    let name = "n".repeat(300_000);
    let unknown = VALID.replace("y2 = 0.0 }", &format!("y2 = 0.0, {name} = 1.0 }}"));
    let unterminated = VALID.replace("name = \"tank\"", &format!("name = \"{name}"));
    for (case, text) in [("unknown", unknown), ("unterminated", unterminated)] {
        let (code, stderr, wrote) = run_text(&format!("long-{case}"), &text);
        assert_eq!(code, 2, "{case}: {stderr}");
        assert!(!wrote, "{case}");
        assert!(
            stderr.len() < 2_000,
            "{case}: {} bytes: {stderr}",
            stderr.len()
        );
        assert!(stderr.contains("scenario.toml"), "{case}: {stderr}");
    }
}

#[test]
fn an_error_written_to_a_full_stderr_exits_2_without_a_panic() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full opens");
    let status = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["run", "missing.toml", "--out", "/nonexistent/out"])
        .stderr(full)
        .stdout(std::process::Stdio::null())
        .status()
        .expect("the strata binary runs");
    assert_eq!(status.code(), Some(2));
}

/// The EPSAC campaign cut to 4 plants and 800 s.
fn small_sweep(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo_file("scenarios/cstr/epsac_ekf_sweep.toml"))
        .unwrap()
        .replace("duration = 3600.0", "duration = 800.0")
        .replace(
            "plant = { k10 = [\"+\", \"-\"], k20 = [\"+\", \"-\"], k30 = [\"+\", \"-\"], dh_ab = [\"+\", \"-\"], dh_bc = [\"+\", \"-\"], dh_ad = [\"+\", \"-\"] }",
            "plant = { k10 = [\"+\", \"-\"], k20 = [\"+\", \"-\"] }",
        );
    let path = dir.join("small_sweep.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn sweep_writes_its_outputs_resumes_and_emits() {
    let dir = temp_dir("sweep");
    let scenario = small_sweep(&dir);
    let out = dir.join("out");
    let s = scenario.to_str().unwrap();
    let o = out.to_str().unwrap();
    let first = strata(&["sweep", s, "--out", o, "--threads", "2"]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    assert!(
        lines[0].starts_with("index,k10,k20,passed,iae.c_B,worst_offset.c_B,offset.c_B.before_400s,offset.c_B.before_800s,violations"),
        "{}",
        lines[0]
    );
    assert!(lines[1..].iter().all(|l| l.contains(",true,")), "{csv}");
    for (i, line) in lines[1..].iter().enumerate() {
        assert!(line.starts_with(&format!("{i},")), "{line}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["runs"], 4);
    assert!(
        std::fs::read_to_string(out.join("sweep.svg"))
            .unwrap()
            .contains("<svg")
    );
    // An interrupted campaign: two rows kept, the last one cut in the middle.
    let cut = format!(
        "{}\n{}\n{}\n{}",
        lines[0],
        lines[1],
        lines[3],
        &lines[4][..10]
    );
    std::fs::write(out.join("sweep.csv"), cut).unwrap();
    let resumed = strata(&["sweep", s, "--out", o, "--resume"]);
    let said = String::from_utf8_lossy(&resumed.stdout).to_string()
        + &String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{said}");
    assert!(said.contains("2 of 4 runs already"), "{said}");
    let again = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    // Everything but the per-step times (the last three columns) is the same.
    let strip = |text: &str| -> Vec<String> {
        text.lines()
            .map(|l| {
                let cells: Vec<&str> = l.split(',').collect();
                cells[..cells.len() - 3].join(",")
            })
            .collect()
    };
    assert_eq!(
        strip(&again),
        strip(&csv),
        "the resumed campaign gives the same table"
    );
    // --emit: one runnable file per variant.
    let emitted = dir.join("emitted");
    let e = strata(&["sweep", s, "--emit", emitted.to_str().unwrap()]);
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(emitted.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["variants"].as_array().unwrap().len(), 4);
    // Run every file as a scheduler would, then --collect gives the same table.
    for i in 0..4 {
        let name = format!("variant_{i:05}");
        let run = strata(&[
            "run",
            emitted.join(format!("{name}.toml")).to_str().unwrap(),
            "--out",
            emitted.join(&name).to_str().unwrap(),
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    let collected = dir.join("collected");
    let collect = || {
        strata(&[
            "sweep",
            s,
            "--collect",
            emitted.to_str().unwrap(),
            "--out",
            collected.to_str().unwrap(),
        ])
    };
    let c = collect();
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    let table = std::fs::read_to_string(collected.join("sweep.csv")).unwrap();
    assert_eq!(
        strip(&table),
        strip(&csv),
        "collected runs give the same table"
    );
    assert!(collected.join("sweep.svg").exists());
    // A missing folder is reported, the others collected.
    std::fs::remove_dir_all(emitted.join("variant_00002")).unwrap();
    let partial = collect();
    assert!(partial.status.success());
    let said = String::from_utf8_lossy(&partial.stderr);
    assert!(
        said.contains("1 of 4 variants have no run folder"),
        "{said}"
    );
    let table = std::fs::read_to_string(collected.join("sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 4);
}

#[test]
fn a_bad_sweep_exits_2_and_writes_nothing() {
    let dir = temp_dir("bad_sweep");
    let scenario = small_sweep(&dir);
    let text = std::fs::read_to_string(&scenario)
        .unwrap()
        .replace("k20 = [\"+\", \"-\"]", "k99 = [\"+\", \"-\"]");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("out");
    let result = strata(&[
        "sweep",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(2));
    let message = String::from_utf8_lossy(&result.stderr);
    assert!(
        message.contains("small_sweep.toml") && message.contains("k99"),
        "{message}"
    );
    assert!(!out.exists(), "nothing written");
}

#[test]
fn a_second_command_into_a_busy_folder_is_refused_and_a_folder_in_the_way_is_found_first() {
    let dir = temp_dir("busy");
    let out = dir.join("out");
    let scenario = repo_file("scenarios/cstr/nmpc_ekf_fig2.toml");
    let mut first = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["run", &scenario, "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    // Wait until the first run holds the folder.
    let lock = out.join(".strata.lock");
    let start = std::time::Instant::now();
    while !lock.exists() && start.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let second = strata(&[
        "run",
        &repo_file("scenarios/cstr/epsac_fig2.toml"),
        "--out",
        out.to_str().unwrap(),
    ]);
    let first_status = first.wait().expect("first run");
    assert!(first_status.success());
    // The second either found the folder busy (exit 2, saying so) or, if the first had
    // already finished, ran normally; in both cases the folder holds one complete result.
    if second.status.code() == Some(2) {
        let message = String::from_utf8_lossy(&second.stderr);
        assert!(
            message.contains("being written by another strata command"),
            "{message}"
        );
    } else {
        assert!(second.status.success());
    }
    for name in ["trajectory.csv", "summary.json", "plot.svg"] {
        assert!(out.join(name).is_file(), "{name}");
    }
    assert!(!lock.exists(), "the lock is removed");
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    // A folder where plot.svg should go: refused before the simulation, nothing written.
    let blocked = dir.join("blocked");
    std::fs::create_dir_all(blocked.join("plot.svg")).unwrap();
    let result = strata(&[
        "run",
        &repo_file("scenarios/two_tank/open_loop.toml"),
        "--out",
        blocked.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains("plot.svg"));
    assert!(!blocked.join("trajectory.csv").exists());
    assert!(!blocked.join("summary.json").exists());
}

#[test]
fn an_interrupted_reproduce_leaves_the_previous_report() {
    let dir = temp_dir("interrupted");
    let out = dir.join("report");
    let o = out.to_str().unwrap();
    let first = strata(&["reproduce", "--only", "two-tank-model", "--out", o]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = std::fs::read_to_string(out.join("report.md")).unwrap();
    let second = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["reproduce", "--only", "nmpc-cstr-fig2", "--out", o])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let start = std::time::Instant::now();
    let staged = || {
        std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with(".staging-"))
    };
    while !staged() && start.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let killed = Command::new("kill")
        .args(["-INT", &second.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let output = second.wait_with_output().expect("second run");
    let after = std::fs::read_to_string(out.join("report.md")).unwrap();
    if output.status.code() == Some(130) {
        assert_eq!(after, before, "the previous report is untouched");
        assert!(String::from_utf8_lossy(&output.stderr).contains("interrupted"));
    } else {
        // It finished before the signal: the new report, complete.
        assert!(output.status.success());
        assert!(after.contains("nmpc-cstr-fig2"));
    }
    assert!(!staged(), "no staging folder is left");
    assert!(!out.join(".strata.lock").exists());
}

/// `strata bench --quick --only ONLY --out OUT`: its stdout and `bench.json`.
fn quick_bench(only: &str, out: &Path) -> (String, serde_json::Value) {
    let o = strata(&[
        "bench",
        "--quick",
        "--only",
        only,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json = std::fs::read_to_string(out.join("bench.json")).unwrap();
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        serde_json::from_str(&json).unwrap(),
    )
}

#[test]
fn bench_writes_its_table_and_json_and_refuses_an_unknown_case() {
    let dir = temp_dir("bench");
    let out = dir.join("b");
    let (stdout, json) = quick_bench("robot/", &out);
    assert!(stdout.contains("| robot/epsac | epsac_lti |"), "{stdout}");
    assert!(stdout.contains("| robot/nmpc | nmpc_sqp |"), "{stdout}");
    assert!(stdout.contains("| robot/nmpc_rti | nmpc_rti |"), "{stdout}");
    assert!(stdout.contains("robot: EPSAC faster than NMPC per step"));
    assert!(json["machine"]["cores"].as_u64().unwrap() >= 1);
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    for case in cases {
        assert_eq!(case["samples"], 100);
        assert!(case["step_time_us"]["median"].as_f64().unwrap() > 0.0);
        assert!(
            case["evaluations_per_step"]["model_steps"]
                .as_f64()
                .unwrap()
                >= 1.0
        );
    }
    assert!(out.join("bench.md").exists());
    // No scaling curve was asked for, so no figure.
    assert!(!out.join("bench.svg").exists());
    // Tracking problems have no level account.
    assert!(
        cases
            .iter()
            .all(|c| c["levels"].as_array().unwrap().is_empty())
    );

    let none = dir.join("none");
    let o = strata(&[
        "bench",
        "--only",
        "no_such_case",
        "--out",
        none.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("no_such_case") && stderr.contains("robot/nmpc"),
        "{stderr}"
    );
    assert!(!none.exists());
}

/// The prioritised cases report, beside their speed, what each level got: the CSTR's three
/// levels by the LMGA and by exact NMPC, level 1 (θ in its band) met at every sample by both.
#[test]
fn bench_reports_the_levels_of_the_prioritised_cases() {
    let out = temp_dir("bench-levels").join("b");
    let (_, json) = quick_bench("cstr_levels/", &out);
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for case in cases {
        let levels = case["levels"].as_array().unwrap();
        assert_eq!(levels.len(), 3, "{case}");
        assert_eq!(levels[0]["level"], 1);
        assert_eq!(levels[0]["met"], 90, "{case}");
        assert_eq!(levels[0]["samples"], 90, "{case}");
        for l in levels {
            assert!(l["met"].as_u64().unwrap() <= l["samples"].as_u64().unwrap());
        }
    }
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    assert!(md.contains("## Priority levels"), "{md}");
    assert!(md.contains("| cstr_levels/nmpc_levels | 3 |"), "{md}");
}

/// The CSV without its time columns (`*_us`: wall-clock times differ between two runs).
fn without_times(csv: &str) -> Vec<String> {
    let columns: Vec<usize> = csv
        .lines()
        .next()
        .map(|h| {
            h.split(',')
                .enumerate()
                .filter(|(_, c)| c.ends_with("_us") && !c.starts_with("diag."))
                .map(|(i, _)| i)
                .collect()
        })
        .unwrap_or_default();
    assert!(!columns.is_empty(), "a compute_us column");
    csv.lines()
        .map(|line| {
            line.split(',')
                .enumerate()
                .filter(|(i, _)| !columns.contains(i))
                .map(|(_, c)| c)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn run_streams_the_same_outputs_as_the_recorded_run_and_leaves_no_temporary_file() {
    let path = repo_file("scenarios/robot/epsac_setpoint.toml");
    let dir = temp_dir("streamed");
    let out = dir.join("out");
    let o = strata(&["run", &path, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut built = strata::scenario::Scenario::from_toml_str(&text, &path)
        .and_then(|s| s.build())
        .unwrap();
    let outcome = built.run(&mut |_, _| {});
    let recorded = strata::io::trajectory_csv(&outcome.trajectory);
    let streamed = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(without_times(&streamed), without_times(&recorded));
    let json = |s: &str| {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
        for key in ["compute_time_us", "feedback_time_us", "preparation_time_us"] {
            v.as_object_mut().unwrap().remove(key);
        }
        v
    };
    assert_eq!(
        json(&std::fs::read_to_string(out.join("summary.json")).unwrap()),
        json(&built.summary_json(&outcome))
    );
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["plot.svg", "summary.json", "trajectory.csv"]);
}

#[test]
fn a_long_run_is_streamed_with_every_row_and_a_small_figure() {
    let text = VALID.replace("duration = 20.0", "duration = 200000.0");
    let dir = temp_dir("long");
    let file = dir.join("long.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let o = strata(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(csv.lines().count(), 200_001);
    assert!(csv.lines().last().unwrap().starts_with("199999,"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 200_000);
    let svg = std::fs::metadata(out.join("plot.svg")).unwrap().len();
    assert!(svg < 1_000_000, "plot.svg of {svg} bytes");
}

#[test]
fn an_interval_of_three_numbers_is_refused_not_shortened() {
    let text = VALID.replace("u = [20.0, 80.0]", "u = [20.0, 50.0, 80.0]");
    assert_ne!(text, VALID);
    assert_bad_input(
        "three-element-interval",
        &text,
        &[
            &format!(
                "scenario.toml:{}:5: invalid length 3",
                text.lines()
                    .position(|l| l == "u = [20.0, 50.0, 80.0]")
                    .unwrap()
                    + 1
            ),
            "u = [20.0, 50.0, 80.0]",
            "exactly two numbers",
        ],
    );
    let rate = VALID.replace(
        "[controller]",
        "[bounds.input_rate]\nu = [-5.0]\n[controller]",
    );
    assert_bad_input("one-element-rate", &rate, &["exactly two numbers"]);
}

#[test]
fn an_interval_holding_no_finite_value_is_refused_and_an_initial_input_outside_warns() {
    let empty = VALID.replace("u = [20.0, 80.0]", "u = [inf, inf]");
    assert_bad_input(
        "empty-interval",
        &empty,
        &["bounds.input.u", "holds no finite value"],
    );
    let below = VALID.replace(
        "[controller]",
        "[bounds.output]\ny1 = [-inf, -inf]\n[controller]",
    );
    assert_bad_input("empty-output-interval", &below, &["bounds.output.y1"]);
    // A plant held outside the bounds before t = 0 (do-mpc's default u(−1) = 0) is a valid run.
    let outside = VALID.replace("input = { u = 20.0 }", "input = { u = 0.0 }");
    assert_ne!(outside, VALID);
    let (code, stderr, _) = run_text("initial-input-outside", &outside);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains("initial.input.u = 0 is outside"),
        "{stderr}"
    );
}

#[test]
fn messages_speak_of_the_file_not_of_rust_types() {
    let parameter = VALID.replace("[initial]", "[plant.parameters]\na = [1, 2]\n[initial]");
    assert_bad_input(
        "parameter-array",
        &parameter,
        &["expected a number, or \"+\", \"-\" or \"nominal\""],
    );
    let lmga = std::fs::read_to_string(repo_file("scenarios/two_tank/fig06.toml")).unwrap();
    let float = lmga.replacen("population = 10 ", "population = 1e3 ", 1);
    assert_ne!(float, lmga);
    assert_bad_input(
        "float-population",
        &float,
        &["field `controller.population`", "expected an integer"],
    );
    let huge = lmga.replacen("population = 10 ", "population = 99999999999999999999 ", 1);
    assert_bad_input(
        "huge-population",
        &huge,
        &["outside the range of a 64-bit integer"],
    );
    for text in [&parameter, &float, &huge] {
        let (_, stderr, _) = run_text("internals", text);
        for internal in ["untagged", "enum", "i128", "i64", "u64", "usize", "f64"] {
            assert!(!stderr.contains(internal), "`{internal}` in: {stderr}");
        }
    }
}

/// VALID with an output bound that the held input violates.
const BOUNDED: &str = r#"
name = "tank"
duration = 20.0
[plant]
kind = "two_tank"
[initial]
state = { y1 = 80.0, y2 = 0.0 }
input = { u = 20.0 }
[bounds.input]
u = [20.0, 80.0]
[bounds.output]
y1 = [0.0, 50.0]
[controller]
kind = "hold"
"#;

fn write_scenario(dir: &Path, text: &str) -> String {
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).expect("scenario written");
    file.display().to_string()
}

fn summary_of(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
        .expect("summary.json is JSON")
}

#[test]
fn set_changes_scalar_keys_and_refuses_unknown_keys_and_bad_values() {
    let dir = temp_dir("set");
    let file = write_scenario(&dir, BOUNDED);
    let out = dir.join("out");
    let output = strata(&[
        "run",
        &file,
        "--out",
        out.to_str().unwrap(),
        "--set",
        "duration=10",
        "--set",
        "initial.state.y1=40",
    ]);
    assert!(output.status.success(), "{output:?}");
    let summary = summary_of(&out);
    assert_eq!(summary["steps"], 10, "{summary}");
    // y1 starts at 40, below its bound of 50, and falls: no violation.
    assert_eq!(summary["violations"]["y.y1.high"], 0, "{summary}");
    for (setting, must_mention) in [
        ("problem.foo=3", vec!["problem", "foo"]),
        ("controller.nonsense=1", vec!["nonsense", "controller"]),
        ("initial.state.y1=high", vec!["initial.state.y1", "high"]),
        ("nosuch.key=1", vec!["nosuch", "accepted"]),
        ("bounds=1", vec!["bounds", "accepted"]),
        ("duration", vec!["KEY=VALUE", "accepted"]),
    ] {
        let out = dir.join("refused");
        let output = strata(&[
            "run",
            &file,
            "--out",
            out.to_str().unwrap(),
            "--set",
            setting,
        ]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{setting}: {stderr}");
        assert!(!stderr.contains("panicked"), "{setting}: {stderr}");
        for m in must_mention {
            assert!(stderr.contains(m), "{setting}: mentions `{m}`: {stderr}");
        }
        assert!(!out.exists(), "{setting}: nothing written");
    }
    // compare takes the same settings for every scenario.
    let compared = dir.join("compared");
    let output = strata(&[
        "compare",
        &file,
        &file,
        "--out",
        compared.to_str().unwrap(),
        "--set",
        "duration=5",
    ]);
    assert!(output.status.success(), "{output:?}");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(compared.join("compare.json")).expect("compare.json"),
    )
    .expect("JSON");
    assert!(json.to_string().contains("\"steps\":5"), "{json}");
}

#[test]
fn summary_gives_the_largest_violation_of_each_bound_and_the_console_prints_short_numbers() {
    let dir = temp_dir("max-violation");
    let file = write_scenario(&dir, &BOUNDED.replace("y1 = 80.0", "y1 = 1e306"));
    let out = dir.join("out");
    let output = strata(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{output:?}");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("y1 = 1e306"), "{stdout}");
    assert!(stdout.lines().all(|l| l.len() < 200), "{stdout}");
    let file = write_scenario(&dir, BOUNDED);
    let output = strata(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{output:?}");
    let summary = summary_of(&out);
    // y1 starts at 80 against its upper bound 50 and falls from there.
    let worst = summary["max_violation"]["y.y1.high"]
        .as_f64()
        .expect("a number");
    assert!((worst - 30.0).abs() < 1e-9, "{summary}");
    assert_eq!(summary["max_violation"]["u.u.low"], 0.0, "{summary}");
    assert!(summary["violations"]["y.y1.high"].as_u64() > Some(0));
}

#[cfg(unix)]
#[test]
fn a_named_pipe_or_a_device_is_refused_instead_of_read_forever() {
    let dir = temp_dir("fifo");
    let fifo = dir.join("scenario.toml");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        return; // no mkfifo on this machine
    }
    for path in [fifo.to_str().unwrap(), "/dev/zero"] {
        let out = dir.join("out");
        let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
            .args(["run", path, "--out", out.to_str().unwrap()])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("strata starts");
        // A refusal is immediate; a reader blocked on the pipe is stopped after a minute so
        // that the test fails instead of hanging.
        let mut waited = 0;
        let status = loop {
            if let Some(status) = child.try_wait().expect("wait") {
                break Some(status);
            }
            if waited > 600 {
                let _ = child.kill();
                break None;
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
            waited += 1;
        };
        let output = child.wait_with_output().expect("output");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(status.and_then(|s| s.code()), Some(2), "{path}: {stderr}");
        assert!(stderr.contains("not a regular file"), "{path}: {stderr}");
        assert!(!out.exists(), "{path}");
    }
}

#[test]
fn figures_label_events_shortly_and_show_far_bounds_as_markers() {
    let dir = temp_dir("figure-events");
    let text = BOUNDED.replace("y1 = [0.0, 50.0]", "y1 = [0.0, 1000.0]")
        + "[[events]]\nt = 5.0\nreference = { y1 = 60.5666390146827502 }\n";
    let file = write_scenario(&dir, &text);
    let out = dir.join("out");
    let output = strata(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{output:?}");
    let svg = std::fs::read_to_string(out.join("plot.svg")).expect("plot.svg");
    assert!(svg.contains("y1 → 60.57"), "short event label");
    assert!(!svg.contains("60.5666390146827502"), "no 16-digit label");
    // y1 falls from 80 to about 55: the bound at 1000 is a marker, not the axis' top.
    assert!(svg.contains("↑ bounds 1000"), "far bound marker");
    assert!(
        !svg.contains(">800<") && !svg.contains(">1000<"),
        "axis fits the data"
    );
}

#[test]
fn compare_names_each_of_six_runs_once_above_the_panels() {
    let dir = temp_dir("compare-six");
    let files: Vec<String> = (0..6)
        .map(|k| {
            let file = dir.join(format!("run{k}.toml"));
            std::fs::write(
                &file,
                BOUNDED.replace("name = \"tank\"", &format!("name = \"tank_number_{k}\"")),
            )
            .expect("scenario written");
            file.display().to_string()
        })
        .collect();
    let out = dir.join("out");
    let mut args = vec!["compare"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["--out", out.to_str().unwrap()]);
    let output = strata(&args);
    assert!(output.status.success(), "{output:?}");
    let svg = std::fs::read_to_string(out.join("compare.svg")).expect("compare.svg");
    for k in 0..6 {
        let label = format!("tank_number_{k} (");
        assert_eq!(
            svg.matches(&label).count(),
            1,
            "{label} once, in the runs' legend"
        );
    }
}

#[test]
fn run_says_how_the_model_differs_from_the_plant() {
    let text = |model: &str| {
        format!(
            "name = \"model-line\"\nduration = 60.0\n[plant]\nkind = \"cstr\"\nsample_time = 20.0\nsubsteps = 8\n{model}[initial]\nstate = {{ c_A = 2.14, c_B = 1.09, theta = 114.2, theta_K = 112.9 }}\ninput = {{ dilution = 14.19, Q_K = -1113.5 }}\n[controller]\nkind = \"hold\"\n"
        )
    };
    let (code, stderr, _) = run_text("model-line", &text("[model]\nsubsteps = 4\n"));
    assert_eq!(code, 0, "{stderr}");
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("model: "))
        .collect();
    assert_eq!(lines, ["model: substeps 4 (plant 8)"], "{stderr}");
    // No [model]: an exact copy, nothing to say.
    let (code, stderr, _) = run_text("model-copy", &text(""));
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("model: "), "{stderr}");
}
