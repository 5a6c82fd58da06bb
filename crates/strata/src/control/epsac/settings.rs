//! Settings of the nonlinear EPSAC controller: the algorithm's knobs only (the problem —
//! horizons, weights, bounds and their softness — is a
//! [`ControlProblem`](crate::problem::ControlProblem)).

use std::time::Duration;

use crate::error::ControlError;
use crate::model::ModelInfo;
use crate::problem::Bounds;
use crate::solve::qp::{QpBackend, QpSettings};

pub use crate::predict::SensitivityMethod;

/// Settings of [`EpsacController`](super::EpsacController).
#[derive(Debug, Clone, PartialEq)]
pub struct EpsacSettings {
    /// How `G` is built.
    pub sensitivity: SensitivityMethod,
    /// Cap on EPSAC iterations (base response, `G`, QP) per sample; 1 gives linear EPSAC
    /// around the shifted previous plan.
    pub max_iterations: usize,
    /// The iteration stops when `Σ (δu_i/s_i)² < ε` over the optimised moves (scaled inputs,
    /// see [`input_scaling`](Self::input_scaling)).
    pub tolerance: f64,
    /// Relative size `ε` of the input perturbation of [`SensitivityMethod::Perturbation`] and
    /// [`SensitivityMethod::LtvDirectional`]: `h = ε·max(s, |u|)` (the one perturbation rule,
    /// [`perturbation_steps`](crate::predict::perturbation_steps)).
    pub perturbation_step: f64,
    /// Added to the diagonal of the move block of the QP Hessian, relative to its largest
    /// diagonal entry: with `λ = 0` (the study's CSTR) `H = GᵀΓG` may be nearly singular.
    pub hessian_regularisation: f64,
    /// Scale `s_i > 0` of each input (conditioning): the QP works with `δu_i / s_i`, so that
    /// inputs of very different magnitude (the CSTR's `V̇/V_R` and `Q̇_K` differ by about 1e5)
    /// give a well-conditioned QP. Empty: the width of the input bounds where finite, else 1.
    pub input_scaling: Vec<f64>,
    /// QP backend.
    pub qp_backend: QpBackend,
    /// QP settings.
    pub qp: QpSettings,
    /// Time budget of one step: no new iteration starts once it has run out, and the dense
    /// QP stops at it; the last iterate is applied with status `out_of_time`. Default `None`
    /// (no budget: a budget makes results depend on the machine).
    pub max_duration: Option<Duration>,
}

impl Default for EpsacSettings {
    fn default() -> Self {
        Self {
            sensitivity: SensitivityMethod::Ltv,
            max_iterations: 10,
            tolerance: 1e-8,
            perturbation_step: 1e-6,
            hessian_regularisation: 1e-9,
            input_scaling: Vec::new(),
            qp_backend: QpBackend::Automatic,
            qp: QpSettings::default(),
            max_duration: None,
        }
    }
}

impl EpsacSettings {
    /// Checks every field against the model's dimensions.
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ControlError> {
        if self.max_iterations < 1 {
            return Err(ControlError::invalid(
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
                return Err(ControlError::invalid(field, v, "a finite number > 0"));
            }
        }
        crate::control::tracking_setup::validate_common_settings(
            info,
            self.hessian_regularisation,
            &self.input_scaling,
            self.max_duration,
            &self.qp,
        )
    }

    /// The input scales `s_i` in use with these bounds.
    pub fn input_scales(&self, bounds: &Bounds) -> Vec<f64> {
        crate::solve::input_scales(&self.input_scaling, bounds)
    }
}
