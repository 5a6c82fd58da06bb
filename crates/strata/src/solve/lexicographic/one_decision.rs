//! The exact minimiser of one level over a single decision — the stair-like plan of one input
//! (SPEC A.5, eq. (9)), the GA's own decision space — without a QP. Written here because no QP
//! backend has a one-variable path, and the level's QP carries one slack per goal sample
//! (21 variables and some 60 rows for a goal over p = 20) for what is a line search on a
//! piecewise linear function.
//!
//! The objective is the one the level's QP minimises (`LexicographicSolver::assemble`) with
//! its slacks eliminated, so that the two paths have the one minimiser:
//!
//! ```text
//! F(x) = Σ (ω + μ)·r(x)² + Σ ω·(v(x) − b)² + μ·x²
//! ```
//!
//! over the level's banded squared terms (`r` the hinge residual of `v = v̄ + g·x`) and its
//! exact setpoints. `F` is convex and continuously differentiable; `F'/2 = Σ w·r(x)·g + μ·x`
//! is continuous, piecewise linear between the band edges `(low − v̄)/g`, `(high − v̄)/g`, and
//! strictly increasing (μ > 0). Its root clipped to the interval that the hard rows, the
//! critical terms and the higher levels' fixed bands leave is the level's minimiser: found by
//! bisection over the sorted edges, then exactly on the linear piece between two of them.

use super::{FEASIBILITY, LexicographicProblem, is_equality};
use crate::problem::ResidualOrder;

/// Whether `problem` is one the exact path solves: one decision and squared terms only (the
/// linear terms of extremum goals are fixed through their total, a constraint that is not an
/// interval of `v`).
pub(super) fn applies(problem: &LexicographicProblem) -> bool {
    problem.decisions == 1
        && problem
            .terms
            .iter()
            .all(|t| t.order == ResidualOrder::Squared)
}

/// `[lo, hi]` narrowed to `constant + slope·x ∈ [low, high]`; `false` when a constant row
/// lies outside its band, or a number is not a number (the QP reports that).
#[inline]
fn clip(interval: &mut (f64, f64), constant: f64, slope: f64, low: f64, high: f64) -> bool {
    if !(constant.is_finite() && slope.is_finite()) || low.is_nan() || high.is_nan() {
        return false;
    }
    if slope == 0.0 {
        return constant >= low - FEASIBILITY && constant <= high + FEASIBILITY;
    }
    let (a, b) = ((low - constant) / slope, (high - constant) / slope);
    let (a, b) = if slope > 0.0 { (a, b) } else { (b, a) };
    interval.0 = interval.0.max(a);
    interval.1 = interval.1.min(b);
    true
}

/// The interval of the decision that the hard rows and the critical terms in their bands
/// leave; `None` when empty.
pub(super) fn hard_interval(problem: &LexicographicProblem) -> Option<(f64, f64)> {
    let mut interval = (f64::NEG_INFINITY, f64::INFINITY);
    for r in 0..problem.hard_lower.len() {
        let (low, high) = (problem.hard_lower[r], problem.hard_upper[r]);
        if !clip(&mut interval, 0.0, problem.hard[r], low, high) {
            return None;
        }
    }
    for (t, term) in problem.terms.iter().enumerate() {
        if term.critical
            && !clip(
                &mut interval,
                term.constant,
                problem.gradients[t],
                term.low,
                term.high,
            )
        {
            return None;
        }
    }
    (interval.0 <= interval.1).then_some(interval)
}

/// `interval` narrowed by the squared terms of the fixed `level`, each in its band widened by
/// `fixed`; `None` when empty.
pub(super) fn narrow(
    problem: &LexicographicProblem,
    fixed: &[f64],
    level: usize,
    mut interval: (f64, f64),
) -> Option<(f64, f64)> {
    for &t in &problem.by_level[level] {
        let term = &problem.terms[t];
        if !term.critical
            && !clip(
                &mut interval,
                term.constant,
                problem.gradients[t],
                term.low - fixed[t],
                term.high + fixed[t],
            )
        {
            return None;
        }
    }
    (interval.0 <= interval.1).then_some(interval)
}

/// One term of the level being minimised: `v = constant + gradient·x` in `[low, high]` with
/// the weight of its squared residual.
#[derive(Debug, Clone, Copy)]
struct LineTerm {
    constant: f64,
    gradient: f64,
    low: f64,
    high: f64,
    weight: f64,
}

impl LineTerm {
    /// `w·r(x)·g`, this term's part of `F'(x)/2`.
    #[inline]
    fn derivative(&self, x: f64) -> f64 {
        let v = self.constant + self.gradient * x;
        let r = (v - self.high).max(0.0) + (v - self.low).min(0.0);
        self.weight * r * self.gradient
    }
}

/// The buffers of the one-decision path: the level's terms and their band edges.
#[derive(Debug, Clone, Default)]
pub(super) struct LineBuffers {
    terms: Vec<LineTerm>,
    edges: Vec<f64>,
}

/// The minimiser of level `level`'s objective (with the diagonal `mu`) over `[lo, hi]`.
/// `None` when the arithmetic gives no finite answer (an unbounded direction, a non-finite
/// derivative): the QP decides then.
pub(super) fn minimise(
    problem: &LexicographicProblem,
    level: usize,
    mu: f64,
    (lo, hi): (f64, f64),
    buffers: &mut LineBuffers,
) -> Option<f64> {
    let LineBuffers { terms, edges } = buffers;
    terms.clear();
    edges.clear();
    for &t in &problem.by_level[level] {
        let term = &problem.terms[t];
        if term.critical {
            continue;
        }
        let g = problem.gradients[t];
        if !(term.constant.is_finite() && g.is_finite()) {
            return None;
        }
        let weight = if is_equality(term) {
            term.weight
        } else {
            term.weight + mu
        };
        terms.push(LineTerm {
            constant: term.constant,
            gradient: g,
            low: term.low,
            high: term.high,
            weight,
        });
        if g != 0.0 {
            for edge in [term.low, term.high] {
                let x = (edge - term.constant) / g;
                if x.is_finite() && x > lo && x < hi {
                    edges.push(x);
                }
            }
        }
    }
    let terms = &*terms;
    let derivative =
        |x: f64| -> f64 { terms.iter().map(|t| t.derivative(x)).sum::<f64>() + mu * x };
    if lo.is_finite() && derivative(lo) >= 0.0 {
        return Some(lo);
    }
    if hi.is_finite() && derivative(hi) <= 0.0 {
        return Some(hi);
    }
    edges.sort_unstable_by(f64::total_cmp);
    // The first edge at which F' ≥ 0 (F' is increasing); the root lies on the linear piece
    // before it.
    let i = edges.partition_point(|x| derivative(*x) < 0.0);
    let left = i
        .checked_sub(1)
        .map(|j| edges[j])
        .or(lo.is_finite().then_some(lo));
    let right = edges.get(i).copied().or(hi.is_finite().then_some(hi));
    // On an unbounded side the piece is linear to infinity: its slope from a unit step.
    let (a, b) = match (left, right) {
        (Some(a), Some(b)) => (a, b),
        (Some(a), None) => (a, a + 1.0),
        (None, Some(b)) => (b - 1.0, b),
        (None, None) => (0.0, 1.0),
    };
    let (da, db) = (derivative(a), derivative(b));
    let slope = db - da;
    if !(slope > 0.0 && da.is_finite() && db.is_finite()) {
        return None;
    }
    let x = a - da * (b - a) / slope;
    let x = match (left, right) {
        (Some(a), Some(b)) => x.clamp(a, b),
        (Some(a), None) => x.max(a),
        (None, Some(b)) => x.min(b),
        (None, None) => x,
    };
    x.is_finite().then_some(x)
}
