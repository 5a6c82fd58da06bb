//! The QP data, its settings, its solution and its status.

use thiserror::Error;

use crate::model::all_finite;

/// A convex quadratic program in `n` variables with `m` two-sided linear constraint rows:
///
/// ```text
/// min ½·UᵀHU + fᵀU   subject to   l ≤ M·U ≤ u
/// ```
///
/// Matrices are dense and row-major. An infinite `l_i` or `u_i` drops that side of row `i`;
/// `l_i = u_i` makes row `i` an equality.
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    /// Number of variables `n`.
    pub variables: usize,
    /// Number of constraint rows `m`.
    pub rows: usize,
    /// Hessian `H` (n×n, symmetric positive semidefinite; positive definite for the dense
    /// active-set backend), row-major.
    pub hessian: Vec<f64>,
    /// Linear term `f` (n).
    pub linear: Vec<f64>,
    /// Constraint matrix `M` (m×n), row-major.
    pub constraints: Vec<f64>,
    /// Lower bounds `l` (m), `−∞` allowed.
    pub lower: Vec<f64>,
    /// Upper bounds `u` (m), `+∞` allowed.
    pub upper: Vec<f64>,
}

impl QpProblem {
    /// A problem of the given size with `H = 0`, `f = 0`, `M = 0` and unbounded rows.
    pub fn new(variables: usize, rows: usize) -> Self {
        Self {
            variables,
            rows,
            hessian: vec![0.0; variables * variables],
            linear: vec![0.0; variables],
            constraints: vec![0.0; rows * variables],
            lower: vec![f64::NEG_INFINITY; rows],
            upper: vec![f64::INFINITY; rows],
        }
    }

    /// Resizes to `variables × rows`, resetting every entry as in [`QpProblem::new`], reusing
    /// the allocations.
    pub fn reset(&mut self, variables: usize, rows: usize) {
        self.variables = variables;
        self.rows = rows;
        let fill = |v: &mut Vec<f64>, len: usize, value: f64| {
            v.clear();
            v.resize(len, value);
        };
        fill(&mut self.hessian, variables * variables, 0.0);
        fill(&mut self.linear, variables, 0.0);
        fill(&mut self.constraints, rows * variables, 0.0);
        fill(&mut self.lower, rows, f64::NEG_INFINITY);
        fill(&mut self.upper, rows, f64::INFINITY);
    }

    /// `H[i][j]`.
    pub fn h(&self, i: usize, j: usize) -> f64 {
        self.hessian[i * self.variables + j]
    }

    /// Row `i` of `M`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.constraints[i * self.variables..(i + 1) * self.variables]
    }

    /// Objective `½UᵀHU + fᵀU` at `point`.
    pub fn objective(&self, point: &[f64]) -> f64 {
        let n = self.variables;
        let mut value = 0.0;
        for (i, row) in self.hessian.chunks_exact(n).take(n).enumerate() {
            let hx: f64 = row.iter().zip(point).map(|(h, x)| h * x).sum();
            value += point[i] * (0.5 * hx + self.linear[i]);
        }
        value
    }

    /// Largest violation `max(l − M·U, M·U − u, 0)` over the rows at `point`.
    pub fn max_violation(&self, point: &[f64]) -> f64 {
        (0..self.rows)
            .map(|i| {
                let v: f64 = self.row(i).iter().zip(point).map(|(a, b)| a * b).sum();
                (self.lower[i] - v).max(v - self.upper[i]).max(0.0)
            })
            .fold(0.0, f64::max)
    }

    /// Checks sizes, finiteness, symmetry of `H` and `l ≤ u`.
    pub fn validate(&self) -> Result<(), QpError> {
        let (n, m) = (self.variables, self.rows);
        let sizes = [
            ("hessian", self.hessian.len(), n * n),
            ("linear", self.linear.len(), n),
            ("constraints", self.constraints.len(), m * n),
            ("lower", self.lower.len(), m),
            ("upper", self.upper.len(), m),
        ];
        for (what, found, expected) in sizes {
            if found != expected {
                return Err(QpError::DimensionMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        let finite = [
            ("hessian", &self.hessian),
            ("linear", &self.linear),
            ("constraints", &self.constraints),
        ];
        for (what, values) in finite {
            // The position only on a failure.
            if !all_finite(values)
                && let Some(index) = values.iter().position(|v| !v.is_finite())
            {
                return Err(QpError::NonFinite { what, index });
            }
        }
        for i in 0..m {
            let (l, u) = (self.lower[i], self.upper[i]);
            if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                return Err(QpError::InvalidBounds {
                    row: i,
                    lower: l,
                    upper: u,
                });
            }
        }
        for i in 0..n {
            for j in 0..i {
                let (a, b) = (self.hessian[i * n + j], self.hessian[j * n + i]);
                if (a - b).abs() > SYMMETRY_TOLERANCE * (1.0 + a.abs().max(b.abs())) {
                    return Err(QpError::NotSymmetric { row: i, column: j });
                }
            }
        }
        Ok(())
    }
}

/// Relative tolerance of the symmetry check of `H` (rounding of sums like `GᵀG` stays far
/// below it).
const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// Settings shared by both backends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSettings {
    /// Cap on active-set changes (dense backend) or interior-point iterations (Clarabel).
    pub max_iterations: usize,
    /// A constraint counts as violated when it is violated by more than this, relative to
    /// `1 + |bound|`.
    pub feasibility_tolerance: f64,
    /// A new constraint normal counts as linearly dependent on the active ones when its part
    /// outside their span is below this fraction of its length (dense backend).
    pub dependence_tolerance: f64,
    /// Added to the diagonal of `H`, relative to its largest diagonal entry (0: none).
    pub regularisation: f64,
    /// Try the previous solve's active set first (dense backend).
    pub warm_start: bool,
    /// Polish Clarabel's solution: solve the equality-constrained QP on the active set it
    /// identified and keep that point when it is feasible with correctly signed multipliers.
    pub polish: bool,
    /// Time limit of one Clarabel solve in seconds (`None`: none); the dense backend takes a
    /// deadline per solve instead ([`QpSolver::solve_until`](super::QpSolver::solve_until)).
    pub time_limit: Option<f64>,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            feasibility_tolerance: 1e-9,
            dependence_tolerance: 1e-10,
            regularisation: 0.0,
            warm_start: true,
            polish: true,
            time_limit: None,
        }
    }
}

impl QpSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), QpError> {
        let check = |field: &'static str, ok: bool, value: f64, accepted: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(QpError::InvalidSetting {
                    field,
                    value: value.to_string(),
                    accepted,
                })
            }
        };
        check(
            "max_iterations",
            self.max_iterations >= 1,
            self.max_iterations as f64,
            "an integer ≥ 1",
        )?;
        check(
            "feasibility_tolerance",
            self.feasibility_tolerance.is_finite() && self.feasibility_tolerance > 0.0,
            self.feasibility_tolerance,
            "a finite number > 0",
        )?;
        check(
            "dependence_tolerance",
            self.dependence_tolerance.is_finite() && self.dependence_tolerance > 0.0,
            self.dependence_tolerance,
            "a finite number > 0",
        )?;
        check(
            "regularisation",
            self.regularisation.is_finite() && self.regularisation >= 0.0,
            self.regularisation,
            "a finite number ≥ 0",
        )?;
        let limit = self.time_limit.unwrap_or(1.0);
        check(
            "time_limit",
            limit.is_finite() && limit > 0.0,
            limit,
            "a finite number of seconds > 0",
        )
    }
}

/// How a QP solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum QpStatus {
    /// Optimal within the tolerances.
    Solved,
    /// No point satisfies the constraints.
    Infeasible,
    /// The objective is unbounded below on the feasible set (Clarabel only; the dense backend
    /// reports a semidefinite `H` as [`QpStatus::NotConvex`]).
    Unbounded,
    /// Clarabel stopped at reduced accuracy; the point is not applied as an optimum.
    AlmostSolved,
    /// The iteration cap was reached; the solution holds the last iterate.
    MaxIterations,
    /// The time limit or deadline was reached.
    MaxTime,
    /// Clarabel made insufficient progress.
    InsufficientProgress,
    /// `H` is not positive definite (the dense backend needs it strictly).
    NotConvex,
    /// The solver broke down numerically.
    NumericalFailure,
}

impl QpStatus {
    /// The `qp_status` diagnostic of the controllers: 0 solved, 1 almost solved, 2 iteration
    /// cap, 3 time limit, 4 insufficient progress, 5 infeasible, 6 unbounded, 7 not convex,
    /// 8 numerical failure.
    pub fn code(self) -> f64 {
        match self {
            Self::Solved => 0.0,
            Self::AlmostSolved => 1.0,
            Self::MaxIterations => 2.0,
            Self::MaxTime => 3.0,
            Self::InsufficientProgress => 4.0,
            Self::Infeasible => 5.0,
            Self::Unbounded => 6.0,
            Self::NotConvex => 7.0,
            Self::NumericalFailure => 8.0,
        }
    }

    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::Infeasible => "infeasible",
            Self::Unbounded => "unbounded",
            Self::AlmostSolved => "almost_solved",
            Self::MaxIterations => "max_iterations",
            Self::MaxTime => "max_time",
            Self::InsufficientProgress => "insufficient_progress",
            Self::NotConvex => "not_convex",
            Self::NumericalFailure => "numerical_failure",
        }
    }
}

/// The result of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// How the solve ended; `point` is an optimum only for [`QpStatus::Solved`].
    pub status: QpStatus,
    /// The point `U` found.
    pub point: Vec<f64>,
    /// Row multipliers `y` with `H·U + f + Mᵀ·y = 0`: `y_i > 0` when the upper side of row `i`
    /// is active, `y_i < 0` when the lower side is.
    pub multipliers: Vec<f64>,
    /// Objective value at `point`.
    pub objective: f64,
    /// Iterations (active-set changes or interior-point iterations).
    pub iterations: usize,
}

impl QpSolution {
    /// An empty solution of the given size.
    pub fn new(variables: usize, rows: usize) -> Self {
        Self {
            status: QpStatus::NumericalFailure,
            point: vec![0.0; variables],
            multipliers: vec![0.0; rows],
            objective: f64::NAN,
            iterations: 0,
        }
    }
}

/// A QP that cannot be handed to a solver (the data, not the numerics, is wrong).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum QpError {
    /// A vector or matrix of the wrong size.
    #[error("QP `{what}` has {found} entries, expected {expected}")]
    DimensionMismatch {
        /// Which part.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A non-finite entry in `H`, `f` or `M`.
    #[error("QP `{what}` has a non-finite entry at index {index}")]
    NonFinite {
        /// Which part.
        what: &'static str,
        /// Flat index of the entry.
        index: usize,
    },
    /// `l_i > u_i`, a NaN bound, `l_i = +∞` or `u_i = −∞`.
    #[error("QP row {row} has bounds [{lower}, {upper}]; accepted: lower ≤ upper, no NaN")]
    InvalidBounds {
        /// Row index.
        row: usize,
        /// `l_i`.
        lower: f64,
        /// `u_i`.
        upper: f64,
    },
    /// `H` is not symmetric.
    #[error("QP hessian is not symmetric at ({row}, {column})")]
    NotSymmetric {
        /// Row.
        row: usize,
        /// Column.
        column: usize,
    },
    /// An invalid setting.
    #[error("QP setting `{field}` = {value} is not accepted; accepted: {accepted}")]
    InvalidSetting {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: String,
        /// What would be accepted.
        accepted: &'static str,
    },
}
