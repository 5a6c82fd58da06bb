//! What the NMPC experiments share: the study's closed-loop cost, the count of steps that did
//! not end solved, and the first-move tolerance of two solvers of one problem.

use crate::catalogue::Check;
use crate::catalogue::scenario_runs::{diagnostic, median_time};
use crate::control::ControlStatus;
use crate::sim::Trajectory;

/// First moves of NMPC and converged exact-LTV EPSAC within 1e-4 of the input range.
pub(super) const FIRST_MOVE_TOLERANCE: f64 = 1e-4;
/// The study's closed-loop cost `Σ_k Σ_i γ_i (w_i − y_i(k+1))² + Σ_k Σ_i λ_i Δu_i(k)²` of a
/// trajectory, with unit γ on the outputs that have a reference and the given λ.
pub(crate) fn closed_loop_cost(t: &Trajectory, move_weights: &[f64]) -> f64 {
    let mut cost = 0.0;
    let mut previous = t.initial_input.clone();
    for (k, s) in t.steps.iter().enumerate() {
        if let Some(next) = t.steps.get(k + 1) {
            for (y, w) in next.outputs.iter().zip(&s.reference) {
                if w.is_finite() {
                    cost += (w - y) * (w - y);
                }
            }
        }
        for ((u, before), lambda) in s.input.iter().zip(&previous).zip(move_weights) {
            cost += lambda * (u - before) * (u - before);
        }
        previous.clone_from(&s.input);
    }
    cost
}

pub(super) fn unsolved(t: &Trajectory) -> usize {
    t.steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .count()
}

/// The predicted cost below which a step may end at the SQP's iteration cap: there the optima
/// of λ = 0 with two inputs for one output form a flat manifold.
pub(super) const FLAT_OPTIMUM: f64 = 1e-8;

/// The check that every NMPC step of `t` that did not end `solved` sits on the (flat)
/// optimum: the largest predicted cost (`objective`) over those steps is at most
/// [`FLAT_OPTIMUM`]. It measures 0 when every step ended `solved` (no step to explain) and NaN
/// when such a step records no objective.
pub(super) fn unsolved_only_at_the_optimum(name: &str, t: &Trajectory) -> Check {
    let objective_at_cap = t
        .steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .map(|s| diagnostic(s, "objective"))
        .fold(0.0f64, |m, v| if v.is_nan() { f64::NAN } else { m.max(v) });
    let start = t
        .steps
        .first()
        .map_or(f64::NAN, |s| diagnostic(s, "objective"));
    let statuses: Vec<String> = t
        .steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .map(|s| {
            format!(
                "{:.0} s {} after {} iterations",
                s.time,
                s.status.as_str(),
                s.iterations
            )
        })
        .collect();
    Check::at_most(
        &format!("{name}/nmpc-unsolved-only-at-the-optimum"),
        FLAT_OPTIMUM,
        objective_at_cap,
    )
    .with_detail(format!(
        "largest predicted cost of the {} of {} NMPC steps that did not end `solved` (cap 50 SQP iterations; 0 when all did){}, against {start:.3e} at the first step; median step {:.0} µs",
        unsolved(t),
        t.len(),
        if statuses.is_empty() {
            String::new()
        } else {
            format!(": {}", statuses.join(", "))
        },
        median_time(t)
    ))
    .chosen("a step may end at the iteration cap only on the (flat) optimum: predicted cost ≤ 1e-8")
}
