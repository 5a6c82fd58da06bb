//! `strata run SCENARIO --out DIR`.

use std::path::Path;
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressStyle};
use strata::catalogue::UnsolvedSteps;
use strata::scenario::Scenario;
use strata::sim::Summary;

use crate::error::CliError;
use crate::output::{write_atomic, write_figure, write_trajectory};

/// Samples between progress-bar updates.
const PROGRESS_EVERY: usize = 25;

pub fn progress_bar(total: u64, message: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if let Ok(style) =
        ProgressStyle::with_template("{msg:40!} [{bar:30}] {pos}/{len} ({elapsed}, eta {eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message.to_string());
    bar
}

/// Largest scenario file read, bytes (16 MiB).
pub const MAX_SCENARIO_BYTES: u64 = 16 * 1024 * 1024;

/// The text of the scenario file `path`, reading at most [`MAX_SCENARIO_BYTES`] of it (devices
/// such as `/dev/zero` included); a larger file is an error naming the file and the limit.
pub fn read_scenario(path: &Path) -> Result<String, CliError> {
    use std::io::Read as _;
    let error = |source| CliError::Read {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(error)?;
    let mut text = String::new();
    file.take(MAX_SCENARIO_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(error)?;
    if text.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(error(std::io::Error::other(format!(
            "the file is larger than the limit of 16 MiB ({MAX_SCENARIO_BYTES} bytes); accepted: a scenario file of at most 16 MiB"
        ))));
    }
    Ok(text)
}

/// Exit status of a `--strict` run with unsolved steps.
pub const UNSOLVED_EXIT: u8 = 4;

/// Runs `path`, writes the outputs to `out`; with `strict`, a run with a step that did not end
/// `solved` or `open` exits with [`UNSOLVED_EXIT`].
pub fn run(path: &Path, out: &Path, strict: bool) -> Result<ExitCode, CliError> {
    let text = read_scenario(path)?;
    let scenario_error = |source| CliError::Scenario {
        path: path.to_path_buf(),
        source,
    };
    let scenario =
        Scenario::from_toml_str(&text, &path.display().to_string()).map_err(scenario_error)?;
    let mut built = scenario.build().map_err(scenario_error)?;
    for warning in &built.warnings {
        crate::console::warn(&format!("warning: {}: {warning}", path.display()));
    }
    let _claimed =
        crate::output::OutputDir::claim_for(out, &["trajectory.csv", "summary.json", "plot.svg"])?;
    let steps = built.simulation.steps();
    let bar = progress_bar(steps as u64, &built.name);
    let outcome = built.run(&mut |done, _| {
        if done % PROGRESS_EVERY == 0 {
            bar.set_position(done as u64);
        }
    });
    bar.finish_and_clear();
    let trajectory = &outcome.trajectory;
    let summary = Summary::of(trajectory, &built.bounds);
    write_trajectory(&out.join("trajectory.csv"), trajectory)?;
    let unsolved = UnsolvedSteps::of(trajectory);
    write_atomic(
        &out.join("summary.json"),
        built.summary_json(&outcome).as_bytes(),
    )?;
    write_figure(&out.join("plot.svg"), &built.figure("plot", &outcome))?;
    if let Some(source) = outcome.error {
        return Err(CliError::Simulation {
            scenario: path.to_path_buf(),
            out: out.to_path_buf(),
            steps: trajectory.len(),
            source: Box::new(source),
        });
    }
    crate::console::say(&format!(
        "{}: {} samples, controller `{}`, median {:.1} µs per step (p95 {:.1}, max {:.1}), {} bound violations",
        built.name,
        summary.steps,
        built.controller.name(),
        summary.compute_time_us.median,
        summary.compute_time_us.p95,
        summary.compute_time_us.max,
        summary.total_violations()
    ));
    let finals: Vec<String> = summary
        .final_outputs
        .iter()
        .map(|(n, v)| format!("{n} = {v:.4}"))
        .collect();
    crate::console::say(&format!("final outputs: {}", finals.join(", ")));
    crate::console::say(&format!(
        "wrote {0}/trajectory.csv, {0}/summary.json, {0}/plot.svg",
        out.display()
    ));
    if let (Some(first), Some(status)) = (unsolved.first, unsolved.first_status) {
        let time = trajectory.steps.get(first).map_or(f64::NAN, |s| s.time);
        crate::console::warn(&format!(
            "warning: {}: {} of {} steps did not end solved ({}); the first is step {first} (t = {time} s, {}); see the `status` column of {}/trajectory.csv",
            built.name,
            unsolved.total(),
            trajectory.len(),
            unsolved.describe(),
            status.as_str(),
            out.display()
        ));
        if strict {
            return Ok(ExitCode::from(UNSOLVED_EXIT));
        }
    }
    Ok(ExitCode::SUCCESS)
}
