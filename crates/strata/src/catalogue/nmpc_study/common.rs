//! What the NMPC experiments share: the study's closed-loop cost, the count of steps that did
//! not end solved, and the first-move tolerance of two solvers of one problem.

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
