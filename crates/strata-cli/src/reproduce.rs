//! `strata reproduce --out DIR`: every registered experiment, compared with the papers.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use serde_json::{Value, json};
use strata::catalogue::{
    Check, ExperimentResult, SourceKind, scenario_description, select_experiments,
};

use crate::error::CliError;
use crate::output::{Staging, write_atomic, write_figure};
use crate::report_intro::{INTRODUCTION, guide};

fn number(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn fmt_number(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        format!("{v:.6}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }
}

struct Section {
    id: String,
    title: String,
    seconds: f64,
    result: ExperimentResult,
    figure_files: Vec<(String, String)>,
}

pub fn reproduce(out: &Path, only: Option<&str>) -> Result<ExitCode, CliError> {
    let list = select_experiments(only).map_err(|ids| CliError::UnknownExperiment {
        only: only.unwrap_or("").to_string(),
        ids: ids.iter().map(|id| id.to_string()).collect(),
    })?;
    let _claimed = crate::output::OutputDir::claim_for(out, &["report.md", "checks.json"])?;
    // Figures are drawn into a staging folder and moved beside the report only once
    // everything is written: an interrupted run (Ctrl-C) leaves the previous report and its
    // figures as they were, and removes the staging folder.
    let staging = Staging::create(out)?;
    staging.remove_on_interrupt(format!(
        "interrupted: nothing written; `{}` holds the previous report, if any",
        out.display()
    ));
    let mut progress = crate::progress::Steps::new(list.len(), "reproducing");
    let mut sections = Vec::new();
    for experiment in &list {
        progress.start(experiment.id);
        let started = Instant::now();
        let mut result = match (experiment.run)() {
            Ok(result) => result,
            Err(error) => ExperimentResult {
                checks: vec![
                    Check::holds(&format!("{}/runs", experiment.id), false)
                        .with_detail(error.to_string())
                        .chosen("the experiment must run to its end"),
                ],
                ..ExperimentResult::default()
            },
        };
        let seconds = started.elapsed().as_secs_f64();
        progress.finish_one(experiment.id, seconds);
        let mut figure_files = Vec::new();
        for figure in &result.figures {
            let file = format!("{}.svg", figure.name);
            match write_figure(&staging.path(&file), figure) {
                Ok(()) => figure_files.push((figure_title(&figure.title), file)),
                Err(error) => result.notes.push(format!("Figure not drawn: {error}")),
            }
        }
        sections.push(Section {
            id: experiment.id.to_string(),
            title: experiment.title.to_string(),
            seconds,
            result,
            figure_files,
        });
    }
    progress.finish();

    let checks: Vec<Value> = sections
        .iter()
        .flat_map(|s| {
            s.result.checks.iter().map(|c| {
                json!({
                    "name": c.name,
                    "expected": number(c.expected),
                    "measured": number(c.measured),
                    "tolerance": number(c.tolerance),
                    "pass": c.pass,
                    "comparison": c.comparison,
                    "detail": c.detail,
                    "experiment": s.id,
                    "source": c.source.kind.as_str(),
                    "source_detail": c.source.detail,
                })
            })
        })
        .collect();
    let total = checks.len();
    let failed: Vec<&Check> = sections
        .iter()
        .flat_map(|s| s.result.checks.iter())
        .filter(|c| !c.pass)
        .collect();
    let text = serde_json::to_string_pretty(&Value::Array(checks)).unwrap_or_else(|_| "[]".into());
    write_atomic(&staging.path("checks.json"), text.as_bytes())?;
    write_atomic(
        &staging.path("report.md"),
        report(&sections, total, failed.len()).as_bytes(),
    )?;
    // The previous report: its `report.md`, `checks.json` and figures.
    staging.publish(&|path| {
        path.extension().is_some_and(|e| e == "svg")
            || path
                .file_name()
                .is_some_and(|n| n == "report.md" || n == "checks.json")
    })?;
    crate::console::say(&format!(
        "{total} checks, {} failed; wrote {1}/report.md and {1}/checks.json",
        failed.len(),
        out.display()
    ));
    for c in &failed {
        crate::console::say(&format!(
            "FAILED {}: expected {} measured {} (tolerance {}, {}) {}",
            c.name,
            fmt_number(c.expected),
            fmt_number(c.measured),
            fmt_number(c.tolerance),
            c.comparison,
            c.detail
        ));
    }
    Ok(if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// A human title for a figure: a figure titled with a shipped scenario's name gets that
/// scenario's description (and keeps the name in brackets).
fn figure_title(title: &str) -> String {
    match scenario_description(title) {
        Some(description) => format!("{description} ({title})"),
        None => title.to_string(),
    }
}

/// Where the expected values of every experiment come from, in the source tree.
const CHECKS_DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/checks.md");

/// `docs/checks.md` as a Markdown link to the source tree this binary was built from, or as
/// plain text when that tree is not on this machine.
fn checks_doc_link() -> String {
    match Path::new(CHECKS_DOC).canonicalize() {
        Ok(path) => format!("[docs/checks.md]({})", path.display()),
        Err(_) => "`docs/checks.md` in the strata source tree".to_string(),
    }
}

/// The expected value in the column of its source: published, derived, chosen here (the
/// other two cells empty).
fn value_columns(c: &Check) -> [String; 3] {
    let value = fmt_number(c.expected);
    match c.source.kind {
        SourceKind::Published => [value, String::new(), String::new()],
        SourceKind::Derived => [String::new(), value, String::new()],
        SourceKind::Chosen | SourceKind::Unstated => [String::new(), String::new(), value],
    }
}

fn report(sections: &[Section], total: usize, failed: usize) -> String {
    let mut md = String::new();
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let _ = writeln!(md, "# strata reproduction report\n");
    let _ = writeln!(
        md,
        "strata {}, {} checks, **{} failed**. Machine: {} logical cores, {} {}. Computation times in the figures are wall-clock times of this run.\n",
        env!("CARGO_PKG_VERSION"),
        total,
        failed,
        cores,
        std::env::consts::OS,
        std::env::consts::ARCH
    );
    let _ = writeln!(
        md,
        "Comparisons: `abs` |measured − expected| ≤ tolerance; `rel` |measured − expected| ≤ tolerance·|expected|; `at_most` measured ≤ expected; `at_least` measured ≥ expected; `holds` a condition (1 = true).\n"
    );
    let _ = writeln!(
        md,
        "Every expected value (or limit) sits in the column of its source: *published* (printed in one of the works, SPEC A or B), *derived* (computed from published equations or parameters), *chosen here* (a threshold of this project, with its reason). A tolerance is always chosen here. The source column says where each number comes from; {} lists them per experiment.\n",
        checks_doc_link()
    );
    let _ = writeln!(md, "{INTRODUCTION}");
    for s in sections {
        let bad = s.result.checks.iter().filter(|c| !c.pass).count();
        let _ = writeln!(md, "## {} (`{}`)\n", s.title, s.id);
        if let Some(g) = guide(&s.id) {
            let _ = writeln!(
                md,
                "{}\n\nPlant: {}. Controller: {}.\n",
                g.description, g.plant, g.controller
            );
        }
        let _ = writeln!(
            md,
            "{} checks, {} failed, {:.2} s.\n",
            s.result.checks.len(),
            bad,
            s.seconds
        );
        let _ = writeln!(
            md,
            "| check | published value | derived value | chosen here | measured | tolerance | comparison | pass | source | detail |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
        for c in &s.result.checks {
            let [published, derived, chosen] = value_columns(c);
            let _ = writeln!(
                md,
                "| {} | {published} | {derived} | {chosen} | {} | {} | {} | {} | {}: {} | {} |",
                c.name,
                fmt_number(c.measured),
                fmt_number(c.tolerance),
                c.comparison,
                if c.pass { "yes" } else { "**NO**" },
                c.source.kind.as_str(),
                c.source.detail.replace('|', "\\|"),
                c.detail.replace('|', "\\|")
            );
        }
        md.push('\n');
        for note in &s.result.notes {
            let _ = writeln!(md, "- {note}");
        }
        if !s.result.notes.is_empty() {
            md.push('\n');
        }
        for (title, file) in &s.figure_files {
            let _ = writeln!(md, "![{title}]({file})\n");
        }
    }
    md
}
