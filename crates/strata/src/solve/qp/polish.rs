//! Polishing of an interior-point solution: guess the active set from the slacks and duals,
//! solve the equality-constrained QP on it exactly (one dense KKT solve), and keep the result
//! when it is primal feasible with multipliers of the right signs. Interior-point iterates
//! stop at a duality gap of about 1e-10, which leaves errors of 1e-7 in the point; the
//! polished point is exact up to rounding when the active set was guessed right.

use nalgebra::{DMatrix, DVector};

use super::problem::{QpProblem, QpSettings, QpSolution};

/// Largest KKT system (variables plus active rows) that is polished (a dense LU of this size
/// costs about a millisecond).
pub(crate) const POLISH_LIMIT: usize = 300;

/// Replaces `solution.point` and `.multipliers` by the polished ones when they are accepted;
/// returns whether they were.
pub(crate) fn polish(
    problem: &QpProblem,
    settings: &QpSettings,
    solution: &mut QpSolution,
) -> bool {
    let n = problem.variables;
    // (row, bound) of each active side.
    let mut active: Vec<(usize, f64)> = Vec::new();
    for i in 0..problem.rows {
        let row = problem.row(i);
        let v: f64 = row.iter().zip(&solution.point).map(|(a, b)| a * b).sum();
        let y = solution.multipliers[i];
        let (lo, hi) = (problem.lower[i], problem.upper[i]);
        let scale = 1.0 + lo.abs().max(hi.abs());
        if lo.is_finite() && hi.is_finite() && hi - lo <= settings.feasibility_tolerance * scale {
            active.push((i, 0.5 * (lo + hi)));
        } else if hi.is_finite() && y > hi - v {
            active.push((i, hi));
        } else if lo.is_finite() && -y > v - lo {
            active.push((i, lo));
        }
    }
    let size = n + active.len();
    if size > POLISH_LIMIT {
        return false;
    }
    let mut kkt = DMatrix::<f64>::zeros(size, size);
    let mut rhs = DVector::<f64>::zeros(size);
    for i in 0..n {
        for j in 0..n {
            kkt[(i, j)] = problem.h(i, j);
        }
        rhs[i] = -problem.linear[i];
    }
    for (a, (row, bound)) in active.iter().enumerate() {
        for (j, m) in problem.row(*row).iter().enumerate() {
            kkt[(n + a, j)] = *m;
            kkt[(j, n + a)] = *m;
        }
        rhs[n + a] = *bound;
    }
    let Some(z) = kkt.lu().solve(&rhs) else {
        return false;
    };
    if z.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let point: Vec<f64> = z.iter().take(n).copied().collect();
    if problem.max_violation(&point) > settings.feasibility_tolerance {
        return false;
    }
    let mut multipliers = vec![0.0; problem.rows];
    for (a, (row, bound)) in active.iter().enumerate() {
        let y = z[n + a];
        let (lo, hi) = (problem.lower[*row], problem.upper[*row]);
        let equality =
            lo.is_finite() && hi.is_finite() && (hi - lo).abs() <= f64::EPSILON * (1.0 + hi.abs())
                || (bound.to_bits() != hi.to_bits() && bound.to_bits() != lo.to_bits());
        let tolerance = settings.feasibility_tolerance * (1.0 + y.abs());
        if !equality {
            let upper_side = bound.to_bits() == hi.to_bits();
            if (upper_side && y < -tolerance) || (!upper_side && y > tolerance) {
                return false;
            }
        }
        multipliers[*row] = y;
    }
    solution.point = point;
    solution.multipliers = multipliers;
    solution.objective = problem.objective(&solution.point);
    true
}
