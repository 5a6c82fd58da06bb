//! `strata compare A.toml B.toml [C.toml …] --out DIR`: runs scenarios of one plant and writes
//! compare.md, compare.json and compare.svg — closed-loop cost with the first scenario's
//! weights, IAE per output, violations, statuses, step times and their ratio to the first run.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use strata::scenario::Comparison;

use crate::error::CliError;
use crate::output::{Staging, write_atomic};
use crate::progress::progress_bar;

/// Runs the scenarios, each with the `--set` keys `settings`, and writes the comparison.
pub fn compare(paths: &[PathBuf], out: &Path, settings: &[String]) -> Result<ExitCode, CliError> {
    let settings = crate::run::parse_settings(settings)?;
    let mut built = Vec::new();
    for path in paths {
        let one = crate::run::build_scenario(path, &settings, false)?;
        for warning in &one.warnings {
            crate::console::warn(&format!("warning: {}: {warning}", path.display()));
        }
        built.push((path.display().to_string(), one));
    }
    Comparison::check(&built).map_err(|message| CliError::Compare { message })?;
    let _claimed =
        crate::output::OutputDir::claim_for(out, &["compare.md", "compare.json", "compare.svg"])?;
    let mut bar: Option<indicatif::ProgressBar> = None;
    let mut current = usize::MAX;
    let names: Vec<String> = built.iter().map(|(_, b)| b.name.clone()).collect();
    let totals: Vec<usize> = built.iter().map(|(_, b)| b.simulation.steps()).collect();
    let comparison = Comparison::run(built, &mut |run, done, _| {
        if run != current {
            if let Some(previous) = bar.take() {
                previous.finish_and_clear();
            }
            bar = Some(progress_bar(totals[run] as u64, &names[run]));
            current = run;
        }
        if done % 25 == 0
            && let Some(bar) = &bar
        {
            bar.set_position(done as u64);
        }
    })
    .map_err(|message| CliError::Compare { message })?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let runs = &comparison.runs;
    let output_names = comparison.output_names();
    let input_names = comparison.input_names();
    let (gamma, lambda) = (&comparison.output_weights, &comparison.move_weights);
    // compare.md
    let mut md = String::new();
    md.push_str("# Comparison\n\n");
    md.push_str(&format!(
        "Closed-loop cost `Σ_k Σ_i γ_i (w_i − y_i(k+1))² + Σ_k Σ_i λ_i Δu_i(k)²` with the weights of the first scenario (γ = {gamma:?}, λ = {lambda:?}); IAE `Σ_k |w_i − y_i(k)|·Ts`; Σ|Δu| the input's total variation `Σ_k |u_i(k) − u_i(k−1)|` from u(−1); levels met: per priority level, the % of samples at which every goal of the level was met; step times are the controller's wall clock in this run (not a benchmark; with a real-time iteration the feedback phase, the call that gave the input, is shown apart).\n\n"
    ));
    md.push_str("| run | file | cost | ");
    for name in &output_names {
        md.push_str(&format!("IAE {name} | "));
    }
    md.push_str("violations | statuses | step µs median / p95 / max | time ratio to the first | iterations median / max | ");
    // The feedback phase, when a run prepares its samples (a real-time iteration).
    let with_feedback = runs.iter().any(|r| r.measures.prepared);
    if with_feedback {
        md.push_str("feedback µs median / p95 / max | ");
    }
    for name in &input_names {
        md.push_str(&format!("Σ|Δu| {name} | "));
    }
    // The priority levels' account, when a run has levels: % of samples met, level 1 first.
    let with_levels = runs.iter().any(|r| !r.measures.levels_met.is_empty());
    if with_levels {
        md.push_str("levels met % (1 / 2 / …) | ");
    }
    md.push_str("\n|");
    let columns = 8
        + output_names.len()
        + input_names.len()
        + usize::from(with_levels)
        + usize::from(with_feedback);
    for _ in 0..columns {
        md.push_str("---|");
    }
    md.push('\n');
    for (i, run) in runs.iter().enumerate() {
        let m = &run.measures;
        let statuses = m
            .statuses
            .iter()
            .map(|(n, c)| format!("{n} {c}"))
            .collect::<Vec<_>>()
            .join(", ");
        let ratio = comparison.time_ratio(i);
        md.push_str(&format!(
            "| {} | `{}` | {:.6e} | ",
            run.label(),
            run.file,
            m.cost
        ));
        for v in &m.iae {
            md.push_str(&if v.is_finite() {
                format!("{v:.4e} | ")
            } else {
                "– | ".into()
            });
        }
        md.push_str(&format!(
            "{} | {statuses} | {:.1} / {:.1} / {:.1} | {ratio:.2} | {} / {} |",
            m.violations,
            m.step_time_us.0,
            m.step_time_us.1,
            m.step_time_us.2,
            m.iterations.0,
            m.iterations.1
        ));
        if with_feedback {
            md.push_str(&format!(
                " {:.1} / {:.1} / {:.1} |",
                m.feedback_time_us.0, m.feedback_time_us.1, m.feedback_time_us.2
            ));
        }
        for v in &m.input_total_variation {
            md.push_str(&format!(" {v:.4e} |"));
        }
        if with_levels {
            let met = m
                .levels_met
                .iter()
                .map(|v| format!("{:.0}", 100.0 * v))
                .collect::<Vec<_>>()
                .join(" / ");
            md.push_str(&format!(
                " {} |",
                if met.is_empty() { "–".into() } else { met }
            ));
        }
        md.push('\n');
        if let Some(e) = &run.outcome.error {
            md.push_str(&format!("\n> `{}` stopped early: {e}\n\n", run.file));
        }
    }
    md.push_str("\n![the runs overlaid](compare.svg)\n");
    let svg = comparison.svg().map_err(|e| CliError::Plot {
        path: out.join("compare.svg"),
        message: e.to_string(),
    })?;
    // The three files appear together or not at all.
    let staging = Staging::create(out)?;
    write_atomic(&staging.path("compare.svg"), svg.as_bytes())?;
    write_atomic(&staging.path("compare.md"), md.as_bytes())?;
    write_atomic(&staging.path("compare.json"), comparison.json().as_bytes())?;
    staging.publish(&|_| false)?;
    for (i, run) in runs.iter().enumerate() {
        let m = &run.measures;
        crate::console::say(&format!(
            "{}: cost {:.6e}, {} violations, {} unsolved steps, median {:.1} µs per step ({:.2}× the first)",
            run.label(),
            m.cost,
            m.violations,
            m.unsolved(),
            m.step_time_us.0,
            comparison.time_ratio(i)
        ));
    }
    crate::console::say(&format!(
        "wrote {}, {} and {}",
        out.join("compare.md").display(),
        out.join("compare.json").display(),
        out.join("compare.svg").display()
    ));
    let stopped = runs.iter().any(|r| r.outcome.error.is_some());
    Ok(if stopped {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}
