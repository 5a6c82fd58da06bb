//! A structure-aware mutational fuzzer over the shipped scenarios: each mutant is a shipped
//! scenario with one to three things changed in its TOML tree (a number to 0, −1, NaN, ±∞,
//! 1e308, i64::MAX, a tiny or fractional value; a string emptied or replaced; a key dropped,
//! renamed or duplicated; an array shortened, lengthened or emptied; a table swapped for a
//! value), run through parsing, building and a short simulation (at most
//! [`STEPS`] samples). Every mutant must end in one of the documented outcomes — a scenario
//! error (exit 2 of the binary), a run that stops early with a simulation error (exit 3), or a
//! run that completes (exit 0) — and never panic.
//!
//! `cargo test -p strata --test fuzz_scenarios` runs the quick set (2 000 mutants, seeded, in
//! CI); `cargo test --release -p strata --test fuzz_scenarios -- --ignored` runs the long one
//! (100 000 mutants). The files in `tests/fuzz_corpus/` are mutants that once failed; they
//! are run first, every time.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::time::Instant;

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use strata::scenario::Scenario;

/// Samples simulated per mutant.
const STEPS: usize = 3;

#[derive(Debug, Default)]
struct Counts {
    mutants: usize,
    refused: usize,
    stopped: usize,
    completed: usize,
    slowest: (f64, String),
}

/// The shipped scenarios (campaigns with `[sweep]` are many runs each and are left out).
fn shipped() -> Vec<(String, toml::Table)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut out = Vec::new();
    let mut dirs: Vec<_> = std::fs::read_dir(&root)
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .collect();
    dirs.sort();
    for dir in dirs {
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .expect("a directory")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        for file in files {
            let text = std::fs::read_to_string(&file).expect("readable");
            let table: toml::Table = toml::from_str(&text).expect("a shipped file parses");
            if !table.contains_key("sweep") {
                out.push((file.display().to_string(), table));
            }
        }
    }
    assert!(out.len() >= 30, "{} scenarios", out.len());
    out
}

/// Every path to a value in the tree (keys and array indices).
#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Index(usize),
}

fn paths(value: &toml::Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(here.clone());
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                here.push(Step::Key(k.clone()));
                paths(v, here, out);
                here.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                here.push(Step::Index(i));
                paths(v, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(value: &'a mut toml::Value, path: &[Step]) -> Option<&'a mut toml::Value> {
    let mut here = value;
    for step in path {
        here = match (step, here) {
            (Step::Key(k), toml::Value::Table(t)) => t.get_mut(k)?,
            (Step::Index(i), toml::Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(here)
}

const NUMBERS: [f64; 12] = [
    0.0,
    -1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e308,
    -1e308,
    1e-310,
    0.5,
    1e9,
    -0.0,
    3.0,
];
const INTEGERS: [i64; 8] = [0, -1, 1, 2, i64::MAX, i64::MIN, 1_000_000_000, 100_001];
const STRINGS: [&str; 7] = ["", "x", "+", "-", "nominal", "nan", "y1"];

/// One random change somewhere in `root`.
fn mutate(root: &mut toml::Value, rng: &mut ChaCha8Rng) {
    let mut all = Vec::new();
    paths(root, &mut Vec::new(), &mut all);
    let path = &all[rng.random_range(0..all.len())];
    let Some(target) = at(root, path) else {
        return;
    };
    match target {
        toml::Value::Float(_) | toml::Value::Integer(_) => {
            *target = if rng.random::<bool>() {
                toml::Value::Float(NUMBERS[rng.random_range(0..NUMBERS.len())])
            } else {
                toml::Value::Integer(INTEGERS[rng.random_range(0..INTEGERS.len())])
            };
        }
        toml::Value::String(s) => match rng.random_range(0..3) {
            0 => *s = STRINGS[rng.random_range(0..STRINGS.len())].to_string(),
            1 => *target = toml::Value::Float(NUMBERS[rng.random_range(0..NUMBERS.len())]),
            _ => s.push_str("_x"),
        },
        toml::Value::Boolean(b) => *b = !*b,
        toml::Value::Array(a) => match rng.random_range(0..5) {
            0 if !a.is_empty() => {
                let i = rng.random_range(0..a.len());
                a.remove(i);
            }
            1 if !a.is_empty() => {
                let i = rng.random_range(0..a.len());
                let copy = a[i].clone();
                a.push(copy);
            }
            2 => a.clear(),
            3 => a.push(toml::Value::String("junk".into())),
            _ => *target = toml::Value::Integer(1),
        },
        toml::Value::Table(t) => {
            let keys: Vec<String> = t.keys().cloned().collect();
            match rng.random_range(0..4) {
                0 if !keys.is_empty() => {
                    let k = &keys[rng.random_range(0..keys.len())];
                    t.remove(k);
                }
                1 if !keys.is_empty() => {
                    let k = keys[rng.random_range(0..keys.len())].clone();
                    if let Some(v) = t.remove(&k) {
                        t.insert(format!("{k}s"), v);
                    }
                }
                2 if !keys.is_empty() => {
                    let k = keys[rng.random_range(0..keys.len())].clone();
                    let v = t[&k].clone();
                    t.insert(format!("{k}_copy"), v);
                }
                _ if !path.is_empty() => *target = toml::Value::Float(1.0),
                _ => {}
            }
        }
        toml::Value::Datetime(_) => *target = toml::Value::Integer(0),
    }
}

/// Runs one scenario text; `Err` with a message if it panicked.
fn exercise(text: &str, name: &str, counts: &mut Counts) -> Result<(), String> {
    let started = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let scenario = match Scenario::from_toml_str(text, "mutant.toml") {
            Ok(s) => s,
            Err(e) => {
                // A refusal must say something.
                assert!(!e.to_string().is_empty());
                return 0;
            }
        };
        let mut built = match scenario.build() {
            Ok(b) => b,
            Err(e) => {
                assert!(!e.to_string().is_empty());
                return 0;
            }
        };
        let steps = built.simulation.steps().min(STEPS);
        built.simulation = built.simulation.clone().with_steps(steps);
        let outcome = built.run(&mut |_, _| {});
        // Outputs of a finished run can be written.
        let _ = strata::io::trajectory_csv(&outcome.trajectory);
        let _ = strata::io::figure_svg(&built.figure("mutant", &outcome));
        if outcome.error.is_some() { 1 } else { 2 }
    }));
    counts.mutants += 1;
    let seconds = started.elapsed().as_secs_f64();
    if seconds > counts.slowest.0 {
        counts.slowest = (seconds, name.to_string());
    }
    match outcome {
        Ok(0) => counts.refused += 1,
        Ok(1) => counts.stopped += 1,
        Ok(_) => counts.completed += 1,
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            return Err(message);
        }
    }
    Ok(())
}

fn corpus(counts: &mut Counts) -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_corpus");
    let mut failures = Vec::new();
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return failures;
    };
    let mut files: Vec<_> = entries.map(|e| e.expect("entry").path()).collect();
    files.sort();
    for file in files {
        let text = std::fs::read_to_string(&file).expect("readable");
        if let Err(message) = exercise(&text, &file.display().to_string(), counts) {
            failures.push(format!("{}: panicked: {message}", file.display()));
        }
    }
    failures
}

fn fuzz(mutants: usize, seed: u64) {
    // The panics are caught and reported below; keep their default messages off the output.
    std::panic::set_hook(Box::new(|_| {}));
    let base = shipped();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut counts = Counts::default();
    let mut failures = corpus(&mut counts);
    for i in 0..mutants {
        let (file, table) = &base[i % base.len()];
        let mut value = toml::Value::Table(table.clone());
        let changes = 1 + rng.random_range(0..3);
        for _ in 0..changes {
            mutate(&mut value, &mut rng);
        }
        let Ok(text) = toml::to_string(&value) else {
            continue;
        };
        if let Err(message) = exercise(&text, &format!("mutant {i} of {file}"), &mut counts) {
            failures.push(format!(
                "mutant {i} of {file} panicked: {message}\n--- mutant ---\n{text}"
            ));
            if failures.len() >= 5 {
                break;
            }
        }
    }
    let _ = std::panic::take_hook();
    println!(
        "{} mutants: {} refused (exit 2), {} stopped early (exit 3), {} completed (exit 0); slowest {:.2} s ({})",
        counts.mutants,
        counts.refused,
        counts.stopped,
        counts.completed,
        counts.slowest.0,
        counts.slowest.1
    );
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // The mutants reach every stage.
    assert!(counts.refused > 0 && counts.completed > 0, "{counts:?}");
}

#[test]
fn two_thousand_mutants_of_the_shipped_scenarios_never_panic() {
    fuzz(2_000, 1);
}

#[test]
#[ignore = "long run: cargo test --release -p strata --test fuzz_scenarios -- --ignored"]
fn a_hundred_thousand_mutants_never_panic() {
    fuzz(100_000, 2);
}

#[test]
fn the_rng_is_seeded() {
    let mut a = ChaCha8Rng::seed_from_u64(1);
    let mut b = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(a.next_u64(), b.next_u64());
}
