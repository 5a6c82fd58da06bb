//! `strata run SCENARIO --out DIR`.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write as _};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use strata::io::CsvStream;
use strata::scenario::{BuiltScenario, Scenario};
use strata::sim::{
    ReducedTrajectory, SimOutcome, StepRecord, StepSink, Summary, SummaryBuilder, Trajectory,
};

use crate::error::CliError;
use crate::output::{Staging, write_atomic, write_atomic_with, write_figure};

/// Samples between progress updates.
const PROGRESS_EVERY: usize = 25;

/// Largest scenario file read, bytes (16 MiB).
pub const MAX_SCENARIO_BYTES: u64 = 16 * 1024 * 1024;

/// The text of the scenario file `path`, reading at most [`MAX_SCENARIO_BYTES`] of it; a larger
/// file is an error naming the file and the limit. Only a regular file (or a link to one) is
/// read: a named pipe with no writer would block forever, and a device never ends.
pub fn read_scenario(path: &Path) -> Result<String, CliError> {
    use std::io::Read as _;
    let error = |source| CliError::Read {
        path: path.to_path_buf(),
        source,
    };
    let kind = std::fs::metadata(path).map_err(error)?.file_type();
    if !kind.is_file() {
        return Err(error(std::io::Error::other(format!(
            "it is {}, not a regular file; accepted: a scenario file (TOML) on disk — write a pipe's or a device's text to a file first",
            file_kind(&kind)
        ))));
    }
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

/// What a file that is not a regular file is, for the message that refuses it.
fn file_kind(kind: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if kind.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if kind.is_char_device() || kind.is_block_device() {
            return "a device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// `KEY=VALUE` of `--set`, split at the first `=`; anything else is an error naming it.
pub fn parse_settings(settings: &[String]) -> Result<Vec<(String, String)>, CliError> {
    settings
        .iter()
        .map(|s| match s.split_once('=') {
            Some((key, value)) if !key.trim().is_empty() => {
                Ok((key.trim().to_string(), value.trim().to_string()))
            }
            _ => Err(CliError::SettingSyntax { setting: s.clone() }),
        })
        .collect()
}

/// The scenario `path`, with the `--set` keys `settings` set as a `[sweep]` variant sets its
/// keys ([`strata::sweep::with_keys`]), built. An error of the file itself is reported at its
/// line in the file; one that only the settings cause names the settings.
pub fn build_scenario(
    path: &Path,
    settings: &[(String, String)],
    allow_large: bool,
) -> Result<BuiltScenario, CliError> {
    let text = read_scenario(path)?;
    let file = path.display().to_string();
    let scenario_error = |source| CliError::Scenario {
        path: path.to_path_buf(),
        source,
    };
    let scenario = Scenario::from_toml_str(&text, &file)
        .map_err(scenario_error)?
        .allow_large(allow_large);
    if settings.is_empty() {
        return scenario.build().map_err(scenario_error);
    }
    let setting_error =
        |source: strata::scenario::ScenarioError| CliError::setting(path, settings, source);
    let set_text = strata::sweep::with_keys(&text, settings).map_err(setting_error)?;
    match Scenario::from_toml_str(&set_text, &file).and_then(|s| s.allow_large(allow_large).build())
    {
        Ok(built) => Ok(built),
        Err(source) => {
            // The file's own error, at its line, before one of the settings.
            scenario.build().map_err(scenario_error)?;
            Err(setting_error(source))
        }
    }
}

/// Exit status of a `--strict` run with unsolved steps.
pub const UNSOLVED_EXIT: u8 = 4;

/// Runs `path`, writes the outputs to `out`; with `strict`, a run with a step that did not end
/// `solved` or `open` exits with [`UNSOLVED_EXIT`].
/// `settings` are the `--set` keys.
pub fn run(
    path: &Path,
    out: &Path,
    settings: &[String],
    strict: bool,
    allow_large: bool,
) -> Result<ExitCode, CliError> {
    let settings = parse_settings(settings)?;
    let mut built = build_scenario(path, &settings, allow_large)?;
    for warning in &built.warnings {
        crate::console::warn(&format!("warning: {}: {warning}", path.display()));
    }
    if let Some(difference) = &built.model_difference {
        crate::console::warn(&format!("model: {difference}"));
    }
    let _claimed =
        crate::output::OutputDir::claim_for(out, &["trajectory.csv", "summary.json", "plot.svg"])?;
    // Everything is written into a staging folder and moved into `out` at the end: a run
    // that fails to write leaves `out` as it was.
    let staging = Staging::create(out)?;
    staging.remove_on_interrupt(format!(
        "interrupted: nothing written; `{}` holds the previous outputs, if any",
        out.display()
    ));
    let steps = built.simulation.steps();
    let mut progress = crate::progress::Quiet::new(steps as u64, &built.name);
    let streamed = stream(&mut built, &staging, &mut |done| {
        if done % PROGRESS_EVERY == 0 {
            progress.set(done as u64);
        }
    });
    progress.finish();
    let (outcome, summary) = streamed?;
    let trajectory = &outcome.trajectory;
    let unsolved = &summary.unsolved;
    write_atomic(
        &staging.path("summary.json"),
        built.summary_json_of(&summary, &outcome).as_bytes(),
    )?;
    write_figure(&staging.path("plot.svg"), &built.figure("plot", &outcome))?;
    staging.publish(&|_| false)?;
    if let Some(source) = outcome.error {
        return Err(CliError::Simulation {
            scenario: path.to_path_buf(),
            out: out.to_path_buf(),
            steps: summary.steps,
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
        .map(|(n, v)| format!("{n} = {}", strata::figure::compact_number(*v, 6)))
        .collect();
    crate::console::say(&format!("final outputs: {}", finals.join(", ")));
    crate::console::say(&format!(
        "wrote {0}/trajectory.csv, {0}/summary.json, {0}/plot.svg",
        out.display()
    ));
    if let (Some(first), Some(status)) = (unsolved.first, unsolved.first_status) {
        let time = first as f64 * trajectory.sample_time;
        crate::console::warn(&format!(
            "warning: {}: {} of {} steps did not end solved ({}); the first is step {first} (t = {time} s, {}); see the `status` column of {}/trajectory.csv",
            built.name,
            unsolved.total(),
            summary.steps,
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

/// Where a streamed run's steps go: the CSV body on disk, the summary, the figure's reduced
/// trajectory. The first write error stops the run and is kept.
struct RunSinks {
    body: BufWriter<File>,
    csv: CsvStream,
    summary: SummaryBuilder,
    reduced: ReducedTrajectory,
    failed: Option<std::io::Error>,
}

impl StepSink for RunSinks {
    fn record(&mut self, step: &StepRecord) -> ControlFlow<()> {
        if let Err(e) = self.csv.push(&mut self.body, step) {
            self.failed = Some(e);
            return ControlFlow::Break(());
        }
        self.summary.push(step);
        self.reduced.record(step)
    }
}

/// Removes the CSV body however [`stream`] ends.
struct Body(PathBuf);

impl Drop for Body {
    fn drop(&mut self) {
        let _removed_if_present = std::fs::remove_file(&self.0);
    }
}

/// Runs `built`, streaming its rows to a body file in `staging` and writing `trajectory.csv` from
/// it at the end (byte for byte the CSV of the recorded run), so that memory stays bounded
/// however long the run: the summary is built as the steps come and the figure gets a
/// reduced trajectory ([`ReducedTrajectory`]). Returns the outcome with that reduced
/// trajectory, and the summary.
fn stream(
    built: &mut BuiltScenario,
    staging: &Staging,
    progress: &mut dyn FnMut(usize),
) -> Result<(SimOutcome, Summary), CliError> {
    let sim = &built.simulation;
    let info = sim.plant().info().clone();
    let csv_path = staging.path("trajectory.csv");
    let body = Body(staging.path(".trajectory.csv.body"));
    let write_error = |source| CliError::Write {
        path: csv_path.clone(),
        source,
    };
    let file = File::create(&body.0).map_err(write_error)?;
    let description = Trajectory {
        info: info.clone(),
        sample_time: sim.plant().sample_time(),
        initial_input: sim.initial_input().to_vec(),
        steps: Vec::new(),
        final_state: sim.initial_state().to_vec(),
    };
    let mut sinks = RunSinks {
        body: BufWriter::new(file),
        csv: CsvStream::new(&info),
        summary: SummaryBuilder::new(&info, &built.bounds, sim.initial_input(), sim.steps()),
        reduced: ReducedTrajectory::new(description, sim.steps()),
        failed: None,
    };
    let run = sim.run_streaming(
        built.controller.as_mut(),
        &mut |done, _| progress(done),
        &mut sinks,
    );
    if let Some(source) = sinks.failed.take() {
        return Err(write_error(source));
    }
    sinks.body.flush().map_err(write_error)?;
    drop(sinks.body);
    let reader = BufReader::new(File::open(&body.0).map_err(write_error)?);
    write_atomic_with(&csv_path, |w| sinks.csv.finish(reader, w))?;
    drop(body);
    let outcome = SimOutcome {
        trajectory: sinks.reduced.finish(&run.final_state),
        error: run.error,
    };
    Ok((outcome, sinks.summary.finish()))
}
