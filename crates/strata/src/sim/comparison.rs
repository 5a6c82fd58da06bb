//! Closed-loop measures for comparing runs of one plant: the study's cost with one set of
//! weights for every run, integral absolute errors, violations, statuses and step times.

use super::{Summary, TimingStats, Trajectory, percentile};
use crate::control::ControlStatus;
use crate::problem::{Bounds, Objective, Tracking};

/// The measures of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunComparison {
    /// `Σ_k Σ_i γ_i (w_i(k+1) − y_i(k+1))² + Σ_k Σ_i λ_i Δu_i(k)²` with the weights given to
    /// [`RunComparison::of`] (outputs without a reference are left out).
    pub cost: f64,
    /// `Σ_k |w_i − y_i(k)|·Ts` per output (NaN for an output that never has a reference).
    pub iae: Vec<f64>,
    /// Samples outside any bound.
    pub violations: usize,
    /// Steps per status, by name.
    pub statuses: Vec<(&'static str, usize)>,
    /// Controller time per step, µs: median, 95th percentile (nearest rank, as in
    /// [`TimingStats`]), largest.
    pub step_time_us: (f64, f64, f64),
    /// The feedback phase per step, µs: median, 95th percentile and maximum (the whole step
    /// when the controller prepares nothing).
    pub feedback_time_us: (f64, f64, f64),
    /// Whether the controller prepared its samples (a real-time iteration).
    pub prepared: bool,
    /// Controller iterations per step: median (nearest rank), largest.
    pub iterations: (usize, usize),
    /// `Σ_k |Δu_i(k)|` per input, from `u(−1)` (as [`Summary::input_total_variation`]).
    pub input_total_variation: Vec<f64>,
    /// Per priority level, highest first, the fraction of the samples with an account at
    /// which it was met (as [`Summary::levels`]; empty without levels).
    pub levels_met: Vec<f64>,
}

/// The weights `γ`, `λ` of a problem's tracking objective (γ = 1, λ = 0 for any other), for
/// `outputs` outputs and `inputs` inputs.
pub fn comparison_weights(
    objective: Option<&Objective>,
    outputs: usize,
    inputs: usize,
) -> (Vec<f64>, Vec<f64>) {
    let default = Tracking::default();
    let tracking = match objective {
        Some(Objective::Tracking(t)) => t,
        _ => &default,
    };
    (
        (0..outputs).map(|i| tracking.output_weight(i)).collect(),
        (0..inputs).map(|i| tracking.move_weight(i)).collect(),
    )
}

impl RunComparison {
    /// The measures of `t` with the output weights `gamma` and move weights `lambda`.
    pub fn of(t: &Trajectory, bounds: &Bounds, gamma: &[f64], lambda: &[f64]) -> Self {
        let mut cost = 0.0;
        let mut previous = t.initial_input.clone();
        let outputs = t.info.output_dim();
        let mut iae = vec![0.0; outputs];
        let mut referenced = vec![false; outputs];
        let mut total_variation = vec![0.0; t.initial_input.len()];
        for (k, s) in t.steps.iter().enumerate() {
            for i in 0..outputs {
                let w = s.reference[i];
                if w.is_finite() {
                    referenced[i] = true;
                    iae[i] += (w - s.outputs[i]).abs() * t.sample_time;
                }
            }
            if let Some(next) = t.steps.get(k + 1) {
                for i in 0..outputs {
                    let w = s.reference[i];
                    if w.is_finite() {
                        let e = w - next.outputs[i];
                        cost += gamma.get(i).copied().unwrap_or(1.0) * e * e;
                    }
                }
            }
            for (l, (u, before)) in s.input.iter().zip(&previous).enumerate() {
                let du = u - before;
                cost += lambda.get(l).copied().unwrap_or(0.0) * du * du;
                total_variation[l] += du.abs();
            }
            previous.clone_from(&s.input);
        }
        for (v, r) in iae.iter_mut().zip(&referenced) {
            if !r {
                *v = f64::NAN;
            }
        }
        let mut statuses: Vec<(&'static str, usize)> = Vec::new();
        for s in &t.steps {
            let name = s.status.as_str();
            match statuses.iter_mut().find(|(n, _)| *n == name) {
                Some(entry) => entry.1 += 1,
                None => statuses.push((name, 1)),
            }
        }
        let times: Vec<f64> = t.steps.iter().map(|s| s.compute_time_us).collect();
        let times = TimingStats::of(&times);
        let feedback: Vec<f64> = t.steps.iter().map(|s| s.feedback_time_us()).collect();
        let feedback = TimingStats::of(&feedback);
        let mut iterations: Vec<usize> = t.steps.iter().map(|s| s.iterations).collect();
        iterations.sort_unstable();
        let summary = Summary::of(t, bounds);
        Self {
            cost,
            iae,
            violations: summary.total_violations(),
            statuses,
            step_time_us: (times.median, times.p95, times.max),
            feedback_time_us: (feedback.median, feedback.p95, feedback.max),
            prepared: t.steps.iter().any(|s| s.preparation_time_us.is_finite()),
            iterations: (
                percentile(&iterations, 0.5).unwrap_or(0),
                iterations.last().copied().unwrap_or(0),
            ),
            input_total_variation: total_variation,
            levels_met: summary
                .levels
                .iter()
                .map(|a| a.met as f64 / a.samples as f64)
                .collect(),
        }
    }

    /// Steps that did not end `solved` or `open`.
    pub fn unsolved(&self) -> usize {
        self.statuses
            .iter()
            .filter(|(n, _)| {
                *n != ControlStatus::Solved.as_str() && *n != ControlStatus::Open.as_str()
            })
            .map(|(_, c)| c)
            .sum()
    }
}
