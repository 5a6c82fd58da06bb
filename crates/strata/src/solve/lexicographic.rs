//! The exact solver of prioritised goals: a lexicographic least-squares problem, solved level
//! by level as a sequence of convex QPs (the hierarchical-QP construction of Kanoun et al.
//! 2011 and Escande et al. 2014; goal programming with fixed optimal values as RTC-Tools).
//!
//! Each goal sample is a term `v = v̄ + ∇v·x` (the linearised signal, `x` the scaled
//! decisions) that should lie in a band `[low, high]`
//! ([`ResidualBand`](crate::problem::ResidualBand)); its residual is the hinge
//! `r = pos(v − high) + neg(v − low)`, and a level's objective is `J = Σ ω·r²` over its
//! squared terms plus `Σ ω·|r|` over its linear (extremum) terms, `ω` the in-level weight
//! `ω^γ` of the PSMGA's weighted objective (SPEC A.6).
//!
//! Level `k` is one QP in `x`, one slack `s ≥ |r|` per squared term of the level
//! (`v − s ≤ high`, `v + s ≥ low`, `s ≥ 0`) and one slack `t ≥ |r|` per linear term of the
//! levels `≤ k` (a squared term of the level with a zero-width band, an exact setpoint, enters
//! the objective directly as `ω·(v − b)²`, without a slack):
//!
//! ```text
//! min  Σ ω·s² + Σ ω·t + μ·(‖x‖² + ‖t‖²)
//! s.t. the hard rows (u, Δu), the critical terms' bands (hard),
//!      every squared term of a higher level in its band widened by |r*| + tolerance,
//!      Σ ω·t ≤ J_lin* (1 + relative) + absolute for every higher level with linear terms.
//! ```
//!
//! After level `k` its optimal residuals `r*` are fixed as constraints for the levels below.
//! A level's objective is strictly convex in its squared slacks, so their optimal values are
//! unique and `{x : |r_j(x)| ≤ |r*_j| ∀j}` is exactly that level's optimal set; the linear
//! part, whose optimal slacks need not be unique, is fixed through its total instead. Both are
//! relaxed by [`PriorityTolerance`]. The small `μ` keeps every QP strictly convex (the dense
//! active-set backend needs it) and, at the last level, picks the plan of smallest step.
//!
//! Every level after the first is feasible (the previous level's point satisfies its rows),
//! so a conflict between levels never fails a solve: the lower level gives way. Only the hard
//! rows with the critical terms can be infeasible, which is a status, never a relaxation.

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use serde::Deserialize;

use crate::error::ControlError;
use crate::problem::{ResidualBand, ResidualOrder};
use crate::solve::qp::{QpBackend, QpProblem, QpRescue, QpSolver, QpStatus};

mod one_decision;

/// How each level of a lexicographic solve is minimised (`level_solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LevelSolver {
    /// A plan of one decision (the stair-like plan of one input) whose goals are all squared
    /// (ranges, setpoints): each level minimised exactly over the interval the hard rows and
    /// the higher levels leave, from the edges of its piecewise linear derivative, the same
    /// minimiser as the level's QP without its slacks; any other problem, or a level that
    /// arithmetic leaves undecided, by the QP.
    #[default]
    Automatic,
    /// Every level by its QP (one slack per goal sample).
    Qp,
}

/// How much a lower level may cost a higher one: after level `k`, each of its residuals may
/// grow to `|r*|·(1 + relative) + absolute` (the sum of its linear terms likewise), and a
/// level counts as met when every residual is within `absolute`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PriorityTolerance {
    /// Relative relaxation of a higher level's optimal residuals (≥ 0).
    pub relative: f64,
    /// Absolute relaxation, in the goal signal's units (> 0); also the tolerance of `met`.
    pub absolute: f64,
}

impl Default for PriorityTolerance {
    fn default() -> Self {
        Self {
            relative: 1e-6,
            absolute: 1e-6,
        }
    }
}

/// Diagonal `μ` of the decisions and linear slacks in every level's QP (in units of `J` per
/// scaled decision squared): small against any goal's curvature, large enough for the dense
/// active-set backend's Cholesky factor.
pub const LEXICOGRAPHIC_REGULARISATION: f64 = 1e-8;

impl PriorityTolerance {
    /// Every problem of the tolerance, naming the field under `field` (for example
    /// `priority_tolerance`).
    pub fn problems(&self, field: &str) -> Vec<ControlError> {
        let mut problems = Vec::new();
        if !(self.relative.is_finite() && self.relative >= 0.0) {
            problems.push(ControlError::invalid(
                format!("{field}.relative"),
                self.relative,
                "a finite number ≥ 0 (the relative relaxation of a higher level's optimum)",
            ));
        }
        if !(self.absolute.is_finite() && self.absolute > 0.0) {
            problems.push(ControlError::invalid(
                format!("{field}.absolute"),
                self.absolute,
                "a finite number > 0 in the goals' units (the absolute relaxation)",
            ));
        }
        problems
    }

    /// The largest residual of a met level: the absolute tolerance, which a lower level may
    /// use up, plus the QP's feasibility rounding.
    #[inline]
    fn met_limit(&self) -> f64 {
        self.absolute * (1.0 + 1e-3) + 1e-9
    }

    /// The change of a level's cost `J` that a comparison of two plans treats as no change:
    /// the growth of one residual of size `√J` by the tolerance, `(√J·(1 + relative) +
    /// absolute)² − J` (NMPC's lexicographic line search).
    #[inline]
    pub fn cost_allowance(&self, cost: f64) -> f64 {
        let root = cost.max(0.0).sqrt();
        let widened = root * (1.0 + self.relative) + self.absolute;
        widened * widened - cost.max(0.0)
    }

    /// The widening of a fixed residual `r*`.
    #[inline]
    fn allowance(&self, optimal: f64) -> f64 {
        optimal.abs() * self.relative + self.absolute
    }
}

/// One term of the lexicographic problem (its gradient is a row of
/// [`LexicographicProblem`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Term {
    level: usize,
    constant: f64,
    low: f64,
    high: f64,
    weight: f64,
    order: ResidualOrder,
    critical: bool,
}

/// The data of one lexicographic solve: the decisions, the hard rows, and per level the
/// linearised residual terms. Buffers are reused across [`clear`](Self::clear)s.
#[derive(Debug, Clone, Default)]
pub struct LexicographicProblem {
    decisions: usize,
    levels: usize,
    terms: Vec<Term>,
    /// Per level, its terms in the order they were added.
    by_level: Vec<Vec<usize>>,
    gradients: Vec<f64>,
    hard: Vec<f64>,
    hard_lower: Vec<f64>,
    hard_upper: Vec<f64>,
}

impl LexicographicProblem {
    /// An empty problem in `decisions` decisions with `levels` levels.
    pub fn new(decisions: usize, levels: usize) -> Self {
        let mut p = Self::default();
        p.clear(decisions, levels);
        p
    }

    /// Empties the problem, keeping the allocations.
    pub fn clear(&mut self, decisions: usize, levels: usize) {
        self.decisions = decisions;
        self.levels = levels;
        self.terms.clear();
        self.by_level.iter_mut().for_each(Vec::clear);
        self.by_level.resize_with(levels, Vec::new);
        self.gradients.clear();
        self.hard.clear();
        self.hard_lower.clear();
        self.hard_upper.clear();
    }

    /// Number of decisions.
    pub fn decisions(&self) -> usize {
        self.decisions
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.levels
    }

    /// Number of terms.
    pub fn terms(&self) -> usize {
        self.terms.len()
    }

    /// Adds the term `v = constant + gradient·x ∈ band` to `level` (0: the highest) with the
    /// in-level `weight`; `critical` makes it a hard constraint of every level. Returns the
    /// gradient row to fill (zeroed, length `decisions`).
    #[allow(clippy::too_many_arguments)]
    pub fn push_term(
        &mut self,
        level: usize,
        constant: f64,
        band: ResidualBand,
        weight: f64,
        order: ResidualOrder,
        critical: bool,
    ) -> &mut [f64] {
        if level >= self.by_level.len() {
            // A level beyond `levels` is never solved; kept so that the indices stay valid.
            self.by_level.resize_with(level + 1, Vec::new);
        }
        self.by_level[level].push(self.terms.len());
        self.terms.push(Term {
            level,
            constant,
            low: band.low,
            high: band.high,
            weight,
            order,
            critical,
        });
        let n = self.decisions;
        let start = self.gradients.len();
        self.gradients.resize(start + n, 0.0);
        &mut self.gradients[start..]
    }

    /// Adds the hard row `lower ≤ row·x ≤ upper`; returns the row to fill (zeroed).
    pub fn push_hard_row(&mut self, lower: f64, upper: f64) -> &mut [f64] {
        self.hard_lower.push(lower);
        self.hard_upper.push(upper);
        let n = self.decisions;
        let start = self.hard.len();
        self.hard.resize(start + n, 0.0);
        &mut self.hard[start..]
    }

    /// Removes the last hard row (one that turned out to be all zero).
    pub fn pop_hard_row(&mut self) {
        let n = self.decisions;
        self.hard.truncate(self.hard.len() - n);
        self.hard_lower.pop();
        self.hard_upper.pop();
    }

    fn gradient(&self, t: usize) -> &[f64] {
        let n = self.decisions;
        &self.gradients[t * n..(t + 1) * n]
    }

    /// The linearised signal of term `t` at `x`.
    fn value(&self, t: usize, x: &[f64]) -> f64 {
        self.terms[t].constant + dot(self.gradient(t), x)
    }

    /// The residual of term `t` at `x`.
    fn residual(&self, t: usize, x: &[f64]) -> f64 {
        let term = &self.terms[t];
        let v = self.value(t, x);
        (v - term.high).max(0.0) + (v - term.low).min(0.0)
    }

    /// The objective `J` of `level` at `x` (critical terms excluded) and the largest `|r|`.
    pub fn level_objective(&self, level: usize, x: &[f64]) -> (f64, f64) {
        let (mut j, mut worst) = (0.0, 0.0f64);
        let of_level = self.by_level.get(level).map_or(&[][..], Vec::as_slice);
        for &t in of_level {
            let term = &self.terms[t];
            if !term.critical {
                let r = self.residual(t, x);
                j += term.weight * term.order.cost(r);
                worst = worst.max(r.abs());
            }
        }
        (j, worst)
    }

    /// The largest violation of the hard rows and the critical terms at `x`.
    pub fn hard_violation(&self, x: &[f64]) -> f64 {
        let n = self.decisions;
        let mut worst = 0.0f64;
        for r in 0..self.hard_lower.len() {
            let v = dot(&self.hard[r * n..(r + 1) * n], x);
            worst = worst
                .max(self.hard_lower[r] - v)
                .max(v - self.hard_upper[r]);
        }
        for (t, term) in self.terms.iter().enumerate() {
            if term.critical {
                worst = worst.max(self.residual(t, x).abs());
            }
        }
        worst
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// What one level got at the solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelOutcome {
    /// The level's objective `J` at the solution (its optimal violation; 0 when met).
    pub violation: f64,
    /// Whether every residual of the level is within the absolute tolerance.
    pub met: bool,
}

/// How a lexicographic solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LexicographicStatus {
    /// Every level was solved.
    Solved,
    /// The hard rows together with the critical goals admit no plan.
    Infeasible,
    /// The deadline passed; the levels solved so far hold, the rest were not optimised.
    MaxTime,
    /// A level's QP failed (its status); the levels above it hold.
    Failed(QpStatus),
}

/// The solution of a lexicographic solve.
#[derive(Debug, Clone, PartialEq)]
pub struct LexicographicSolution {
    /// How the solve ended.
    pub status: LexicographicStatus,
    /// The decisions `x`.
    pub point: Vec<f64>,
    /// Per level, highest first.
    pub levels: Vec<LevelOutcome>,
    /// QPs solved.
    pub qps: usize,
    /// Levels minimised exactly over one decision, without a QP ([`LevelSolver::Automatic`]).
    pub exact_levels: usize,
    /// QP iterations over the solve.
    pub qp_iterations: usize,
    /// The last QP's status code ([`QpStatus::code`]; NaN when no QP ran).
    pub qp_status: f64,
    /// The largest [`QpRescue::code`] of the solve's QPs.
    pub qp_rescue: usize,
}

/// The level-by-level solver with its buffers.
#[derive(Debug, Clone)]
pub struct LexicographicSolver {
    tolerance: PriorityTolerance,
    regularisation: f64,
    method: LevelSolver,
    qp: QpProblem,
    /// The buffers of the one-decision path.
    line: one_decision::LineBuffers,
    /// Per term: the widening of its band once its level is fixed (NaN: not fixed).
    fixed: Vec<f64>,
    /// Per level: the bound on the total of its linear terms once fixed (NaN: not fixed).
    linear_total: Vec<f64>,
    /// Slack column of each term in the current QP (`usize::MAX`: none).
    slack: Vec<usize>,
    /// Per decision: the merged interval of its single-decision rows and their count.
    intervals: Vec<(f64, f64, usize)>,
    /// Per QP row: the decision of its one nonzero, [`NONE`] or [`VACUOUS`].
    columns: Vec<usize>,
    solution: Option<LexicographicSolution>,
    /// The interior-point solver a level falls back to (built on first use).
    clarabel: Option<QpSolver>,
}

/// No slack column; a row on more than one column.
const NONE: usize = usize::MAX;
/// A row that bounds nothing.
const VACUOUS: usize = usize::MAX - 1;

impl LexicographicSolver {
    /// A solver with `tolerance` (validate it first), [`LEXICOGRAPHIC_REGULARISATION`] and
    /// [`LevelSolver::Automatic`].
    pub fn new(tolerance: PriorityTolerance) -> Self {
        Self {
            tolerance,
            regularisation: LEXICOGRAPHIC_REGULARISATION,
            method: LevelSolver::Automatic,
            qp: QpProblem::new(0, 0),
            line: one_decision::LineBuffers::default(),
            fixed: Vec::new(),
            linear_total: Vec::new(),
            slack: Vec::new(),
            intervals: Vec::new(),
            columns: Vec::new(),
            solution: None,
            clarabel: None,
        }
    }

    /// The solver with its levels minimised by `method`.
    pub fn with_level_solver(mut self, method: LevelSolver) -> Self {
        self.method = method;
        self
    }

    /// The tolerance in use.
    pub fn tolerance(&self) -> PriorityTolerance {
        self.tolerance
    }

    /// The size `(variables, rows)` of the largest level QP of `problem`.
    pub fn largest(problem: &LexicographicProblem) -> (usize, usize) {
        let n = problem.decisions;
        let terms = problem.terms.len();
        (
            n + terms,
            problem.hard_lower.len() + 3 * terms + problem.levels,
        )
    }

    /// Solves `problem` level by level with `qp` (every QP through the rescue) until
    /// `deadline`.
    pub fn solve(
        &mut self,
        problem: &LexicographicProblem,
        qp: &mut QpSolver,
        deadline: Option<Instant>,
    ) -> &LexicographicSolution {
        let n = problem.decisions;
        let nt = problem.terms.len();
        self.fixed.clear();
        self.fixed.resize(nt, f64::NAN);
        self.linear_total.clear();
        self.linear_total.resize(problem.levels, f64::NAN);
        let mut solution = self.solution.take().unwrap_or(LexicographicSolution {
            status: LexicographicStatus::Solved,
            point: Vec::new(),
            levels: Vec::new(),
            qps: 0,
            exact_levels: 0,
            qp_iterations: 0,
            qp_status: f64::NAN,
            qp_rescue: 0,
        });
        solution.status = LexicographicStatus::Solved;
        solution.point.clear();
        solution.point.resize(n, 0.0);
        solution.levels.clear();
        solution.qps = 0;
        solution.exact_levels = 0;
        solution.qp_iterations = 0;
        solution.qp_status = f64::NAN;
        solution.qp_rescue = 0;
        // x = 0 (the base plan) is the starting point; a level already met there is skipped
        // only once the hard rows and the critical terms are known to hold.
        let mut feasible = problem.hard_violation(&solution.point) <= FEASIBILITY;
        // The one-decision path: the interval the hard rows, the critical terms and the levels
        // fixed so far leave (`None`: empty, or another path; the QP decides).
        let mut interval = (self.method == LevelSolver::Automatic
            && one_decision::applies(problem))
        .then(|| one_decision::hard_interval(problem))
        .flatten();
        for level in 0..problem.levels {
            let (before, _) = problem.level_objective(level, &solution.point);
            let has_terms = problem.by_level[level]
                .iter()
                .any(|t| !problem.terms[*t].critical);
            let stopped = !matches!(solution.status, LexicographicStatus::Solved);
            // Already optimal (J = 0 is the least J), or nothing to optimise once a feasible
            // point is known.
            let skip = feasible && (!has_terms || before <= 0.0);
            if stopped || skip {
            } else if !stopped {
                if deadline.is_some_and(|t| Instant::now() >= t) {
                    solution.status = LexicographicStatus::MaxTime;
                } else if let Some(x) = interval.and_then(|interval| {
                    let mu = self.regularisation;
                    one_decision::minimise(problem, level, mu, interval, &mut self.line)
                }) {
                    // Inside the hard rows and the critical bands: feasible.
                    solution.point[0] = x;
                    solution.exact_levels += 1;
                    feasible = true;
                } else {
                    self.assemble(problem, level);
                    solution.qps += 1;
                    let mut status = attempt(qp, &self.qp, deadline, &mut solution, n);
                    if !matches!(status, QpStatus::Solved | QpStatus::MaxTime) {
                        // The dense backend can call a degenerate feasible QP (thin bands of
                        // met levels on top of active bounds) infeasible: the interior-point
                        // backend decides.
                        let settings = *qp.settings();
                        let clarabel = self.clarabel.get_or_insert_with(|| {
                            QpSolver::new(settings, QpBackend::Clarabel).unwrap_or_default()
                        });
                        status = attempt(clarabel, &self.qp, deadline, &mut solution, n);
                        solution.qp_rescue = solution.qp_rescue.max(QpRescue::Clarabel.code());
                    }
                    match status {
                        QpStatus::Solved => feasible = true,
                        QpStatus::Infeasible if !feasible => {
                            solution.status = LexicographicStatus::Infeasible
                        }
                        QpStatus::MaxTime => solution.status = LexicographicStatus::MaxTime,
                        // Below a solved level the current point meets every constraint, so
                        // a failure here is numerical: the level gives way (it keeps the point
                        // of the levels above) and the rescue code says so.
                        _ if feasible => {
                            solution.qp_rescue = solution.qp_rescue.max(QpRescue::Failed.code())
                        }
                        status => solution.status = LexicographicStatus::Failed(status),
                    }
                }
            }
            // Fix the level at the point reached (also when stopped: the account still says
            // what the point gives each level).
            let x = &solution.point;
            let (violation, worst) = problem.level_objective(level, x);
            // A met level keeps every residual within the absolute tolerance; an unmet one
            // its optimal residuals, each relaxed by the tolerance.
            let met = worst <= self.tolerance.absolute;
            let mut linear = 0.0;
            let mut linear_weights = 0.0;
            for &t in &problem.by_level[level] {
                let term = problem.terms[t];
                if term.critical {
                    continue;
                }
                let r = problem.residual(t, x);
                match term.order {
                    ResidualOrder::Squared if met => self.fixed[t] = self.tolerance.absolute,
                    ResidualOrder::Squared => self.fixed[t] = r.abs() + self.tolerance.allowance(r),
                    ResidualOrder::Linear => {
                        linear += term.weight * r.abs();
                        linear_weights += term.weight;
                    }
                }
            }
            self.linear_total[level] = if met {
                self.tolerance.absolute * linear_weights
            } else {
                linear * (1.0 + self.tolerance.relative)
                    + self.tolerance.absolute * linear_weights.max(1.0)
            };
            interval = interval.and_then(|i| one_decision::narrow(problem, &self.fixed, level, i));
            solution.levels.push(LevelOutcome {
                violation,
                met: met && feasible,
            });
        }
        // The account at the final point (the lower levels moved it within the tolerances).
        for (level, outcome) in solution.levels.iter_mut().enumerate() {
            let (violation, worst) = problem.level_objective(level, &solution.point);
            *outcome = LevelOutcome {
                violation,
                met: worst <= self.tolerance.met_limit() && feasible,
            };
        }
        if !feasible && solution.status == LexicographicStatus::Solved {
            solution.status = LexicographicStatus::Infeasible;
        }
        self.solution.insert(solution)
    }

    /// The QP of `level`: the decisions, the level's squared slacks, the linear slacks of the
    /// levels down to it.
    fn assemble(&mut self, problem: &LexicographicProblem, level: usize) {
        let n = problem.decisions;
        let terms = &problem.terms;
        self.slack.clear();
        self.slack.resize(terms.len(), NONE);
        let mut nv = n;
        let mut rows = problem.hard_lower.len();
        for (t, term) in terms.iter().enumerate() {
            if term.critical || (term.level < level && term.order == ResidualOrder::Squared) {
                // A hard band row.
                rows += 1;
            } else if term.level == level && is_equality(term) {
                // An exact setpoint: its squared residual is quadratic in x, no slack.
            } else if term.level <= level {
                // A slack of this level, or a linear slack of a higher level: two band rows,
                // and the sign row of a linear slack (a squared slack needs none: the least
                // s² above max(v − high, low − v) is never negative).
                self.slack[t] = nv;
                nv += 1;
                rows += 2 + usize::from(term.order == ResidualOrder::Linear);
            }
        }
        rows += (0..level)
            .filter(|l| {
                terms
                    .iter()
                    .any(|t| t.level == *l && !t.critical && t.order == ResidualOrder::Linear)
            })
            .count();
        let qp = &mut self.qp;
        qp.reset(nv, rows);
        let mu = self.regularisation;
        for c in 0..n {
            qp.hessian[c * nv + c] = 2.0 * mu;
        }
        let mut row = 0;
        for r in 0..problem.hard_lower.len() {
            qp.constraints[row * nv..row * nv + n]
                .copy_from_slice(&problem.hard[r * n..(r + 1) * n]);
            qp.lower[row] = problem.hard_lower[r];
            qp.upper[row] = problem.hard_upper[r];
            row += 1;
        }
        for (t, term) in terms.iter().enumerate() {
            let g = problem.gradient(t);
            let c = term.constant;
            if term.critical || (term.level < level && term.order == ResidualOrder::Squared) {
                let widen = if term.critical { 0.0 } else { self.fixed[t] };
                qp.constraints[row * nv..row * nv + n].copy_from_slice(g);
                qp.lower[row] = term.low - widen - c;
                qp.upper[row] = term.high + widen - c;
                row += 1;
                continue;
            }
            let s = self.slack[t];
            if s == NONE {
                if term.level == level && is_equality(term) {
                    // ω·(v̄ + g·x − b)²: H += 2ω·g·gᵀ, f += 2ω·(v̄ − b)·g.
                    let e = c - term.low;
                    for a in 0..n {
                        qp.linear[a] += 2.0 * term.weight * e * g[a];
                        for b in 0..n {
                            qp.hessian[a * nv + b] += 2.0 * term.weight * g[a] * g[b];
                        }
                    }
                }
                continue;
            }
            // v − s ≤ high and v + s ≥ low as one row each side; s ≥ 0.
            match term.order {
                ResidualOrder::Squared => qp.hessian[s * nv + s] = 2.0 * term.weight + 2.0 * mu,
                ResidualOrder::Linear => {
                    qp.hessian[s * nv + s] = 2.0 * mu;
                    if term.level == level {
                        qp.linear[s] = term.weight;
                    }
                }
            }
            qp.constraints[row * nv..row * nv + n].copy_from_slice(g);
            qp.constraints[row * nv + s] = -1.0;
            qp.upper[row] = term.high - c;
            row += 1;
            qp.constraints[row * nv..row * nv + n].copy_from_slice(g);
            qp.constraints[row * nv + s] = 1.0;
            qp.lower[row] = term.low - c;
            row += 1;
        }
        for l in 0..level {
            let linear: Vec<usize> = (0..terms.len())
                .filter(|t| {
                    terms[*t].level == l
                        && !terms[*t].critical
                        && terms[*t].order == ResidualOrder::Linear
                })
                .collect();
            if linear.is_empty() {
                continue;
            }
            for t in linear {
                qp.constraints[row * nv + self.slack[t]] = terms[t].weight;
            }
            qp.upper[row] = self.linear_total[l];
            row += 1;
        }
        for t in 0..terms.len() {
            let s = self.slack[t];
            if s != NONE && terms[t].order == ResidualOrder::Linear {
                qp.constraints[row * nv + s] = 1.0;
                qp.lower[row] = 0.0;
                row += 1;
            }
        }
        debug_assert_eq!(row, qp.rows);
        merge_bound_rows(qp, n, &mut self.intervals, &mut self.columns);
    }
}

/// Feasibility of the hard rows and critical terms at the starting point (in their units).
const FEASIBILITY: f64 = 1e-9;

/// The same feasible set in fewer rows for the dense active set: rows that bound nothing
/// (both ends infinite, such as the missing side of a one-sided band) are dropped, and rows
/// with a single nonzero on a decision `x_j` — the `u` and `Δu` bounds through the plan's
/// level weights, and every row of a one-decision plan (the stair-like plan of one input) —
/// become one interval row per decision. A decision whose intervals do not intersect keeps
/// its rows, so that the QP itself reports the infeasibility. `intervals` and `columns` are
/// buffers.
fn merge_bound_rows(
    qp: &mut QpProblem,
    decisions: usize,
    intervals: &mut Vec<(f64, f64, usize)>,
    columns: &mut Vec<usize>,
) {
    let nv = qp.variables;
    intervals.clear();
    intervals.resize(decisions, (f64::NEG_INFINITY, f64::INFINITY, 0));
    // Per row: the decision of its one nonzero (NONE: other rows; VACUOUS: no bound).
    columns.clear();
    for r in 0..qp.rows {
        let (l, u) = (qp.lower[r], qp.upper[r]);
        if l == f64::NEG_INFINITY && u == f64::INFINITY {
            columns.push(VACUOUS);
            continue;
        }
        let row = &qp.constraints[r * nv..(r + 1) * nv];
        let mut found = NONE;
        let mut coefficient = 0.0;
        for (c, a) in row.iter().enumerate() {
            if *a != 0.0 {
                if found != NONE || c >= decisions {
                    found = NONE;
                    break;
                }
                found = c;
                coefficient = *a;
            }
        }
        if found != NONE {
            let (l, u) = (l / coefficient, u / coefficient);
            let (l, u) = if coefficient > 0.0 { (l, u) } else { (u, l) };
            let entry = &mut intervals[found];
            entry.0 = entry.0.max(l);
            entry.1 = entry.1.min(u);
            entry.2 += 1;
        }
        columns.push(found);
    }
    let merged = |entry: &(f64, f64, usize)| entry.2 >= 2 && entry.0 <= entry.1;
    let mut kept = 0;
    for r in 0..qp.rows {
        let c = columns[r];
        if c == VACUOUS || (c != NONE && merged(&intervals[c])) {
            continue;
        }
        if kept != r {
            qp.constraints.copy_within(r * nv..(r + 1) * nv, kept * nv);
            qp.lower[kept] = qp.lower[r];
            qp.upper[kept] = qp.upper[r];
        }
        kept += 1;
    }
    for (c, entry) in intervals.iter().enumerate() {
        if merged(entry) {
            // At least two rows went for this one: there is room.
            let row = &mut qp.constraints[kept * nv..(kept + 1) * nv];
            row.fill(0.0);
            row[c] = 1.0;
            qp.lower[kept] = entry.0;
            qp.upper[kept] = entry.1;
            kept += 1;
        }
    }
    qp.rows = kept;
    qp.constraints.truncate(kept * nv);
    qp.lower.truncate(kept);
    qp.upper.truncate(kept);
}

/// A squared term with a zero-width band (a setpoint without tolerance), whose residual is
/// affine in the decisions.
#[inline]
fn is_equality(term: &Term) -> bool {
    term.order == ResidualOrder::Squared
        && !term.critical
        && term.low.is_finite()
        && term.low.to_bits() == term.high.to_bits()
}

/// One QP through the rescue; the point is copied into `solution` when solved.
fn attempt(
    qp: &mut QpSolver,
    problem: &QpProblem,
    deadline: Option<Instant>,
    solution: &mut LexicographicSolution,
    n: usize,
) -> QpStatus {
    match qp.solve_with_rescue(problem, deadline) {
        Err(_) => QpStatus::NumericalFailure,
        Ok((qp_solution, rescue)) => {
            solution.qp_rescue = solution.qp_rescue.max(rescue.code());
            solution.qp_iterations += qp_solution.iterations;
            solution.qp_status = qp_solution.status.code();
            match qp_solution.status {
                QpStatus::Solved if rescue != QpRescue::Failed => {
                    solution.point.copy_from_slice(&qp_solution.point[..n]);
                    QpStatus::Solved
                }
                QpStatus::Solved => QpStatus::NumericalFailure,
                status => status,
            }
        }
    }
}
