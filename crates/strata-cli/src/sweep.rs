//! `strata sweep SCENARIO --out DIR`: every variant of the scenario's `[sweep]` section in
//! parallel, `sweep.csv` (rows appended as runs finish, so an interrupted campaign keeps every
//! finished run; `--resume` skips them), `sweep.json` and `sweep.svg`; or, with `--emit`, one
//! scenario file per variant for any scheduler.

use std::io::{IsTerminal as _, Write as _};
use std::path::Path;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

use strata::sweep::{Sweep, SweepRun, run_sweep};

use crate::error::CliError;
use crate::output::write_atomic;

fn write_error(path: &Path) -> impl FnOnce(std::io::Error) -> CliError + '_ {
    move |source| CliError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// The variants already in `sweep.csv` (complete lines after the header), as `(index, line)`.
fn finished(path: &Path) -> (Option<String>, Vec<(usize, String)>) {
    let Ok(text) = std::fs::read_to_string(path) else {
        return (None, Vec::new());
    };
    let mut lines = text.split_inclusive('\n');
    let Some(header) = lines.next().filter(|h| h.ends_with('\n')) else {
        return (None, Vec::new());
    };
    let mut rows = Vec::new();
    for line in lines {
        // Every row is written with its newline in one call: a line without one was cut by an
        // interruption, and its run is done again.
        if !line.ends_with('\n') {
            continue;
        }
        let index = line.split(',').next().and_then(|c| c.parse::<usize>().ok());
        if let Some(index) = index
            && !rows.iter().any(|(i, _)| *i == index)
        {
            rows.push((index, line.to_string()));
        }
    }
    (Some(header.to_string()), rows)
}

/// What `strata sweep` does besides running every variant here.
pub struct Mode<'a> {
    /// Threads (0: one per core).
    pub threads: usize,
    /// Keep the rows already in `sweep.csv`.
    pub resume: bool,
    /// Write the variants' scenario files instead of running them.
    pub emit: Option<&'a Path>,
    /// Build the outputs from run folders made elsewhere.
    pub collect: Option<&'a Path>,
}

pub fn sweep(path: &Path, out: &Path, mode: &Mode<'_>) -> Result<ExitCode, CliError> {
    let (threads, resume) = (mode.threads, mode.resume);
    let text = crate::run::read_scenario(path)?;
    let scenario_error = |source| CliError::Scenario {
        path: path.to_path_buf(),
        source,
    };
    let sweep = Sweep::from_toml_str(&text, &path.display().to_string()).map_err(scenario_error)?;
    if let Some(dir) = mode.emit {
        return emit_variants(&sweep, dir).map(|()| ExitCode::SUCCESS);
    }
    if let Some(dir) = mode.collect {
        return collect(&sweep, dir, out).map(|()| ExitCode::SUCCESS);
    }
    let _claimed =
        crate::output::OutputDir::claim_for(out, &["sweep.csv", "sweep.json", "sweep.svg"])?;
    let csv_path = out.join("sweep.csv");
    let labels = sweep.labels();
    let (header, done) = if resume {
        finished(&csv_path)
    } else {
        (None, Vec::new())
    };
    let todo: Vec<usize> = (0..sweep.len())
        .filter(|i| !done.iter().any(|(j, _)| j == i))
        .collect();
    if resume && !done.is_empty() {
        crate::console::say(&format!(
            "{}: {} of {} runs already in {}, running the other {}",
            path.display(),
            done.len(),
            sweep.len(),
            csv_path.display(),
            todo.len()
        ));
    }
    // Rows are appended as runs finish: the file is valid CSV after every line.
    let mut file = std::fs::File::create(&csv_path).map_err(write_error(&csv_path))?;
    if let Some(header) = &header {
        let mut kept = header.clone();
        for (_, line) in &done {
            kept.push_str(line);
        }
        file.write_all(kept.as_bytes())
            .map_err(write_error(&csv_path))?;
    }
    let sink = Mutex::new((file, header.is_some(), None::<std::io::Error>));
    let total = todo.len();
    let bar = crate::progress::progress_bar(total as u64, &format!("sweep {}", path.display()));
    let terminal = std::io::stderr().is_terminal();
    let counter = Mutex::new(0usize);
    let started = Instant::now();
    let on_done = |run: &SweepRun| {
        let mut guard = sink
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let (file, has_header, failure) = &mut *guard;
        let mut line = String::new();
        if !*has_header {
            line.push_str(&strata::sweep::sweep_csv_header(&labels, run));
            *has_header = true;
        }
        line.push_str(&strata::sweep::sweep_csv_row(run));
        if let Err(e) = file.write_all(line.as_bytes()).and_then(|()| file.flush()) {
            failure.get_or_insert(e);
        }
        drop(guard);
        let mut count = counter
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        *count += 1;
        bar.set_position(*count as u64);
        if !terminal
            && (*count * 10 / total.max(1) != (*count - 1) * 10 / total.max(1) || *count == total)
        {
            crate::console::say(&format!("sweep: {}/{} runs done", *count, total));
        }
    };
    let runs = run_sweep(&sweep, &todo, threads, &on_done).map_err(scenario_error)?;
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    if let Some(source) = sink
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .2
    {
        return Err(CliError::Write {
            path: csv_path,
            source,
        });
    }
    // The final file: every row in variant order.
    let mut rows: Vec<(usize, String)> = done;
    rows.extend(
        runs.iter()
            .map(|r| (r.index, strata::sweep::sweep_csv_row(r))),
    );
    rows.sort_by_key(|(i, _)| *i);
    let header = header.or_else(|| {
        runs.first()
            .map(|r| strata::sweep::sweep_csv_header(&labels, r))
    });
    let mut csv = header.unwrap_or_default();
    for (_, line) in &rows {
        csv.push_str(line);
    }
    write_atomic(&csv_path, csv.as_bytes())?;
    let name = sweep.name().to_string();
    write_json_and_svg(&name, &runs, out)?;
    let passed = runs.iter().filter(|r| r.passed).count();
    crate::console::say(&format!(
        "{name}: {passed} of {} runs pass{} in {elapsed:.1} s on {} threads",
        runs.len(),
        if rows.len() > runs.len() {
            format!(
                " ({} earlier runs kept from {})",
                rows.len() - runs.len(),
                csv_path.display()
            )
        } else {
            String::new()
        },
        if threads == 0 {
            std::thread::available_parallelism().map_or(1, usize::from)
        } else {
            threads
        }
    ));
    crate::console::say(&format!(
        "wrote {}, {}, {}",
        csv_path.display(),
        out.join("sweep.json").display(),
        out.join("sweep.svg").display()
    ));
    Ok(ExitCode::SUCCESS)
}

/// One scenario file per variant and `manifest.json`, for `strata run` under any scheduler.
fn emit_variants(sweep: &Sweep, dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(write_error(dir))?;
    let mut manifest = Vec::with_capacity(sweep.len());
    for i in 0..sweep.len() {
        let variant = sweep.variant(i).map_err(|source| CliError::Scenario {
            path: sweep.file().into(),
            source,
        })?;
        let file = format!("variant_{i:05}.toml");
        write_atomic(&dir.join(&file), variant.text.as_bytes())?;
        manifest.push(serde_json::json!({
            "index": i,
            "file": file,
            "out": format!("variant_{i:05}"),
            "values": variant.values.iter().map(|(k, v)| serde_json::json!({"key": k, "value": v})).collect::<Vec<_>>(),
        }));
    }
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "scenario": sweep.file(),
        "variants": manifest,
    }))
    .unwrap_or_default();
    write_atomic(&dir.join("manifest.json"), text.as_bytes())?;
    crate::console::say(&format!(
        "wrote {} scenario files and manifest.json to {}; run each with `strata run FILE --out DIR`",
        sweep.len(),
        dir.display()
    ));
    Ok(())
}

/// `sweep.json` and `sweep.svg` of `runs`.
fn write_json_and_svg(name: &str, runs: &[SweepRun], out: &Path) -> Result<(), CliError> {
    write_atomic(
        &out.join("sweep.json"),
        strata::sweep::sweep_json(name, runs).as_bytes(),
    )?;
    if !runs.is_empty() {
        let svg_path = out.join("sweep.svg");
        let svg = strata::sweep::sweep_svg(name, runs).map_err(|e| CliError::Plot {
            path: svg_path.clone(),
            message: e.to_string(),
        })?;
        write_atomic(&svg_path, svg.as_bytes())?;
    }
    Ok(())
}

/// The outputs from `dir/variant_NNNNN/trajectory.csv` (and its `summary.json`), as written
/// by `strata run` on the files of `--emit`; variants without a folder are listed as missing.
fn collect(sweep: &Sweep, dir: &Path, out: &Path) -> Result<(), CliError> {
    let mut runs = Vec::new();
    let mut missing = Vec::new();
    for i in 0..sweep.len() {
        let folder = dir.join(format!("variant_{i:05}"));
        let csv_path = folder.join("trajectory.csv");
        let Ok(text) = std::fs::read_to_string(&csv_path) else {
            missing.push(i);
            continue;
        };
        let error = std::fs::read_to_string(folder.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v.get("error").and_then(|e| e.as_str().map(String::from)));
        let run = strata::sweep::collect_variant(sweep, i, &text, error).map_err(|message| {
            CliError::Read {
                path: csv_path.clone(),
                source: std::io::Error::other(message),
            }
        })?;
        runs.push(run);
    }
    if runs.is_empty() {
        return Err(CliError::Read {
            path: dir.to_path_buf(),
            source: std::io::Error::other(format!(
                "no run folder variant_NNNNN/trajectory.csv of the {} variants; accepted: the --out folders of `strata run` on the files of `strata sweep --emit`",
                sweep.len()
            )),
        });
    }
    let _claimed =
        crate::output::OutputDir::claim_for(out, &["sweep.csv", "sweep.json", "sweep.svg"])?;
    let labels = sweep.labels();
    let csv_path = out.join("sweep.csv");
    write_atomic(
        &csv_path,
        strata::sweep::sweep_csv(&labels, &runs).as_bytes(),
    )?;
    write_json_and_svg(sweep.name(), &runs, out)?;
    let passed = runs.iter().filter(|r| r.passed).count();
    crate::console::say(&format!(
        "{}: {passed} of {} collected runs pass",
        sweep.name(),
        runs.len()
    ));
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
        crate::console::warn(&format!(
            "warning: {} of {} variants have no run folder in {} (variants {}{})",
            missing.len(),
            sweep.len(),
            dir.display(),
            shown.join(", "),
            if missing.len() > 10 { ", …" } else { "" }
        ));
    }
    crate::console::say(&format!(
        "wrote {}, {}, {}",
        csv_path.display(),
        out.join("sweep.json").display(),
        out.join("sweep.svg").display()
    ));
    Ok(())
}
