//! `summary.json` of a run.

use std::collections::BTreeMap;

use serde_json::{Value, json};

use crate::sim::{Summary, Trajectory};

/// What the summary of a run is made of.
#[derive(Debug, Clone, Copy)]
pub struct RunSummary<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Scenario description.
    pub description: &'a str,
    /// Controller name.
    pub controller: &'a str,
    /// The recorded run.
    pub trajectory: &'a Trajectory,
    /// Its metrics.
    pub summary: &'a Summary,
    /// Why the run stopped early, if it did.
    pub error: Option<&'a str>,
}

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn document(run: &RunSummary<'_>) -> Value {
    let RunSummary {
        scenario,
        description,
        controller,
        trajectory,
        summary,
        error,
    } = *run;
    let named = |pairs: &[(String, f64)]| -> BTreeMap<String, Value> {
        pairs.iter().map(|(n, v)| (n.clone(), finite(*v))).collect()
    };
    let (iter_stats, unsolved) = (&summary.iterations, &summary.unsolved);
    json!({
        "scenario": scenario,
        "description": description,
        "plant": trajectory.info.name,
        "controller": controller,
        "sample_time_s": trajectory.sample_time,
        "steps": summary.steps,
        "completed": error.is_none(),
        "error": error,
        "final_outputs": named(&summary.final_outputs),
        "final_inputs": named(&summary.final_inputs),
        "input_total_variation": named(&summary.input_total_variation),
        "compute_time_us": {
            "median": finite(summary.compute_time_us.median),
            "p95": finite(summary.compute_time_us.p95),
            "max": finite(summary.compute_time_us.max),
        },
        "feedback_time_us": {
            "median": finite(summary.feedback_time_us.median),
            "p95": finite(summary.feedback_time_us.p95),
            "max": finite(summary.feedback_time_us.max),
        },
        "preparation_time_us": summary.preparation_time_us.map(|t| json!({
            "median": finite(t.median),
            "p95": finite(t.p95),
            "max": finite(t.max),
        })),
        "iterations": {
            "median": finite(iter_stats.median),
            "max": finite(iter_stats.max),
        },
        "violations": summary.violations.iter().map(|v| (v.bound.clone(), v.count)).collect::<BTreeMap<_, _>>(),
        "max_violation": summary.violations.iter().map(|v| (v.bound.clone(), finite(v.max_violation))).collect::<BTreeMap<_, _>>(),
        "total_violations": summary.total_violations(),
        "status_counts": summary.status_counts,
        "unsolved_steps": unsolved.total(),
        "first_unsolved_step": unsolved.first,
        "levels": summary.levels.iter().map(|a| json!({
            "level": a.level,
            "samples": a.samples,
            "met": a.met,
            "met_fraction": finite(a.met as f64 / a.samples as f64),
            "gave_way": a.gave_way,
            "worst_violation": finite(a.worst_violation),
            "worst_time_s": finite(a.worst_time),
        })).collect::<Vec<_>>(),
    })
}

/// The summary document of a run as pretty-printed JSON: scenario, plant, controller, steps,
/// final outputs and inputs, computation time and iteration statistics, violation counts and
/// the largest distance beyond each bound (`max_violation`), status counts, `completed` and `error`, and the steps that did not end solved or open
/// (`unsolved_steps`, `first_unsolved_step`), and per priority level of an exact controller
/// (`levels`: samples with an account, samples met and their fraction, samples where it gave
/// way to a higher level, the worst violation and its time; empty without levels).
pub fn summary_json(run: &RunSummary<'_>) -> String {
    serde_json::to_string_pretty(&document(run)).unwrap_or_else(|_| "{}".into())
}

/// Writes [`summary_json`] to `writer`.
pub fn write_summary_json<W: std::io::Write>(
    writer: &mut W,
    run: &RunSummary<'_>,
) -> std::io::Result<()> {
    writer.write_all(summary_json(run).as_bytes())
}
