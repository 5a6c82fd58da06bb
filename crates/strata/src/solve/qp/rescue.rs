//! Rescue of a failed dense solve: retry with more regularisation, then with Clarabel.
//!
//! The dense active-set backend needs `H` positive definite and a well-conditioned active set.
//! MPC with zero move weights and a long control horizon gives a nearly singular `H`
//! (`GᵀG` of rank ≤ number of outputs × N2), and the dense backend may then stop with
//! `not_convex`, `numerical_failure` or its iteration cap. Before giving up, the solver retries
//! with a diagonal shift of `H` of increasing size (relative to its largest diagonal entry, as
//! [`QpSettings::regularisation`](super::QpSettings::regularisation)), then with the
//! interior-point backend, which accepts a semidefinite `H`.

use std::time::Instant;

use super::problem::{QpError, QpProblem, QpSolution, QpStatus};
use super::solver::{QpBackend, QpSolver};

/// Relative diagonal shifts tried in turn after a dense failure (1e-8, 1e-6, 1e-4 of the
/// largest diagonal entry of `H`); each changes the minimiser by at most about that fraction
/// of the curvature, far below the tolerances of the controllers.
pub const RESCUE_REGULARISATIONS: [f64; 3] = [1e-8, 1e-6, 1e-4];

/// Which attempt produced a solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum QpRescue {
    /// The first solve (no rescue needed, or no rescue applicable).
    #[default]
    None,
    /// The dense backend with the `k`-th (0-based) shift of [`RESCUE_REGULARISATIONS`].
    Regularised(usize),
    /// The Clarabel backend after every dense attempt failed (not tried when `H` is still
    /// not positive definite with the largest shift: the QP is not convex).
    Clarabel,
    /// Every attempt failed; the solution is the last attempt's (Clarabel's).
    Failed,
}

impl QpRescue {
    /// The code of the `qp_rescue` diagnostic: 0 none, 1–3 the regularisations 1e-8, 1e-6,
    /// 1e-4, 4 Clarabel, 5 every rescue failed.
    pub fn code(self) -> usize {
        match self {
            Self::None => 0,
            Self::Regularised(k) => k + 1,
            Self::Clarabel => RESCUE_REGULARISATIONS.len() + 1,
            Self::Failed => RESCUE_REGULARISATIONS.len() + 2,
        }
    }
}

/// Whether a dense solve ended in a way that another attempt may repair (infeasibility and
/// time limits are answers, not breakdowns).
pub fn rescuable(status: QpStatus) -> bool {
    matches!(
        status,
        QpStatus::NotConvex | QpStatus::NumericalFailure | QpStatus::MaxIterations
    )
}

impl QpSolver {
    /// [`solve_until`](Self::solve_until), and when the dense backend ends with
    /// `not_convex`, `numerical_failure` or `max_iterations`: the dense backend again with the
    /// shifts of [`RESCUE_REGULARISATIONS`] added to the configured regularisation, then
    /// Clarabel — unless the largest shift still leaves `H` indefinite (status `not_convex`,
    /// rescue [`QpRescue::Failed`]). Returns the solution and which attempt produced it. Without a failure this
    /// is exactly [`solve_until`](Self::solve_until) (no allocation); a Clarabel rescue
    /// builds its solver.
    pub fn solve_with_rescue(
        &mut self,
        problem: &QpProblem,
        deadline: Option<Instant>,
    ) -> Result<(&QpSolution, QpRescue), QpError> {
        let first = self.solve_until(problem, deadline)?.status;
        if self.backend_for(problem.variables) == QpBackend::Clarabel || !rescuable(first) {
            return Ok((&self.solution, QpRescue::None));
        }
        for (k, &shift) in RESCUE_REGULARISATIONS.iter().enumerate() {
            if deadline.is_some_and(|t| Instant::now() >= t) {
                return Ok((&self.solution, QpRescue::Failed));
            }
            let mut settings = self.settings;
            settings.regularisation += shift;
            self.dense.clear_warm_start();
            self.dense
                .solve(problem, &settings, deadline, &mut self.solution);
            if !rescuable(self.solution.status) {
                return Ok((&self.solution, QpRescue::Regularised(k)));
            }
        }
        // Still not positive definite with the largest shift: H has an eigenvalue below
        // −1e-4 of its largest diagonal entry, the QP is not convex, and an interior-point
        // solver would return a stationary point, not the minimum.
        if self.solution.status == QpStatus::NotConvex {
            return Ok((&self.solution, QpRescue::Failed));
        }
        self.dense.clear_warm_start();
        self.clarabel
            .solve(problem, &self.settings, &mut self.solution);
        let rescue = if rescuable(self.solution.status)
            || self.solution.status == QpStatus::InsufficientProgress
            || self.solution.status == QpStatus::AlmostSolved
        {
            QpRescue::Failed
        } else {
            QpRescue::Clarabel
        };
        Ok((&self.solution, rescue))
    }
}
