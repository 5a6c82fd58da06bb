//! Settings of the nonlinear EPSAC controller: the algorithm's knobs only (the problem —
//! horizons, weights, bounds and their softness — is a
//! [`ControlProblem`](crate::problem::ControlProblem)).

use serde::Deserialize;

use crate::control::TrackingQpSettings;
use crate::control::settings_data::as_u64;
use crate::error::ControlError;
use crate::model::ModelInfo;
use crate::problem::Bounds;
use crate::solve::{LevelSolver, PriorityTolerance};

pub use crate::predict::SensitivityMethod;

/// Settings of [`EpsacController`](super::EpsacController), as data: every field optional in a
/// file (`#[serde(default)]`, the values below), an unknown key refused. The
/// [`tracking`](Self::tracking) settings are written beside these keys in the same flat table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpsacSettings {
    /// How `G` is built (default the LTV sensitivities).
    pub sensitivity: SensitivityMethod,
    /// Cap on EPSAC iterations (base response, `G`, QP) per sample; 1 gives linear EPSAC
    /// around the shifted previous plan.
    pub max_iterations: usize,
    /// The iteration stops when `Σ (δu_i/s_i)² < ε` over the optimised moves (scaled inputs,
    /// see [`TrackingQpSettings::input_scaling`]).
    pub tolerance: f64,
    /// Relative size `ε` of the input perturbation of [`SensitivityMethod::Perturbation`] and
    /// [`SensitivityMethod::LtvDirectional`]: `h = ε·max(s, |u|)` (the one perturbation rule,
    /// [`perturbation_steps`](crate::predict::perturbation_steps)).
    pub perturbation_step: f64,
    /// With prioritised goals: how much a lower level may cost a higher one's optimum
    /// (`priority_tolerance = { relative = 1e-6, absolute = 1e-6 }`), see
    /// [`PriorityTolerance`].
    pub priority_tolerance: PriorityTolerance,
    /// With prioritised goals: how each level is minimised (`level_solver = "automatic"`:
    /// exactly over one decision where the plan has one, by its QP otherwise; `"qp"`: always
    /// the QP), see [`LevelSolver`].
    pub level_solver: LevelSolver,
    /// The tracking QP's regularisation, input scales, backend and time budget (shared with
    /// NMPC).
    #[serde(skip)]
    pub tracking: TrackingQpSettings,
}

impl Default for EpsacSettings {
    fn default() -> Self {
        Self {
            sensitivity: SensitivityMethod::Ltv,
            max_iterations: 10,
            tolerance: 1e-8,
            perturbation_step: 1e-6,
            priority_tolerance: PriorityTolerance::default(),
            level_solver: LevelSolver::Automatic,
            tracking: TrackingQpSettings::default(),
        }
    }
}

impl EpsacSettings {
    /// Every problem of these settings for a model with `info`, in the order of the fields.
    pub fn problems(&self, info: &ModelInfo) -> Vec<ControlError> {
        let mut problems = Vec::new();
        if self.max_iterations < 1 {
            problems.push(ControlError::invalid(
                "max_iterations",
                self.max_iterations,
                "an integer ≥ 1",
            ));
        }
        let positive = [
            ("tolerance", self.tolerance),
            ("perturbation_step", self.perturbation_step),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                problems.push(ControlError::invalid(field, v, "a finite number > 0"));
            }
        }
        problems.extend(self.priority_tolerance.problems("priority_tolerance"));
        problems.extend(self.tracking.problems(info));
        problems
    }

    /// Checks every field against the model's dimensions; the error holds every problem.
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ControlError> {
        ControlError::from_problems(self.problems(info))
    }

    /// The input scales `s_i` in use with these bounds.
    pub fn input_scales(&self, bounds: &Bounds) -> Vec<f64> {
        self.tracking.input_scales(bounds)
    }

    /// Model predictions per step, for the work estimate of a run: each iteration one base
    /// response and one response per decision of the plan (`decisions` of them) for `G`.
    pub fn work_estimate(&self, decisions: usize) -> u64 {
        as_u64(self.max_iterations).saturating_mul(as_u64(decisions).saturating_add(1))
    }
}
