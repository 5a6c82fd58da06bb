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

#[path = "fuzz_support/mutate.rs"]
mod mutate;
use mutate::{mutate, shipped};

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
