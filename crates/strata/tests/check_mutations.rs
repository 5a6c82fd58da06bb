//! Every check of every registered experiment can fail: re-evaluated with its measured value
//! replaced by NaN, by ±∞, or by a value far outside its tolerance (ten times the tolerance
//! band away), it must not pass. The experiments run once; the mutants go through the same
//! pass/fail rule as the real values ([`strata::catalogue::passes`]).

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

#[test]
fn every_check_of_every_experiment_can_fail() {
    let registry = experiments();
    assert!(!registry.is_empty());
    // The experiments are independent; run them on all cores to keep the debug suite short.
    let results: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = registry
            .iter()
            .map(|e| scope.spawn(move || (e.id, (e.run)())))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut names = HashSet::new();
    let mut total = 0;
    for (id, result) in results {
        let result = result.unwrap_or_else(|e| panic!("{id}: {e}"));
        assert!(!result.checks.is_empty(), "{id} produces no check");
        for check in &result.checks {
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
