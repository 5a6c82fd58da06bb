//! The QP solver type: one workspace, a backend chosen by size or by hand.

use std::time::Instant;

use super::active_set::ActiveSetSolver;
use super::clarabel_backend::ClarabelBackend;
use super::problem::{QpError, QpProblem, QpSettings, QpSolution};

/// Largest number of variables the automatic choice hands to the dense active-set solver.
/// Its cost grows like n³ per active-set change while Clarabel's fixed overhead (about
/// 20–130 µs per solve on small problems) dominates well beyond the sizes of MPC with short
/// horizons.
pub const DENSE_VARIABLE_LIMIT: usize = 60;

/// Which solver runs a QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum QpBackend {
    /// The dense active-set solver up to [`DENSE_VARIABLE_LIMIT`] variables, Clarabel above.
    #[default]
    Automatic,
    /// Always the dense dual active-set solver (Goldfarb–Idnani); `H` must be positive
    /// definite.
    ActiveSet,
    /// Always Clarabel (interior point; `H` may be semidefinite).
    Clarabel,
}

impl QpBackend {
    /// Name used in settings files: `automatic`, `active_set`, `clarabel`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Automatic => "automatic",
            Self::ActiveSet => "active_set",
            Self::Clarabel => "clarabel",
        }
    }

    /// Parses [`as_str`](Self::as_str) names.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Automatic, Self::ActiveSet, Self::Clarabel]
            .into_iter()
            .find(|b| b.as_str() == name)
    }
}

/// Solves a sequence of QPs, reusing allocations, the previous active set (dense backend)
/// and the built Clarabel solver (same structure: data updated in place). A clone keeps the
/// warm start of the dense backend and builds its own Clarabel solver.
#[derive(Debug, Clone)]
pub struct QpSolver {
    pub(super) settings: QpSettings,
    backend: QpBackend,
    pub(super) dense: ActiveSetSolver,
    pub(super) clarabel: ClarabelBackend,
    pub(super) solution: QpSolution,
}

impl Default for QpSolver {
    fn default() -> Self {
        Self {
            settings: QpSettings::default(),
            backend: QpBackend::Automatic,
            dense: ActiveSetSolver::default(),
            clarabel: ClarabelBackend::default(),
            solution: QpSolution::new(0, 0),
        }
    }
}

impl QpSolver {
    /// A solver with the given settings and backend choice.
    pub fn new(settings: QpSettings, backend: QpBackend) -> Result<Self, QpError> {
        settings.validate()?;
        Ok(Self {
            settings,
            backend,
            dense: ActiveSetSolver::default(),
            clarabel: ClarabelBackend::default(),
            solution: QpSolution::new(0, 0),
        })
    }

    /// The backend that runs a problem with `variables` variables.
    pub fn backend_for(&self, variables: usize) -> QpBackend {
        match self.backend {
            QpBackend::Automatic if variables <= DENSE_VARIABLE_LIMIT => QpBackend::ActiveSet,
            QpBackend::Automatic => QpBackend::Clarabel,
            chosen => chosen,
        }
    }

    /// Settings in use.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// Solves `problem`. The returned solution carries a [`QpStatus`](super::QpStatus); an
    /// `Err` means the data itself is invalid (sizes, non-finite entries, `l > u`).
    pub fn solve(&mut self, problem: &QpProblem) -> Result<&QpSolution, QpError> {
        self.solve_until(problem, None)
    }

    /// [`solve`](Self::solve) that stops at `deadline` with [`QpStatus::MaxTime`](super::QpStatus::MaxTime)
    /// (dense backend; Clarabel uses [`QpSettings::time_limit`]).
    pub fn solve_until(
        &mut self,
        problem: &QpProblem,
        deadline: Option<Instant>,
    ) -> Result<&QpSolution, QpError> {
        problem.validate()?;
        match self.backend_for(problem.variables) {
            QpBackend::Clarabel => self
                .clarabel
                .solve(problem, &self.settings, &mut self.solution),
            _ => self
                .dense
                .solve(problem, &self.settings, deadline, &mut self.solution),
        }
        Ok(&self.solution)
    }

    /// Reserves the dense backend's buffers for problems of up to `variables` variables and
    /// `rows` rows, so that solving them allocates nothing (the Clarabel backend allocates
    /// when the structure changes).
    pub fn reserve(&mut self, variables: usize, rows: usize) {
        self.dense.reserve(variables, rows);
        self.solution.point.reserve(variables);
        self.solution.multipliers.reserve(rows);
    }

    /// Factorises `problem`'s Hessian ahead of its solve (dense backend; Clarabel factorises
    /// inside its solve): a later solve of a problem with the same `H`, bit for bit, starts
    /// from this factor. The preparation phase of a real-time iteration.
    pub fn prepare(&mut self, problem: &QpProblem) {
        // Not validated here: the solve validates, and a non-finite H fails the factorisation.
        if self.backend_for(problem.variables) != QpBackend::Clarabel
            && problem.hessian.len() >= problem.variables * problem.variables
        {
            self.dense.prefactorise(problem, &self.settings);
        }
    }

    /// Forgets warm-start information and the cached Clarabel solver.
    pub fn reset(&mut self) {
        self.dense.clear_warm_start();
        self.clarabel.clear();
    }
}
