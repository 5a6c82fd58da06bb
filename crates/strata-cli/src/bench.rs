//! `strata bench [--out DIR] [--quick] [--only TEXT]`: every controller on the benchmark
//! problems, timed per step in closed loop, with its model work and the bare cost of that
//! work, and the per-step time against N2; the table on the terminal, bench.md, bench.json and
//! bench.svg in DIR.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use strata::bench::{BenchReport, Machine, cases, measure_case, measure_scaling, scaling_cases};

use crate::error::CliError;
use crate::output::{Staging, write_atomic};
use crate::progress::progress_bar;

/// Seconds of timed stepping per case (1 to 5 closed loops), by mode.
const SECONDS_PER_CASE: f64 = 3.0;
const QUICK_SECONDS_PER_CASE: f64 = 0.0;
/// Samples and timed loops of each scaling point, by mode.
const SCALING: (usize, usize) = (10, 3);
const QUICK_SCALING: (usize, usize) = (3, 1);

/// Runs the benchmark and writes its report.
pub fn bench(out: &Path, quick: bool, only: Option<&str>) -> Result<ExitCode, CliError> {
    let mut list = cases(quick);
    let (samples, loops) = if quick { QUICK_SCALING } else { SCALING };
    let mut scaling = scaling_cases(samples);
    if let Some(text) = only {
        let ids: Vec<String> = list.iter().map(|c| c.id.clone()).collect();
        list.retain(|c| c.id.contains(text));
        if !"scaling".contains(text) {
            scaling.clear();
        }
        if list.is_empty() && scaling.is_empty() {
            let mut ids = ids;
            ids.push("scaling".into());
            return Err(CliError::UnknownBenchCase {
                only: text.into(),
                ids,
            });
        }
    }
    let _claimed =
        crate::output::OutputDir::claim_for(out, &["bench.md", "bench.json", "bench.svg"])?;
    let seconds = if quick {
        QUICK_SECONDS_PER_CASE
    } else {
        SECONDS_PER_CASE
    };
    let bar = progress_bar((list.len() + scaling.len()) as u64, "bench");
    let mut report = BenchReport {
        machine: Machine::detect(),
        quick,
        cases: Vec::with_capacity(list.len()),
        scaling: Vec::with_capacity(scaling.len()),
    };
    for case in &list {
        bar.set_message(case.id.clone());
        let result = measure_case(case, seconds).map_err(|source| CliError::Scenario {
            path: PathBuf::from(&case.source),
            source,
        })?;
        if !result.completed {
            crate::console::warn(&format!(
                "warning: {}: a closed loop stopped early; its times cover the samples run",
                case.id
            ));
        }
        report.cases.push(result);
        bar.inc(1);
    }
    for point in &scaling {
        bar.set_message(format!(
            "scaling {} N2 = {}",
            point.controller, point.prediction_horizon
        ));
        let result = measure_scaling(point, loops).map_err(|source| CliError::Scenario {
            path: PathBuf::from("scenarios/cstr/nmpc_setpoint_n200.toml"),
            source,
        })?;
        report.scaling.push(result);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let markdown = report.markdown();
    crate::console::say(&markdown);
    // The files appear together or not at all, and a figure of an earlier run does not stay
    // beside a report without one.
    let staging = Staging::create(out)?;
    write_atomic(&staging.path("bench.md"), markdown.as_bytes())?;
    write_atomic(&staging.path("bench.json"), report.json().as_bytes())?;
    if !report.scaling.is_empty() {
        let svg = strata::bench::bench_svg(&report).map_err(|e| CliError::Plot {
            path: out.join("bench.svg"),
            message: e.to_string(),
        })?;
        write_atomic(&staging.path("bench.svg"), svg.as_bytes())?;
    }
    staging.publish(&|path| path.file_name().is_some_and(|n| n == "bench.svg"))?;
    let mut written = vec!["bench.md", "bench.json"];
    if !report.scaling.is_empty() {
        written.push("bench.svg");
    }
    crate::console::say(&format!(
        "wrote {}",
        written
            .iter()
            .map(|f| out.join(f).display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(ExitCode::SUCCESS)
}
