//! Dense dual active-set QP solver after Goldfarb & Idnani (1983), "A numerically stable dual
//! method for solving strictly convex quadratic programs", Math. Programming 27.
//!
//! Written in the project rather than taken from a crate: the only pure-Rust implementation
//! (`quadprog`) is licensed GPL-2.0, which this MIT/Apache-2.0 library cannot depend on.
//!
//! The method starts at the unconstrained minimum `−H⁻¹f` and adds violated constraints one
//! at a time, keeping the iterate optimal for the current active set with non-negative
//! multipliers (dual feasibility); a constraint whose multiplier would turn negative is dropped.
//! `H⁻¹ = J·Jᵀ` is carried as `J = L⁻ᵀ·Q` with `H = L·Lᵀ` and the QR factor `R` of the
//! transformed active normals, both updated with Givens rotations.
//!
//! Robustness: a constraint whose normal is (numerically) in the span of the active normals
//! (duplicated rows, zero rows) never enters the factorisation; it is handled by a pure dual
//! step, and when no dual step is possible the QP is infeasible. Warm start: violated
//! constraints that were active in the previous solve are added first.

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use super::problem::{QpProblem, QpSettings, QpSolution, QpStatus};

/// One side of one constraint row, written as `σ·M_row·U ≥ β`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Side {
    row: usize,
    /// `+1` for the lower side, `−1` for the upper side.
    sign: f64,
    /// `σ·bound`: `l` or `−u`.
    bound: f64,
    equality: bool,
}

/// Workspace of the dense solver, sized once per problem size and reused.
#[derive(Debug, Clone, Default)]
pub(crate) struct ActiveSetSolver {
    n: usize,
    sides: Vec<Side>,
    /// `J` (n×n, row-major).
    j: Vec<f64>,
    /// `R` (n×n upper triangular, row-major; columns `0..iq` used).
    r: Vec<f64>,
    /// Cholesky factor `L` of `H`, held as `Lᵀ` (row-major, upper).
    l: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    np: Vec<f64>,
    /// Multipliers of the active sides.
    u: Vec<f64>,
    /// Active side indices (into `sides`).
    active: Vec<usize>,
    is_active: Vec<bool>,
    slack: Vec<f64>,
    /// `M_r·x` per row, refreshed once per outer pass.
    row_values: Vec<f64>,
    x: Vec<f64>,
    /// Rows (with side sign) active at the end of the previous solve, for the warm start.
    previous: Vec<(usize, bool)>,
    preferred: Vec<bool>,
    iq: usize,
    r_norm: f64,
    /// The `H` of the last factorisation, its `J = L⁻ᵀ` before any active-set update, the
    /// regularisation it had and its size (0: none cached).
    factor_h: Vec<f64>,
    factor_j: Vec<f64>,
    factor_regularisation: f64,
    factor_n: usize,
}

impl ActiveSetSolver {
    /// Solves `problem` (assumed validated) into `solution`.
    pub(crate) fn solve(
        &mut self,
        problem: &QpProblem,
        settings: &QpSettings,
        deadline: Option<Instant>,
        solution: &mut QpSolution,
    ) {
        let n = problem.variables;
        self.prepare(problem, settings);
        solution.point.resize(n, 0.0);
        solution.multipliers.clear();
        solution.multipliers.resize(problem.rows, 0.0);
        solution.iterations = 0;
        if !self.factorise(problem, settings) {
            solution.status = QpStatus::NotConvex;
            solution.point.iter_mut().for_each(|v| *v = 0.0);
            solution.objective = f64::NAN;
            return;
        }
        let status = self.iterate(problem, settings, deadline, &mut solution.iterations);
        solution.status = status;
        solution.point.copy_from_slice(&self.x);
        for k in 0..self.iq {
            let side = self.sides[self.active[k]];
            solution.multipliers[side.row] -= side.sign * self.u[k];
        }
        solution.objective = problem.objective(&self.x);
        self.previous.clear();
        if status == QpStatus::Solved {
            for k in 0..self.iq {
                let side = self.sides[self.active[k]];
                self.previous.push((side.row, side.sign > 0.0));
            }
        }
    }

    /// Forgets the previous active set.
    /// Reserves the buffers for problems of up to `variables` variables and `rows` rows, so
    /// that solving them allocates nothing.
    pub(crate) fn reserve(&mut self, variables: usize, rows: usize) {
        let n = variables;
        for v in [
            &mut self.j,
            &mut self.r,
            &mut self.l,
            &mut self.factor_h,
            &mut self.factor_j,
        ] {
            v.reserve(n * n);
        }
        for v in [
            &mut self.d,
            &mut self.z,
            &mut self.rv,
            &mut self.np,
            &mut self.u,
            &mut self.x,
        ] {
            v.reserve(n + 1);
        }
        self.active.reserve(n + 1);
        self.sides.reserve(2 * rows);
        self.is_active.reserve(2 * rows);
        self.slack.reserve(2 * rows);
        self.preferred.reserve(2 * rows);
        self.row_values.reserve(rows);
        self.previous.reserve(n + 1);
    }

    pub(crate) fn clear_warm_start(&mut self) {
        self.previous.clear();
    }

    /// Factorises the Hessian of `problem` ahead of its solve (the factor is cached: see
    /// [`factor_hessian`](Self::factor_hessian)).
    pub(crate) fn prefactorise(&mut self, problem: &QpProblem, settings: &QpSettings) {
        self.prepare(problem, settings);
        let _positive_definite_or_solved_later = self.factor_hessian(problem, settings);
    }

    fn prepare(&mut self, problem: &QpProblem, settings: &QpSettings) {
        let n = problem.variables;
        if self.n != n || self.j.len() != n * n {
            self.n = n;
            // Zeroed in place: no allocation once the buffers have reached their size.
            let zeroed = |v: &mut Vec<f64>, len: usize| {
                v.clear();
                v.resize(len, 0.0);
            };
            zeroed(&mut self.j, n * n);
            zeroed(&mut self.r, n * n);
            zeroed(&mut self.l, n * n);
            zeroed(&mut self.d, n);
            zeroed(&mut self.z, n);
            zeroed(&mut self.rv, n);
            zeroed(&mut self.np, n);
            zeroed(&mut self.u, n + 1);
            self.active.clear();
            self.active.resize(n + 1, 0);
            zeroed(&mut self.x, n);
            self.previous.clear();
        }
        self.sides.clear();
        for i in 0..problem.rows {
            let (lo, hi) = (problem.lower[i], problem.upper[i]);
            let scale = 1.0 + lo.abs().max(hi.abs());
            if lo.is_finite() && hi.is_finite() && hi - lo <= settings.feasibility_tolerance * scale
            {
                self.sides.push(Side {
                    row: i,
                    sign: 1.0,
                    bound: 0.5 * (lo + hi),
                    equality: true,
                });
                continue;
            }
            if lo.is_finite() {
                self.sides.push(Side {
                    row: i,
                    sign: 1.0,
                    bound: lo,
                    equality: false,
                });
            }
            if hi.is_finite() {
                self.sides.push(Side {
                    row: i,
                    sign: -1.0,
                    bound: -hi,
                    equality: false,
                });
            }
        }
        let count = self.sides.len();
        self.is_active.clear();
        self.is_active.resize(count, false);
        self.slack.clear();
        self.slack.resize(count, 0.0);
        self.row_values.clear();
        self.row_values.resize(problem.rows, 0.0);
        self.preferred.clear();
        self.preferred.resize(count, false);
        if settings.warm_start {
            for (s, side) in self.sides.iter().enumerate() {
                let key = (side.row, side.sign > 0.0);
                self.preferred[s] = !side.equality && self.previous.contains(&key);
            }
        }
    }

    /// Cholesky `H + ρI = L·Lᵀ`, `J = L⁻ᵀ`, `x = −H⁻¹f`. False when `H` is not positive
    /// definite.
    /// `J = L⁻ᵀ` of `H + shift·I` into `self.j`, from the cache when `H` and the shift are
    /// those of the last factorisation bit for bit (a real-time iteration factorises in its
    /// preparation phase; the feedback's solve then starts from the cached factor); `false`
    /// when `H` is not positive definite.
    fn factor_hessian(&mut self, problem: &QpProblem, settings: &QpSettings) -> bool {
        let n = self.n;
        let h = &problem.hessian[..n * n];
        if self.factor_n == n
            && self.factor_regularisation.to_bits() == settings.regularisation.to_bits()
            && self
                .factor_h
                .iter()
                .zip(h)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        {
            self.j.copy_from_slice(&self.factor_j);
            return true;
        }
        self.factor_n = 0;
        let max_diag = (0..n).map(|i| problem.h(i, i).abs()).fold(0.0, f64::max);
        let shift = settings.regularisation * max_diag.max(f64::MIN_POSITIVE);
        if !factor_and_invert(
            &problem.hessian[..n * n],
            n,
            shift,
            max_diag,
            &mut self.l,
            &mut self.r,
            &mut self.j,
        ) {
            return false;
        }
        self.factor_h.clear();
        self.factor_h.extend_from_slice(&problem.hessian[..n * n]);
        self.factor_j.clear();
        self.factor_j.extend_from_slice(&self.j);
        self.factor_regularisation = settings.regularisation;
        self.factor_n = n;
        true
    }

    fn factorise(&mut self, problem: &QpProblem, settings: &QpSettings) -> bool {
        if !self.factor_hessian(problem, settings) {
            return false;
        }
        let n = self.n;
        // x = −J·Jᵀ·f
        for i in 0..n {
            self.d[i] = (0..n).map(|k| self.j[k * n + i] * problem.linear[k]).sum();
        }
        for i in 0..n {
            self.x[i] = -(0..n).map(|k| self.j[i * n + k] * self.d[k]).sum::<f64>();
        }
        self.r.iter_mut().for_each(|v| *v = 0.0);
        self.iq = 0;
        self.r_norm = 1.0;
        true
    }

    fn load_normal(&mut self, problem: &QpProblem, s: usize) {
        let side = self.sides[s];
        let row = problem.row(side.row);
        for (np, m) in self.np.iter_mut().zip(row) {
            *np = side.sign * m;
        }
    }

    fn side_slack(&self, problem: &QpProblem, s: usize) -> f64 {
        let side = self.sides[s];
        side.sign * dot(problem.row(side.row), &self.x) - side.bound
    }

    /// `d = Jᵀ·np`, `z = J₂·d₂` (primal step direction), `r = R⁻¹·d₁` (negative dual step);
    /// returns whether `np` is independent of the active normals.
    fn directions(&mut self, settings: &QpSettings) -> bool {
        let n = self.n;
        let iq = self.iq;
        for i in 0..n {
            self.d[i] = (0..n).map(|k| self.j[k * n + i] * self.np[k]).sum();
        }
        let full: f64 = self.d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let outside: f64 = self.d[iq..].iter().map(|v| v * v).sum::<f64>().sqrt();
        let independent = outside > settings.dependence_tolerance * full && full > 0.0;
        for i in 0..n {
            self.z[i] = if independent {
                (iq..n).map(|k| self.j[i * n + k] * self.d[k]).sum()
            } else {
                0.0
            };
        }
        for i in (0..iq).rev() {
            let mut sum = self.d[i];
            for k in i + 1..iq {
                sum -= self.r[i * n + k] * self.rv[k];
            }
            self.rv[i] = sum / self.r[i * n + i];
        }
        independent
    }

    /// Appends the constraint whose `d` is loaded to the factorisation (Givens rotations).
    fn add_to_factorisation(&mut self) {
        let n = self.n;
        let iq = self.iq;
        for jj in (iq + 1..n).rev() {
            let (mut cc, mut ss) = (self.d[jj - 1], self.d[jj]);
            let h = cc.hypot(ss);
            if h == 0.0 {
                continue;
            }
            self.d[jj] = 0.0;
            ss /= h;
            cc /= h;
            if cc < 0.0 {
                cc = -cc;
                ss = -ss;
                self.d[jj - 1] = -h;
            } else {
                self.d[jj - 1] = h;
            }
            let xny = ss / (1.0 + cc);
            for k in 0..n {
                let t1 = self.j[k * n + jj - 1];
                let t2 = self.j[k * n + jj];
                let new = t1 * cc + t2 * ss;
                self.j[k * n + jj - 1] = new;
                self.j[k * n + jj] = xny * (t1 + new) - t2;
            }
        }
        for i in 0..=iq {
            self.r[i * n + iq] = self.d[i];
        }
        self.r_norm = self.r_norm.max(self.d[iq].abs());
        self.iq += 1;
    }

    /// Removes the active entry at position `qq` and restores the triangular `R`.
    fn drop_active(&mut self, qq: usize) {
        let n = self.n;
        let iq = self.iq;
        self.is_active[self.active[qq]] = false;
        for i in qq..iq - 1 {
            self.active[i] = self.active[i + 1];
            self.u[i] = self.u[i + 1];
            for jj in 0..n {
                self.r[jj * n + i] = self.r[jj * n + i + 1];
            }
        }
        self.active[iq - 1] = self.active[iq];
        self.u[iq - 1] = self.u[iq];
        self.active[iq] = 0;
        self.u[iq] = 0.0;
        for jj in 0..iq {
            self.r[jj * n + iq - 1] = 0.0;
        }
        self.iq -= 1;
        let iq = self.iq;
        if iq == 0 {
            return;
        }
        for jj in qq..iq {
            let (mut cc, mut ss) = (self.r[jj * n + jj], self.r[(jj + 1) * n + jj]);
            let h = cc.hypot(ss);
            if h == 0.0 {
                continue;
            }
            cc /= h;
            ss /= h;
            self.r[(jj + 1) * n + jj] = 0.0;
            if cc < 0.0 {
                self.r[jj * n + jj] = -h;
                cc = -cc;
                ss = -ss;
            } else {
                self.r[jj * n + jj] = h;
            }
            let xny = ss / (1.0 + cc);
            for k in jj + 1..iq {
                let t1 = self.r[jj * n + k];
                let t2 = self.r[(jj + 1) * n + k];
                let new = t1 * cc + t2 * ss;
                self.r[jj * n + k] = new;
                self.r[(jj + 1) * n + k] = xny * (t1 + new) - t2;
            }
            for k in 0..n {
                let t1 = self.j[k * n + jj];
                let t2 = self.j[k * n + jj + 1];
                let new = t1 * cc + t2 * ss;
                self.j[k * n + jj] = new;
                self.j[k * n + jj + 1] = xny * (new + t1) - t2;
            }
        }
    }

    fn iterate(
        &mut self,
        problem: &QpProblem,
        settings: &QpSettings,
        deadline: Option<Instant>,
        iterations: &mut usize,
    ) -> QpStatus {
        let n = self.n;
        // Equalities first; they are never dropped.
        let mut equalities = 0;
        for s in 0..self.sides.len() {
            if !self.sides[s].equality {
                continue;
            }
            self.load_normal(problem, s);
            let residual = self.side_slack(problem, s);
            let scale = 1.0 + self.sides[s].bound.abs();
            if !self.directions(settings) {
                if residual.abs() > settings.feasibility_tolerance * scale {
                    return QpStatus::Infeasible;
                }
                continue;
            }
            if self.iq >= n {
                return QpStatus::Infeasible;
            }
            let zn: f64 = self.z.iter().zip(&self.np).map(|(a, b)| a * b).sum();
            let t = -residual / zn;
            for i in 0..n {
                self.x[i] += t * self.z[i];
            }
            for k in 0..self.iq {
                self.u[k] -= t * self.rv[k];
            }
            self.u[self.iq] = t;
            self.active[self.iq] = s;
            self.is_active[s] = true;
            self.add_to_factorisation();
            equalities += 1;
        }
        let meq = equalities;
        loop {
            // Step 1: pick a violated inequality (previously active ones first).
            let mut chosen = None;
            let mut worst = 0.0;
            let mut chosen_preferred = false;
            for (r, v) in self.row_values.iter_mut().enumerate() {
                *v = dot(problem.row(r), &self.x);
            }
            for s in 0..self.sides.len() {
                if self.is_active[s] || self.sides[s].equality {
                    continue;
                }
                let side = self.sides[s];
                let slack = side.sign * self.row_values[side.row] - side.bound;
                self.slack[s] = slack;
                let scale = 1.0 + self.sides[s].bound.abs();
                if slack >= -settings.feasibility_tolerance * scale {
                    continue;
                }
                let preferred = self.preferred[s];
                let better = match chosen {
                    None => true,
                    Some(_) => {
                        (preferred && !chosen_preferred)
                            || (preferred == chosen_preferred && slack < worst)
                    }
                };
                if better {
                    chosen = Some(s);
                    worst = slack;
                    chosen_preferred = preferred;
                }
            }
            let Some(p) = chosen else {
                return QpStatus::Solved;
            };
            self.preferred[p] = false;
            self.load_normal(problem, p);
            self.u[self.iq] = 0.0;
            // Step 2: move until p is satisfied, dropping blocking constraints.
            loop {
                *iterations += 1;
                if *iterations > settings.max_iterations {
                    return QpStatus::MaxIterations;
                }
                if deadline.is_some_and(|d| Instant::now() >= d) {
                    return QpStatus::MaxTime;
                }
                let independent = self.directions(settings);
                let mut t1 = f64::INFINITY;
                let mut blocking = None;
                for k in meq..self.iq {
                    if self.rv[k] > 0.0 {
                        let ratio = self.u[k] / self.rv[k];
                        if ratio < t1 {
                            t1 = ratio;
                            blocking = Some(k);
                        }
                    }
                }
                let t2 = if independent {
                    let zn: f64 = self.z.iter().zip(&self.np).map(|(a, b)| a * b).sum();
                    if zn > 0.0 {
                        // Never negative: rounding can leave p marginally satisfied.
                        (-self.slack[p] / zn).max(0.0)
                    } else {
                        f64::INFINITY
                    }
                } else {
                    f64::INFINITY
                };
                let t = t1.min(t2);
                if !t.is_finite() {
                    return if t.is_nan() {
                        QpStatus::NumericalFailure
                    } else {
                        QpStatus::Infeasible
                    };
                }
                if t2.is_finite() {
                    for i in 0..n {
                        self.x[i] += t * self.z[i];
                    }
                }
                for k in 0..self.iq {
                    self.u[k] -= t * self.rv[k];
                }
                self.u[self.iq] += t;
                if t2.is_finite() && t2 <= t1 {
                    if self.iq >= n {
                        return QpStatus::NumericalFailure;
                    }
                    self.active[self.iq] = p;
                    self.is_active[p] = true;
                    self.add_to_factorisation();
                    break;
                }
                // Partial step: drop the blocking constraint and keep going with p.
                let Some(qq) = blocking else {
                    return QpStatus::NumericalFailure;
                };
                let up = self.u[self.iq];
                self.drop_active(qq);
                self.u[self.iq] = up;
                self.slack[p] = self.side_slack(problem, p);
            }
        }
    }
}

/// `a·b` with four partial sums (shorter dependency chains than a single running sum).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (a4, a_rest) = a.split_at(a.len() - a.len() % 4);
    let (b4, b_rest) = b.split_at(a4.len());
    for (x, y) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f64 = a_rest.iter().zip(b_rest).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Smallest accepted Cholesky pivot relative to the largest diagonal entry of `H`.
/// `H + shift·I = L·Lᵀ` into `u` (as `Lᵀ`) and `J = L⁻ᵀ` into `j` (`h` row-major n×n; `w` of
/// n×n is scratch); `false` where a pivot is not above `PIVOT_TOLERANCE·max_diag`.
#[allow(clippy::too_many_arguments)]
fn factor_and_invert(
    h: &[f64],
    n: usize,
    shift: f64,
    max_diag: f64,
    u: &mut [f64],
    w: &mut [f64],
    j: &mut [f64],
) -> bool {
    // The Cholesky factor `H + shift·I = L·Lᵀ`, held as `U = Lᵀ` (row-major, upper) and formed
    // right-looking: once row k of U (column k of L) is known, every entry right of and below
    // it loses `L_ik·L_jk`. Each entry so receives the subtractions of the dot-product
    // (left-looking) form in the same order, t = 0, 1, …, and the same divisions, giving the
    // same bits; but the division of a row and the update of a row are each independent per
    // entry and contiguous, so they vectorise.
    for k in 0..n {
        u[k * n..k * n + k].iter_mut().for_each(|v| *v = 0.0);
        for i in k..n {
            u[k * n + i] = h[i * n + k];
        }
        u[k * n + k] += shift;
    }
    for k in 0..n {
        let pivot = u[k * n + k];
        // A pivot below this fraction of the largest diagonal entry means H is singular to
        // working precision.
        if !pivot.is_finite() || pivot <= PIVOT_TOLERANCE * max_diag {
            return false;
        }
        let diagonal = pivot.sqrt();
        u[k * n + k] = diagonal;
        let (top, below) = u.split_at_mut((k + 1) * n);
        let row_k = &mut top[k * n..];
        row_k[k + 1..].iter_mut().for_each(|v| *v /= diagonal);
        for i in k + 1..n {
            let factor = row_k[i];
            let row = &mut below[(i - k - 1) * n + i..(i - k) * n];
            for (a, c) in row.iter_mut().zip(&row_k[i..]) {
                *a -= factor * c;
            }
        }
    }
    // W = L⁻¹ row by row into `w`: row i is `(e_i − Σ_{t<i} L_it·W_t)/L_ii`, the rows t < i
    // final, each entry subtracting in the order t = c, c + 1, … of the forward substitution
    // of column c; then J = L⁻ᵀ = Wᵀ.
    for i in 0..n {
        let (done, rest) = w.split_at_mut(i * n);
        let row = &mut rest[..=i];
        row.iter_mut().for_each(|v| *v = 0.0);
        row[i] = 1.0;
        for t in 0..i {
            let factor = u[t * n + i];
            for (a, b) in row[..=t].iter_mut().zip(&done[t * n..=t * n + t]) {
                *a -= factor * b;
            }
        }
        let diagonal = u[i * n + i];
        row.iter_mut().for_each(|v| *v /= diagonal);
    }
    for c in 0..n {
        for i in 0..n {
            j[c * n + i] = if i < c { 0.0 } else { w[i * n + c] };
        }
    }
    true
}

const PIVOT_TOLERANCE: f64 = 1e-14;
