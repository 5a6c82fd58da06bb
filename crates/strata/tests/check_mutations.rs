//! Every check of every registered experiment can fail: re-evaluated with its measured value
//! replaced by NaN, by ±∞, or by a value far outside its tolerance (ten times the tolerance
//! band away), it must not pass. The checks come from one run of every experiment (or from the
//! `checks.json` of `strata reproduce`); the mutants go through the same pass/fail rule as the
//! real values ([`strata::catalogue::passes`]).

use std::collections::HashSet;

use strata::catalogue::{Check, SourceKind, experiments, passes};

/// Width of the pass band of a check in measured units (0 for one-sided limits and
/// conditions).
fn band(check: &Check) -> f64 {
    match check.comparison {
        "abs" => check.tolerance,
        "rel" => check.tolerance * check.expected.abs(),
        _ => check.tolerance,
    }
}

/// Measured values that a falsifiable check must reject.
fn mutants(check: &Check) -> Vec<(String, f64)> {
    let mut list = vec![
        ("NaN".to_string(), f64::NAN),
        ("+inf".to_string(), f64::INFINITY),
        ("-inf".to_string(), f64::NEG_INFINITY),
    ];
    let width = band(check);
    // Ten band widths away; a band of zero width (exact comparisons, one-sided limits) is
    // left by ten times the expected value's magnitude, or by 1 when that is zero.
    let far = if width > 0.0 {
        10.0 * width
    } else {
        10.0 * check.expected.abs().max(0.1)
    };
    match check.comparison {
        "abs" | "rel" => {
            for (label, from) in [("measured", check.measured), ("expected", check.expected)] {
                list.push((format!("{label} + 10 × tolerance"), from + far));
                list.push((format!("{label} − 10 × tolerance"), from - far));
            }
        }
        "at_most" => list.push(("limit + 10 × |limit|".into(), check.expected + far)),
        "at_least" => list.push(("limit − 10 × |limit|".into(), check.expected - far)),
        "holds" => list.push(("condition false".into(), 0.0)),
        other => panic!("{}: unknown comparison {other}", check.name),
    }
    list
}

/// The comparison names of [`Check::comparison`], as `'static` strings for checks read back
/// from a file.
fn comparison_name(name: &str) -> &'static str {
    ["abs", "rel", "at_most", "at_least", "holds"]
        .into_iter()
        .find(|known| *known == name)
        .unwrap_or_else(|| panic!("unknown comparison {name:?}"))
}

fn source_kind(name: &str) -> SourceKind {
    [
        SourceKind::Unstated,
        SourceKind::Published,
        SourceKind::Derived,
        SourceKind::Chosen,
        SourceKind::Fitted,
    ]
    .into_iter()
    .find(|kind| kind.as_str() == name)
    .unwrap_or_else(|| panic!("unknown source {name:?}"))
}

/// The checks of a `checks.json` written by `strata reproduce`, by experiment id (a number
/// written as `null`, non-finite, reads as NaN).
fn read_checks(path: &str) -> Vec<(String, Check)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let text_of = |row: &serde_json::Value, key: &str| -> String {
        row[key]
            .as_str()
            .unwrap_or_else(|| panic!("{path}: a check without {key}: {row}"))
            .to_string()
    };
    let number_of = |row: &serde_json::Value, key: &str| row[key].as_f64().unwrap_or(f64::NAN);
    rows.iter()
        .map(|row| {
            let check = Check {
                name: text_of(row, "name"),
                expected: number_of(row, "expected"),
                measured: number_of(row, "measured"),
                tolerance: number_of(row, "tolerance"),
                pass: row["pass"]
                    .as_bool()
                    .unwrap_or_else(|| panic!("{path}: a check without pass: {row}")),
                comparison: comparison_name(&text_of(row, "comparison")),
                detail: text_of(row, "detail"),
                source: strata::catalogue::Source {
                    kind: source_kind(&text_of(row, "source")),
                    detail: text_of(row, "source_detail"),
                },
            };
            (text_of(row, "experiment"), check)
        })
        .collect()
}

/// Every check of every registered experiment, by experiment id: read from the `checks.json`
/// named by `STRATA_CHECKS` when it is set (`.ci/run` passes the report `strata reproduce` has
/// just written, every experiment of which must be in it), else from running every experiment
/// here (minutes in the test profile, two in release).
fn every_check() -> Vec<(String, Check)> {
    let registry = experiments();
    assert!(!registry.is_empty());
    if let Ok(path) = std::env::var("STRATA_CHECKS") {
        let checks = read_checks(&path);
        let ids: HashSet<&str> = checks.iter().map(|(id, _)| id.as_str()).collect();
        for experiment in &registry {
            assert!(
                ids.contains(experiment.id),
                "{path}: no check of the experiment {}",
                experiment.id
            );
        }
        let known: HashSet<&str> = registry.iter().map(|e| e.id).collect();
        for id in &ids {
            assert!(
                known.contains(id),
                "{path}: {id} is not a registered experiment"
            );
        }
        return checks;
    }
    // The experiments are independent; run them on all cores.
    let results: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = registry
            .iter()
            .map(|e| scope.spawn(move || (e.id, (e.run)())))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut checks = Vec::new();
    for (id, result) in results {
        let result = result.unwrap_or_else(|e| panic!("{id}: {e}"));
        assert!(!result.checks.is_empty(), "{id} produces no check");
        checks.extend(result.checks.into_iter().map(|c| (id.to_string(), c)));
    }
    checks
}

/// Every check of every experiment, as `strata reproduce` reports them (see [`every_check`]:
/// `.ci/run` runs it on the report just written,
/// `STRATA_CHECKS=report/checks.json cargo test -p strata --test check_mutations -- --ignored`).
#[test]
#[ignore = "needs every experiment's checks: STRATA_CHECKS=report/checks.json after strata reproduce --out report, or runs every experiment (minutes)"]
fn every_check_of_every_experiment_can_fail() {
    let checks = every_check();
    let mut names = HashSet::new();
    let mut total = 0;
    for (id, check) in &checks {
        total += 1;
        let name = &check.name;
        assert!(
            names.insert(name.clone()),
            "{id}: check name {name} repeated"
        );
        assert!(
            check.source.kind != SourceKind::Unstated && !check.source.detail.is_empty(),
            "{id}: {name} does not state the source of its expected value"
        );
        assert!(
            check.expected.is_finite() && check.tolerance.is_finite() && check.tolerance >= 0.0,
            "{id}: {name} has expected {} and tolerance {}",
            check.expected,
            check.tolerance
        );
        assert_eq!(
            check.pass,
            passes(
                check.comparison,
                check.expected,
                check.measured,
                check.tolerance
            ),
            "{id}: {name}: the recorded pass does not follow from its numbers"
        );
        assert!(check.pass, "{id}: {name} fails: {check:?}");
        // A two-sided band that reaches zero cannot tell the expected value from nothing.
        if matches!(check.comparison, "abs" | "rel") && check.expected.abs() > 0.0 {
            assert!(
                band(check) < check.expected.abs(),
                "{id}: {name}: tolerance band {} reaches zero from {}",
                band(check),
                check.expected
            );
        }
        for (what, value) in mutants(check) {
            let mutated = check.with_measured(value);
            assert!(
                !mutated.pass,
                "{id}: {name} still passes with measured = {value} ({what}); expected {}, tolerance {}, {}",
                check.expected, check.tolerance, check.comparison
            );
        }
    }
    assert!(total > 0);
    // docs/checks.md says where every expected value comes from: it must list every check.
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/checks.md"))
        .expect("docs/checks.md");
    for name in &names {
        assert!(
            doc.contains(&format!("| `{name}` |")),
            "docs/checks.md does not list {name}"
        );
    }
}

#[test]
fn the_mutants_themselves_are_decisive() {
    // A check that passes anything would survive the mutants; these would not.
    let abs = Check::absolute("t/abs", 30.0, 30.05, 0.1).chosen("test");
    let rel = Check::relative("t/rel", 2.0, 2.001, 1e-3).chosen("test");
    let at_most = Check::at_most("t/at-most", 0.0, 0.0).chosen("test");
    let at_least = Check::at_least("t/at-least", 0.9, 0.95).chosen("test");
    let holds = Check::holds("t/holds", true).chosen("test");
    for check in [abs, rel, at_most, at_least, holds] {
        assert!(check.pass);
        for (what, value) in mutants(&check) {
            assert!(!check.with_measured(value).pass, "{}: {what}", check.name);
        }
    }
}

// The mutants above replace a check's measured value: they show the comparators can fail, not
// that a measurement can. Below, the inputs of a sample of checks are corrupted instead (the
// solved steps dropped, the controller swapped, the trajectory shifted or cut short) and the
// check, measured again on the corrupted run, must fail. The runs are the cheap shipped
// scenarios (EPSAC on the robot, the CSTR and the chemostat), a few seconds in all.

mod inputs {
    use strata::catalogue::{
        Check, first_move_check, segment_checks, setpoint_checks, solved_check,
    };
    use strata::control::ControlStatus;
    use strata::scenario::{BuiltScenario, Scenario};
    use strata::sim::SimOutcome;

    const SCENARIOS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/");

    fn run(file: &str, text: &str) -> (BuiltScenario, SimOutcome) {
        let mut built = Scenario::from_toml_str(text, file)
            .and_then(|s| s.build())
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        let outcome = built.run(&mut |_, _| {});
        assert!(outcome.error.is_none(), "{file}: {:?}", outcome.error);
        (built, outcome)
    }

    fn shipped(file: &str) -> (String, BuiltScenario, SimOutcome) {
        let text = std::fs::read_to_string(format!("{SCENARIOS}{file}")).expect(file);
        let (built, outcome) = run(file, &text);
        (text, built, outcome)
    }

    fn all_pass(checks: &[Check]) -> bool {
        !checks.is_empty() && checks.iter().all(|c| c.pass)
    }

    fn all_fail(checks: &[Check]) -> bool {
        !checks.is_empty() && checks.iter().all(|c| !c.pass)
    }

    fn cut_short(outcome: &SimOutcome, keep: usize) -> SimOutcome {
        let mut cut = outcome.clone();
        cut.trajectory.steps.truncate(keep);
        cut
    }

    #[test]
    fn scenarios_solved_fails_without_its_solved_steps() {
        let file = "robot/epsac_setpoint.toml";
        let (_, built, outcome) = shipped(file);
        assert!(solved_check(file, &built, &outcome).pass);
        // The solved steps dropped: the run cut to its first half, or to nothing.
        let half = outcome.trajectory.len() / 2;
        for keep in [half, 0] {
            let check = solved_check(file, &built, &cut_short(&outcome, keep));
            assert!(!check.pass, "{keep} steps kept: {check:?}");
        }
        // The solved steps replaced by steps at the iteration cap.
        let mut capped = outcome.clone();
        for s in capped.trajectory.steps.iter_mut().skip(half) {
            s.status = ControlStatus::MaxIterations;
        }
        assert!(!solved_check(file, &built, &capped).pass);
    }

    #[test]
    fn first_moves_fail_where_the_solvers_did_not_both_converge() {
        let (_, _, outcome) = shipped("robot/epsac_setpoint.toml");
        let mut a = outcome.trajectory.clone();
        for s in &mut a.steps {
            s.status = ControlStatus::Solved;
        }
        assert!(first_move_check("t/first-move", &a, &a).pass);
        // PANOC's solved steps dropped: none, half or two of the 100 converged (the check
        // compares at least 99 %).
        for unsolved in [a.len(), a.len() / 2, 2] {
            let mut b = a.clone();
            for s in b.steps.iter_mut().take(unsolved) {
                s.status = ControlStatus::NotConverged;
            }
            let check = first_move_check("t/first-move", &a, &b);
            assert!(!check.pass, "{unsolved} unsolved: {check:?}");
        }
        // A run cut short, or empty, is not compared.
        let mut short = a.clone();
        short.steps.truncate(a.len() / 2);
        assert!(!first_move_check("t/first-move", &a, &short).pass);
        let mut empty = a.clone();
        empty.steps.clear();
        assert!(!first_move_check("t/first-move", &empty, &empty).pass);
        // A trajectory shifted by one sample.
        let mut shifted = a.clone();
        shifted.steps.remove(0);
        shifted.steps.push(a.steps[a.len() - 1].clone());
        assert!(!first_move_check("t/first-move", &a, &shifted).pass);
    }

    #[test]
    fn cstr_segments_fail_on_a_shifted_swapped_or_short_run() {
        let (text, built, outcome) = shipped("cstr/epsac_fig2.toml");
        let name = built.name.clone();
        let checks = segment_checks(&built, &outcome, &name);
        assert!(all_pass(&checks), "{checks:?}");
        // c_B shifted by 0.05 mol/l, more than twice the requirement.
        let c_b = outcome.trajectory.info.state_index("c_B").unwrap();
        let mut shifted = outcome.clone();
        for s in &mut shifted.trajectory.steps {
            s.state[c_b] += 0.05;
        }
        assert!(all_fail(&segment_checks(&built, &shifted, &name)));
        // Cut after the first segment: the later segments are not measured, not missing.
        let first_event = built
            .simulation
            .events()
            .iter()
            .map(|e| e.time)
            .filter(|t| *t > 0.0)
            .fold(f64::INFINITY, f64::min);
        let keep = (first_event / outcome.trajectory.sample_time) as usize;
        let short = segment_checks(&built, &cut_short(&outcome, keep), &name);
        assert_eq!(short.len(), checks.len());
        assert!(short.iter().skip(1).all(|c| !c.pass), "{short:?}");
        // The controller swapped for one that holds the inputs.
        let held = swap_controller(&text, "hold");
        let (held_built, held_outcome) = run("cstr/epsac_fig2.toml", &held);
        let checks = segment_checks(&held_built, &held_outcome, &name);
        assert!(checks.iter().any(|c| !c.pass), "{checks:?}");
    }

    #[test]
    fn unseen_setpoints_fail_on_a_swapped_shifted_or_short_run() {
        let file = "unseen/chemostat_epsac.toml";
        let (text, built, outcome) = shipped(file);
        let checks = setpoint_checks(&built, &outcome);
        assert!(all_pass(&checks), "{checks:?}");
        let held = swap_controller(&text, "hold");
        let (held_built, held_outcome) = run(file, &held);
        assert!(all_fail(&setpoint_checks(&held_built, &held_outcome)));
        // Every output shifted by 5 % of its reference step.
        let mut shifted = outcome.clone();
        let (first, last) = (
            outcome.trajectory.steps[0].clone(),
            outcome.trajectory.steps[outcome.trajectory.len() - 1].clone(),
        );
        for s in &mut shifted.trajectory.steps {
            for (i, y) in s.outputs.iter_mut().enumerate() {
                *y += 0.05 * (last.reference[i] - first.reference[i]).abs();
            }
        }
        assert!(all_fail(&setpoint_checks(&built, &shifted)));
        let half = outcome.trajectory.len() / 2;
        assert!(all_fail(&setpoint_checks(
            &built,
            &cut_short(&outcome, half)
        )));
        assert!(all_fail(&setpoint_checks(&built, &cut_short(&outcome, 0))));
    }

    /// `text` with its `[controller]` section replaced by `kind = "KIND"` (the section is the
    /// last of the shipped files used here).
    fn swap_controller(text: &str, kind: &str) -> String {
        let start = text.find("[controller]").expect("a [controller] section");
        let rest = &text[start..];
        assert!(
            !rest["[controller]".len()..].contains("\n["),
            "[controller] is not the last section"
        );
        format!("{}[controller]\nkind = \"{kind}\"\n", &text[..start])
    }
}
