//! `summary.json` of a run.

use std::collections::BTreeMap;

use serde_json::{Value, json};
use strata::sim::{Summary, Trajectory};

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// The summary document of a run.
pub fn summary_json(
    scenario: &str,
    description: &str,
    controller: &str,
    trajectory: &Trajectory,
    summary: &Summary,
    error: Option<String>,
) -> Value {
    let named = |pairs: &[(String, f64)]| -> BTreeMap<String, Value> {
        pairs.iter().map(|(n, v)| (n.clone(), finite(*v))).collect()
    };
    let mut statuses: BTreeMap<&str, usize> = BTreeMap::new();
    let mut iterations: Vec<f64> = Vec::new();
    for s in &trajectory.steps {
        *statuses.entry(s.status.as_str()).or_default() += 1;
        iterations.push(s.iterations as f64);
    }
    let iter_stats = strata::sim::TimingStats::of(&iterations);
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
        "compute_time_us": {
            "median": finite(summary.compute_time_us.median),
            "p95": finite(summary.compute_time_us.p95),
            "max": finite(summary.compute_time_us.max),
        },
        "iterations": {
            "median": finite(iter_stats.median),
            "max": finite(iter_stats.max),
        },
        "violations": summary.violations.iter().map(|v| (v.bound.clone(), v.count)).collect::<BTreeMap<_, _>>(),
        "total_violations": summary.total_violations(),
        "status_counts": statuses,
    })
}
