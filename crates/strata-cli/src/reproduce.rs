//! `strata reproduce --out DIR`: every registered experiment, compared with the papers.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use serde_json::{Value, json};
use strata::catalogue::{Check, ExperimentResult, scenario_description, select_experiments};

use crate::error::CliError;
use crate::output::{Staging, write_atomic, write_figure};
use crate::report_intro::{INTRODUCTION, guide};

fn number(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// A number of the report: up to 7 significant digits, in exponent form when very large or
/// small (`1.7e308`); checks.json keeps every digit.
fn fmt_number(v: f64) -> String {
    strata::figure::compact_number(v, 7)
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
        report(&sections, total, failed.len(), out).as_bytes(),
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

/// The source tree this binary was built from.
const SOURCE_TREE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// `docs/checks.md` as a Markdown link relative to the report's folder `out` when the report
/// is written inside the source tree this binary was built from (the link then works on any
/// copy of the tree), else as plain text: a report never links to a path of the machine that
/// made it.
fn checks_doc_link(out: &Path) -> String {
    let plain = "`docs/checks.md` in the strata source tree".to_string();
    let (Ok(tree), Ok(out)) = (Path::new(SOURCE_TREE).canonicalize(), out.canonicalize()) else {
        return plain;
    };
    match out.strip_prefix(&tree) {
        Ok(inside) if tree.join("docs/checks.md").is_file() => {
            let up = "../".repeat(inside.components().count());
            format!("[docs/checks.md]({up}docs/checks.md)")
        }
        _ => plain,
    }
}

/// The expected value with its comparison in one cell: `0.8 ± 0.008` (abs), `0.8 ± 1 %` (rel),
/// `≤ 0` (at_most), `≥ 5` (at_least), `true` (holds).
fn expected_cell(c: &Check) -> String {
    let value = fmt_number(c.expected);
    match c.comparison {
        "abs" => format!("{value} ± {}", fmt_number(c.tolerance)),
        "rel" => format!("{value} ± {} %", fmt_number(100.0 * c.tolerance)),
        "at_most" => format!("≤ {value}"),
        "at_least" => format!("≥ {value}"),
        "holds" => "true".to_string(),
        other => format!("{value} ({other}, tolerance {})", fmt_number(c.tolerance)),
    }
}

/// The measured value; a condition as `true` or `false`.
fn measured_cell(c: &Check) -> String {
    if c.comparison == "holds" {
        // A condition is measured as 1 (true) or 0 (false).
        return if c.measured > 0.5 { "true" } else { "false" }.to_string();
    }
    fmt_number(c.measured)
}

/// Where the expected value comes from: its kind, then the reference (`published: SPEC B.5 …`),
/// without repeating the kind when the reference starts with it.
fn source_cell(c: &Check) -> String {
    let kind = c.source.kind.as_str();
    let detail = c.source.detail.trim();
    let text = if detail.is_empty() {
        kind.to_string()
    } else if detail
        .get(..kind.len())
        .is_some_and(|head| head.eq_ignore_ascii_case(kind))
        && detail[kind.len()..].starts_with(':')
    {
        format!("{kind}{}", &detail[kind.len()..])
    } else {
        format!("{kind}: {detail}")
    };
    text.replace('|', "\\|")
}

fn report(sections: &[Section], total: usize, failed: usize, out: &Path) -> String {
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
        "The *expected* column gives the value and how the measured one is compared with it: `x ± t` passes when |measured − x| ≤ t, `x ± t %` when |measured − x| ≤ t % of |x|, `≤ x` and `≥ x` are limits, `true` a condition that must hold.\n"
    );
    let _ = writeln!(
        md,
        "The *source* column says where the expected value (or limit) comes from: *published* (printed in one of the works, SPEC A or B), *derived* (computed from published equations or parameters), *fitted* (a published number a setting of this project was fitted to: the check confirms the fit, it tests no claim), *chosen* (a threshold of this project, with its reason). A tolerance is always chosen here. {} lists them per experiment.\n",
        checks_doc_link(out)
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
            "| check | expected | measured | pass | source | detail |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        for c in &s.result.checks {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} |",
                c.name,
                expected_cell(c),
                measured_cell(c),
                if c.pass { "yes" } else { "**NO**" },
                source_cell(c),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_is_one_compact_row_without_the_kind_twice() {
        let limit = Check::at_most("x/violations", 0.0, 0.0).chosen("chosen: hard bounds hold");
        assert_eq!(expected_cell(&limit), "≤ 0");
        assert_eq!(source_cell(&limit), "chosen: hard bounds hold");
        let near = Check::relative("x/final", 0.8, 0.801, 0.01).published("SPEC B.5");
        assert_eq!(expected_cell(&near), "0.8 ± 1 %");
        assert_eq!(source_cell(&near), "published: SPEC B.5");
        let holds = Check::holds("x/runs", false).chosen("it must run");
        assert_eq!(
            (expected_cell(&holds), measured_cell(&holds)),
            ("true".into(), "false".into())
        );
        assert_eq!(fmt_number(1.7e308), "1.7e308");
    }
}
