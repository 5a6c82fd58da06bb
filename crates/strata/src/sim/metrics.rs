//! Summary numbers of a trajectory: final values, controller timing, bound violations.

use super::Trajectory;
use crate::problem::{Bounds, Interval};

/// Relative slack when counting bound violations (rounding of a solver that lands exactly on a
/// bound must not count): `|bound|·1e-9`, at least 1e-9.
const VIOLATION_SLACK: f64 = 1e-9;

/// Median, 95th percentile and maximum of the controller's computation time per step, µs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingStats {
    /// Median.
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

/// Number of samples at which one bound was violated.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Bound name, `u.NAME`, `du.NAME` or `y.NAME`, then `.low` or `.high`.
    pub bound: String,
    /// Samples violating it.
    pub count: usize,
}

/// Summary of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Number of recorded samples.
    pub steps: usize,
    /// Last measured outputs by name.
    pub final_outputs: Vec<(String, f64)>,
    /// Last applied inputs by name.
    pub final_inputs: Vec<(String, f64)>,
    /// Controller time per step.
    pub compute_time_us: TimingStats,
    /// Violation counts for every finite bound (zero counts included).
    pub violations: Vec<Violation>,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

impl TimingStats {
    /// Statistics of a sample of times.
    pub fn of(values: &[f64]) -> Self {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        Self {
            median: percentile(&sorted, 0.5),
            p95: percentile(&sorted, 0.95),
            max: sorted.last().copied().unwrap_or(f64::NAN),
        }
    }
}

fn count(
    out: &mut Vec<Violation>,
    prefix: &str,
    name: &str,
    interval: &Interval,
    values: impl Iterator<Item = f64> + Clone,
) {
    let slack = |b: f64| VIOLATION_SLACK * b.abs().max(1.0);
    if interval.low.is_finite() {
        out.push(Violation {
            bound: format!("{prefix}.{name}.low"),
            count: values
                .clone()
                .filter(|&v| v < interval.low - slack(interval.low))
                .count(),
        });
    }
    if interval.high.is_finite() {
        out.push(Violation {
            bound: format!("{prefix}.{name}.high"),
            count: values
                .filter(|&v| v > interval.high + slack(interval.high))
                .count(),
        });
    }
}

impl Summary {
    /// Summarises `trajectory` against `bounds`.
    pub fn of(trajectory: &Trajectory, bounds: &Bounds) -> Self {
        let info = &trajectory.info;
        let last = trajectory.steps.last();
        let named = |signals: &[crate::model::Signal], values: Option<&Vec<f64>>| {
            signals
                .iter()
                .enumerate()
                .map(|(i, s)| (s.name.clone(), values.map_or(f64::NAN, |v| v[i])))
                .collect()
        };
        let mut violations = Vec::new();
        for (i, s) in info.inputs.iter().enumerate() {
            let u = trajectory.steps.iter().map(move |r| r.input[i]);
            count(&mut violations, "u", &s.name, &bounds.input[i], u);
        }
        for (i, s) in info.inputs.iter().enumerate() {
            let previous = std::iter::once(trajectory.initial_input[i])
                .chain(trajectory.steps.iter().map(move |r| r.input[i]));
            let du = previous
                .zip(trajectory.steps.iter().map(move |r| r.input[i]))
                .map(|(a, b)| b - a);
            count(&mut violations, "du", &s.name, &bounds.input_rate[i], du);
        }
        for (i, s) in info.outputs.iter().enumerate() {
            let y = trajectory.steps.iter().map(move |r| r.outputs[i]);
            count(&mut violations, "y", &s.name, &bounds.output[i], y);
        }
        let times: Vec<f64> = trajectory.steps.iter().map(|s| s.compute_time_us).collect();
        Self {
            steps: trajectory.len(),
            final_outputs: named(&info.outputs, last.map(|s| &s.outputs)),
            final_inputs: named(&info.inputs, last.map(|s| &s.input)),
            compute_time_us: TimingStats::of(&times),
            violations,
        }
    }

    /// Total number of violations over all bounds.
    pub fn total_violations(&self) -> usize {
        self.violations.iter().map(|v| v.count).sum()
    }
}
