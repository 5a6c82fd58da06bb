//! The Clarabel interior-point backend. The solver is built once per problem structure (size
//! and which sides of which rows are finite) with presolve off, and later problems of the same
//! structure update its data in place (`update_P`, `update_q`, `update_A`, `update_b`).
//!
//! Conic form: `min ½xᵀPx + qᵀx  s.t.  A·x + s = b, s ∈ K`. Equality rows go to the zero cone
//! (`M_i·x + s = l_i`), finite upper sides to the non-negative cone as `M_i·x ≤ u_i`, finite
//! lower sides as `−M_i·x ≤ −l_i`. `P` (upper triangle) and `A` are stored dense, structural
//! zeros kept, so their patterns never change.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::polish::polish;
use super::problem::{QpProblem, QpSettings, QpSolution, QpStatus};

/// Clarabel's gap and feasibility tolerances, tighter than its defaults (1e-8); tighter still
/// (1e-12) makes it stop for lack of progress on some small QPs. The remaining error of
/// about 1e-7 in the point is removed by polishing (see `polish.rs`).
const CLARABEL_TOLERANCE: f64 = 1e-10;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RowKind {
    Free,
    Equality,
    Lower,
    Upper,
    Both,
}

/// Cached Clarabel solver plus the structure it was built for.
#[derive(Default)]
pub(crate) struct ClarabelBackend {
    solver: Option<DefaultSolver<f64>>,
    variables: usize,
    kinds: Vec<RowKind>,
    max_iterations: usize,
    p_values: Vec<f64>,
    q: Vec<f64>,
    a_values: Vec<f64>,
    b: Vec<f64>,
    /// `(row, sign)` of each conic row: `y_row += sign·z`.
    conic_rows: Vec<(usize, f64)>,
}

impl Clone for ClarabelBackend {
    /// A copy that builds its own Clarabel solver at its first solve.
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for ClarabelBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelBackend")
            .field("variables", &self.variables)
            .field("rows", &self.kinds.len())
            .field("built", &self.solver.is_some())
            .finish()
    }
}

fn row_kind(lower: f64, upper: f64, settings: &QpSettings) -> RowKind {
    let scale = 1.0 + lower.abs().max(upper.abs());
    match (lower.is_finite(), upper.is_finite()) {
        (true, true) if upper - lower <= settings.feasibility_tolerance * scale => {
            RowKind::Equality
        }
        (true, true) => RowKind::Both,
        (true, false) => RowKind::Lower,
        (false, true) => RowKind::Upper,
        (false, false) => RowKind::Free,
    }
}

impl ClarabelBackend {
    /// Solves `problem` (assumed validated) into `solution`.
    pub(crate) fn solve(
        &mut self,
        problem: &QpProblem,
        settings: &QpSettings,
        solution: &mut QpSolution,
    ) {
        let n = problem.variables;
        let same = self.solver.is_some()
            && self.variables == n
            && self.max_iterations == settings.max_iterations
            && self.kinds.len() == problem.rows
            && (0..problem.rows)
                .all(|i| self.kinds[i] == row_kind(problem.lower[i], problem.upper[i], settings));
        if !same {
            self.kinds = (0..problem.rows)
                .map(|i| row_kind(problem.lower[i], problem.upper[i], settings))
                .collect();
            self.variables = n;
            self.max_iterations = settings.max_iterations;
            self.conic_rows.clear();
            for (i, kind) in self.kinds.iter().enumerate() {
                if *kind == RowKind::Equality {
                    self.conic_rows.push((i, 1.0));
                }
            }
            for (i, kind) in self.kinds.iter().enumerate() {
                if matches!(kind, RowKind::Upper | RowKind::Both) {
                    self.conic_rows.push((i, 1.0));
                }
                if matches!(kind, RowKind::Lower | RowKind::Both) {
                    self.conic_rows.push((i, -1.0));
                }
            }
        }
        self.fill_values(problem);
        solution.point.resize(n, 0.0);
        solution.multipliers.clear();
        solution.multipliers.resize(problem.rows, 0.0);
        if same {
            if let Some(solver) = self.solver.as_mut() {
                let ok = solver.update_P(&self.p_values).is_ok()
                    && solver.update_q(&self.q).is_ok()
                    && solver.update_A(&self.a_values).is_ok()
                    && solver.update_b(&self.b).is_ok();
                if !ok {
                    self.solver = None;
                }
            }
        } else {
            self.solver = None;
        }
        if self.solver.is_none() {
            self.solver = self.build(n, settings);
        }
        let Some(solver) = self.solver.as_mut() else {
            solution.status = QpStatus::NumericalFailure;
            solution.objective = f64::NAN;
            solution.iterations = 0;
            return;
        };
        solver.solve();
        let result = &solver.solution;
        solution.status = match result.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::Unbounded
            }
            SolverStatus::MaxIterations => QpStatus::MaxIterations,
            SolverStatus::MaxTime => QpStatus::MaxTime,
            // Reduced accuracy and lack of progress: not an optimum to apply, kept apart.
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::InsufficientProgress => QpStatus::InsufficientProgress,
            _ => QpStatus::NumericalFailure,
        };
        solution.iterations = result.iterations as usize;
        solution.point.copy_from_slice(&result.x);
        for ((row, sign), z) in self.conic_rows.iter().zip(&result.z) {
            solution.multipliers[*row] += sign * z;
        }
        solution.objective = problem.objective(&solution.point);
        if solution.status == QpStatus::Solved && settings.polish {
            polish(problem, settings, solution);
        }
    }

    fn fill_values(&mut self, problem: &QpProblem) {
        let n = problem.variables;
        self.p_values.clear();
        for col in 0..n {
            for row in 0..=col {
                self.p_values.push(problem.h(row, col));
            }
        }
        self.q.clear();
        self.q.extend_from_slice(&problem.linear);
        let rows = self.conic_rows.len();
        self.a_values.clear();
        for col in 0..n {
            for &(row, sign) in &self.conic_rows {
                self.a_values
                    .push(sign * problem.constraints[row * n + col]);
            }
        }
        self.b.clear();
        for &(row, sign) in &self.conic_rows {
            let bound = if sign > 0.0 {
                match self.kinds[row] {
                    RowKind::Equality => 0.5 * (problem.lower[row] + problem.upper[row]),
                    _ => problem.upper[row],
                }
            } else {
                -problem.lower[row]
            };
            self.b.push(bound);
        }
        debug_assert_eq!(self.a_values.len(), rows * n);
    }

    fn build(&self, n: usize, settings: &QpSettings) -> Option<DefaultSolver<f64>> {
        let rows = self.conic_rows.len();
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::with_capacity(n * (n + 1) / 2);
        colptr.push(0);
        for col in 0..n {
            rowval.extend(0..=col);
            colptr.push(rowval.len());
        }
        let p = CscMatrix::new(n, n, colptr, rowval, self.p_values.clone());
        let colptr: Vec<usize> = (0..=n).map(|c| c * rows).collect();
        let rowval: Vec<usize> = (0..n).flat_map(|_| 0..rows).collect();
        let a = CscMatrix::new(rows, n, colptr, rowval, self.a_values.clone());
        let equalities = self
            .kinds
            .iter()
            .filter(|k| **k == RowKind::Equality)
            .count();
        let mut cones = Vec::new();
        if equalities > 0 {
            cones.push(SupportedConeT::ZeroConeT(equalities));
        }
        if rows > equalities {
            cones.push(SupportedConeT::NonnegativeConeT(rows - equalities));
        }
        let clarabel_settings = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_iter: u32::try_from(settings.max_iterations).unwrap_or(u32::MAX),
            tol_gap_abs: CLARABEL_TOLERANCE,
            tol_gap_rel: CLARABEL_TOLERANCE,
            tol_feas: CLARABEL_TOLERANCE,
            tol_ktratio: 1e-8,
            time_limit: settings.time_limit.unwrap_or(f64::INFINITY),
            ..DefaultSettings::default()
        };
        DefaultSolver::new(&p, &self.q, &a, &self.b, &cones, clarabel_settings).ok()
    }

    /// Drops the cached solver.
    pub(crate) fn clear(&mut self) {
        self.solver = None;
    }
}
