//! `sweep.csv`, `sweep.json` and `sweep.svg` of a campaign: one row per run, and every run of
//! each referenced output overlaid with its reference and tolerance band (failing runs red).

use plotters::prelude::*;
use serde_json::{Value, json};

use super::SweepRun;
use crate::io::OutputError;
use crate::io::{Entry, LEGEND_WIDTH, draw_legend, panel_chart, plot_range, unplottable};

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn cell(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn statuses(run: &SweepRun) -> String {
    run.statuses
        .iter()
        .map(|(n, c)| format!("{n}:{c}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The header of `sweep.csv` for runs shaped like `first` (same outputs and segments) with
/// the swept `labels`.
pub fn sweep_csv_header(labels: &[String], first: &SweepRun) -> String {
    let mut columns: Vec<String> = vec!["index".into()];
    columns.extend(labels.iter().map(|l| cell(l)));
    columns.push("passed".into());
    for (name, _) in &first.iae {
        columns.push(format!("iae.{name}"));
        columns.push(format!("worst_offset.{name}"));
    }
    for o in &first.offsets {
        columns.push(format!("offset.{}.before_{:.0}s", o.output, o.end));
    }
    columns.extend(
        [
            "violations",
            "statuses",
            "step_median_us",
            "step_max_us",
            "error",
        ]
        .map(String::from),
    );
    columns.join(",") + "\n"
}

/// One line of `sweep.csv`.
pub fn sweep_csv_row(run: &SweepRun) -> String {
    let mut cells: Vec<String> = vec![run.index.to_string()];
    cells.extend(run.values.iter().map(|(_, v)| cell(v)));
    cells.push(run.passed.to_string());
    for (name, iae) in &run.iae {
        cells.push(iae.to_string());
        cells.push(run.worst_offset(name).to_string());
    }
    cells.extend(run.offsets.iter().map(|o| o.offset.to_string()));
    cells.push(run.violations.to_string());
    cells.push(cell(&statuses(run)));
    cells.push(run.step_time_us.0.to_string());
    cells.push(run.step_time_us.1.to_string());
    cells.push(cell(run.error.as_deref().unwrap_or("")));
    cells.join(",") + "\n"
}

/// `sweep.csv`: the header and one row per run.
pub fn sweep_csv(labels: &[String], runs: &[SweepRun]) -> String {
    let Some(first) = runs.first() else {
        return String::new();
    };
    let mut text = sweep_csv_header(labels, first);
    for run in runs {
        text.push_str(&sweep_csv_row(run));
    }
    text
}

/// `sweep.json`: the scenario, the number passed and one object per run.
pub fn sweep_json(scenario: &str, runs: &[SweepRun]) -> String {
    let rows: Vec<Value> = runs
        .iter()
        .map(|run| {
            json!({
                "index": run.index,
                "values": run.values.iter().map(|(k, v)| json!({"key": k, "value": v})).collect::<Vec<_>>(),
                "passed": run.passed,
                "iae": run.iae.iter().map(|(n, v)| json!({"output": n, "value": finite(*v)})).collect::<Vec<_>>(),
                "offsets": run.offsets.iter().map(|o| json!({
                    "output": o.output, "before": o.end, "offset": finite(o.offset),
                    "tolerance": finite(o.tolerance)
                })).collect::<Vec<_>>(),
                "violations": run.violations,
                "statuses": run.statuses.iter().map(|(n, c)| json!({"status": n, "steps": c})).collect::<Vec<_>>(),
                "step_median_us": finite(run.step_time_us.0),
                "step_max_us": finite(run.step_time_us.1),
                "error": run.error,
            })
        })
        .collect();
    let passed = runs.iter().filter(|r| r.passed).count();
    let document = json!({
        "scenario": scenario,
        "runs": runs.len(),
        "passed": passed,
        "results": rows,
    });
    serde_json::to_string_pretty(&document).unwrap_or_default() + "\n"
}

const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 260;
const TITLE_HEIGHT: u32 = 40;

/// `sweep.svg`: per referenced output, every run overlaid (passing blue, failing red), the
/// reference black dotted and the tolerance band grey dashed.
pub fn sweep_svg(title: &str, runs: &[SweepRun]) -> Result<String, OutputError> {
    render(title, runs).map_err(OutputError::Plot)
}

fn render(title: &str, runs: &[SweepRun]) -> Result<String, String> {
    let Some(first) = runs.first() else {
        return Err("no runs to draw".into());
    };
    let outputs: Vec<String> = first.iae.iter().map(|(n, _)| n.clone()).collect();
    let panels = outputs.len().max(1) as u32;
    let mut text = String::new();
    {
        let root =
            SVGBackend::with_string(&mut text, (WIDTH, TITLE_HEIGHT + panels * PANEL_HEIGHT))
                .into_drawing_area();
        let err = |e: DrawingAreaErrorKind<std::io::Error>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(TITLE_HEIGHT);
        let passed = runs.iter().filter(|r| r.passed).count();
        top.titled(
            &format!("{title}: {passed} of {} runs pass", runs.len()),
            ("sans-serif", 20),
        )
        .map_err(err)?;
        for (area, name) in body.split_evenly((panels as usize, 1)).iter().zip(&outputs) {
            let t = &first.trajectory;
            let Some(i) = t.info.output_index(name) else {
                continue;
            };
            let state = t.info.state_index(name);
            let value = |s: &crate::sim::StepRecord| state.map_or(s.outputs[i], |j| s.state[j]);
            let tolerance = first
                .offsets
                .iter()
                .find(|o| &o.output == name)
                .map_or(f64::NAN, |o| o.tolerance);
            let band = if tolerance.is_finite() {
                tolerance
            } else {
                0.0
            };
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let mut t_end: f64 = 0.0;
            for run in runs {
                for s in &run.trajectory.steps {
                    for v in [value(s), s.reference[i] - band, s.reference[i] + band] {
                        if v.is_finite() {
                            lo = lo.min(v);
                            hi = hi.max(v);
                        }
                    }
                }
                t_end = t_end.max(run.trajectory.len() as f64 * run.trajectory.sample_time);
            }
            let (width, _) = area.dim_in_pixel();
            let (plot_area, legend_area) =
                area.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
            let Some((lo, hi)) = plot_range(lo, hi) else {
                unplottable(&plot_area, name)?;
                continue;
            };
            let t_end = t_end.max(1.0);
            let unit = &t.info.outputs[i].unit;
            let mut chart = panel_chart(&plot_area, t_end, (lo, hi), &format!("{name} [{unit}]"))?;
            let failing = runs.iter().filter(|r| !r.passed).count();
            let mut entries = vec![Entry {
                text: format!("{} passing", runs.len() - failing),
                colour: RGBColor(31, 119, 180),
                width: 1,
                dash: 0,
                gap: 0,
            }];
            if failing > 0 {
                entries.push(Entry {
                    text: format!("{failing} failing"),
                    colour: RGBColor(214, 39, 40),
                    width: 1,
                    dash: 0,
                    gap: 0,
                });
            }
            entries.push(Entry {
                text: "reference".into(),
                colour: BLACK,
                width: 2,
                dash: 2,
                gap: 4,
            });
            if tolerance.is_finite() {
                entries.push(Entry {
                    text: format!("tolerance ±{tolerance}"),
                    colour: RGBColor(120, 120, 120),
                    width: 1,
                    dash: 8,
                    gap: 6,
                });
            }
            draw_legend(&legend_area, &entries)?;
            // Passing runs first, failing ones on top.
            for run in runs
                .iter()
                .filter(|r| r.passed)
                .chain(runs.iter().filter(|r| !r.passed))
            {
                let colour = if run.passed {
                    RGBColor(31, 119, 180).mix(0.35)
                } else {
                    RGBColor(214, 39, 40).mix(0.8)
                };
                chart
                    .draw_series(LineSeries::new(
                        run.trajectory.steps.iter().map(|s| (s.time, value(s))),
                        colour.stroke_width(1),
                    ))
                    .map_err(err)?;
            }
            let reference: Vec<(f64, f64)> =
                t.steps.iter().map(|s| (s.time, s.reference[i])).collect();
            chart
                .draw_series(DashedLineSeries::new(
                    reference.iter().copied(),
                    2,
                    4,
                    BLACK.stroke_width(2),
                ))
                .map_err(err)?;
            if tolerance.is_finite() {
                for sign in [-1.0, 1.0] {
                    chart
                        .draw_series(DashedLineSeries::new(
                            reference.iter().map(|(x, w)| (*x, w + sign * tolerance)),
                            8,
                            6,
                            RGBColor(120, 120, 120).stroke_width(1),
                        ))
                        .map_err(err)?;
                }
            }
        }
        root.present().map_err(err)?;
    }
    Ok(text)
}
