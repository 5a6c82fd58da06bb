//! The scenario fuzzer, run through the binary: mutants of the shipped scenarios (the
//! mutations of `crates/strata/tests/fuzz_support/mutate.rs`), each shortened to three samples
//! of its plant (a mutation that lengthens the run is undone), are given to `strata run` under a
//! memory guard (`ulimit -v`, 4 GiB of address space) and a time guard. Every mutant must end with exit status 0, 2, 3 or 4 (the README's
//! contract), never a panic, an abort or a signal; a refused mutant (exit 2) must say why and
//! write nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "../../strata/tests/fuzz_support/mutate.rs"]
mod mutate;
use mutate::{mutate, shipped};

/// Longest time a mutant may take.
const TIME_GUARD: Duration = Duration::from_secs(60);
/// Address space of a mutant's process, KiB.
const MEMORY_GUARD_KIB: u64 = 4 * 1024 * 1024;

fn temp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("strata-fuzz-binary-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary directory");
    dir
}

/// The scenario with `duration` set to three samples of its plant.
fn three_samples(table: &toml::Table) -> Option<toml::Table> {
    let text = toml::to_string(table).ok()?;
    let built = strata::scenario::Scenario::from_toml_str(&text, "base.toml")
        .and_then(|s| s.build())
        .ok()?;
    let ts = built.simulation.plant().sample_time();
    let mut short = table.clone();
    short.insert("duration".into(), toml::Value::Float(3.0 * ts));
    Some(short)
}

/// Runs `strata run file --out out` under the guards; the exit code (None: killed by a
/// signal), stderr and the time taken.
fn run_guarded(file: &Path, out: &Path) -> (Option<i32>, String, Duration) {
    let script = format!("ulimit -v {MEMORY_GUARD_KIB} && exec \"$0\" run \"$1\" --out \"$2\"",);
    let started = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_strata"))
        .arg(file)
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    loop {
        match child.try_wait().expect("wait") {
            Some(_) => break,
            None if started.elapsed() > TIME_GUARD => {
                let _ = child.kill();
                let _ = child.wait();
                return (None, "killed by the time guard".into(), started.elapsed());
            }
            None => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    let output = child.wait_with_output().expect("output");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
        started.elapsed(),
    )
}

#[test]
fn five_hundred_mutants_run_through_the_binary_keep_the_exit_status_contract() {
    fuzz_binary(500, 7);
}

#[test]
#[ignore = "long run: cargo test --release -p strata-cli --test fuzz_binary -- --ignored"]
fn twenty_thousand_mutants_run_through_the_binary_keep_the_exit_status_contract() {
    fuzz_binary(20_000, 8);
}

fn fuzz_binary(mutants: usize, seed: u64) {
    let base: Vec<(String, toml::Table)> = shipped()
        .into_iter()
        .filter_map(|(file, table)| Some((file, three_samples(&table)?)))
        .collect();
    assert!(base.len() >= 30, "{} scenarios", base.len());
    let dir = temp_dir();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut counts = [0usize; 5];
    let mut slowest = (Duration::ZERO, String::new());
    let mut failures = Vec::new();
    for i in 0..mutants {
        let (file, table) = &base[i % base.len()];
        let mut value = toml::Value::Table(table.clone());
        for _ in 0..1 + rng.random_range(0..3) {
            mutate(&mut value, &mut rng);
        }
        // A longer duration stays at three samples: a valid long run takes the time its work
        // asks for (up to the work limit), which is not what the guard is for; a duration
        // that is invalid (NaN, negative, a string, missing) is kept, to be refused.
        if let (toml::Value::Table(t), Some(base)) = (&mut value, table.get("duration")) {
            let longer = match (t.get("duration"), base.as_float()) {
                (Some(toml::Value::Float(d)), Some(b)) => *d > b,
                (Some(toml::Value::Integer(d)), Some(b)) => (*d as f64) > b,
                _ => false,
            };
            if longer {
                t.insert("duration".into(), base.clone());
            }
        }
        let Ok(text) = toml::to_string(&value) else {
            continue;
        };
        let path = dir.join(format!("mutant_{i}.toml"));
        std::fs::write(&path, &text).expect("write mutant");
        let out = dir.join(format!("out_{i}"));
        let (code, stderr, took) = run_guarded(&path, &out);
        if took > slowest.0 {
            slowest = (took, format!("mutant {i} of {file}"));
        }
        let fail =
            |why: &str| format!("mutant {i} of {file}: {why}\n{stderr}\n--- mutant ---\n{text}");
        match code {
            Some(c @ 0..=4) if !stderr.contains("panicked") => {
                counts[c as usize] += 1;
                if c == 2 {
                    if !stderr.contains("error:") {
                        failures.push(fail("exit 2 without a message"));
                    }
                    if out.join("trajectory.csv").exists() {
                        failures.push(fail("exit 2 but trajectory.csv was written"));
                    }
                }
            }
            other => failures.push(fail(&format!("exit status {other:?}"))),
        }
        if failures.len() >= 3 {
            break;
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "{mutants} mutants through the binary: {} completed (exit 0), {} refused (exit 2), {} stopped early (exit 3), {} unsolved steps (exit 4, never without --strict); slowest {:.2} s ({})",
        counts[0],
        counts[2],
        counts[3],
        counts[4],
        slowest.0.as_secs_f64(),
        slowest.1
    );
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    assert_eq!(counts[1], 0, "exit 1 belongs to reproduce");
    assert_eq!(counts[4], 0, "exit 4 belongs to run --strict");
    assert!(counts[0] > 0 && counts[2] > 0, "{counts:?}");
}
