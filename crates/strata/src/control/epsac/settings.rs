//! Settings of the nonlinear EPSAC controller.

use crate::error::ControlError;
use crate::estimate::DisturbanceFilter;
use crate::model::ModelInfo;
use crate::problem::TrackingCost;
use crate::solve::qp::{QpBackend, QpSettings};

/// How the matrix `G` of `Y = Ȳ + G·U` is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SensitivityMethod {
    /// Linearise once per sample about the current model state and the first base input
    /// (LTI); the fixed point of the iteration is then only approximately optimal.
    Lti,
    /// Linearise along the base trajectory, one model per future instant (LTV); `G` is the
    /// exact sensitivity of the base response, as in the study's CSTR experiment. The
    /// products `A_k·S_k + B_k·E_k` are propagated through the integrator with vector dual
    /// numbers ([`DiscreteModel::step_tangents`](crate::model::DiscreteModel::step_tangents)),
    /// all `Nu·m` columns at once, without forming `A_k`, `B_k`.
    #[default]
    Ltv,
    /// LTV with the products `A_k·S_k + B_k·E_k` taken by forward differences of the model
    /// along the base trajectory (`Nu·m` extra model steps per sample); agrees with
    /// [`SensitivityMethod::Ltv`] to about the perturbation step. For models without exact
    /// derivatives; with the built-in plants the exact `Ltv` is as fast or faster.
    LtvDirectional,
    /// Perturb the nonlinear model, one extra simulation per column of `G` (De Keyser's
    /// original; forward differences).
    Perturbation,
}

impl SensitivityMethod {
    /// Name used in settings files: `lti`, `ltv`, `perturbation`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Lti => "lti",
            Self::Ltv => "ltv",
            Self::LtvDirectional => "ltv_directional",
            Self::Perturbation => "perturbation",
        }
    }

    /// Parses [`as_str`](Self::as_str) names.
    pub fn from_name(name: &str) -> Option<Self> {
        [
            Self::Lti,
            Self::Ltv,
            Self::LtvDirectional,
            Self::Perturbation,
        ]
        .into_iter()
        .find(|m| m.as_str() == name)
    }
}

/// Settings of [`EpsacController`](super::EpsacController).
#[derive(Debug, Clone, PartialEq)]
pub struct EpsacSettings {
    /// Horizons `N1, N2, Nu`, weights `γ, λ` and input scaling.
    pub cost: TrackingCost,
    /// How `G` is built.
    pub sensitivity: SensitivityMethod,
    /// Cap on EPSAC iterations (base response, `G`, QP) per sample; 1 gives linear EPSAC
    /// around the shifted previous plan.
    pub max_iterations: usize,
    /// The iteration stops when `Σ (δu_i/s_i)² < ε` over the optimised moves (scaled inputs,
    /// see [`TrackingCost::input_scaling`]).
    pub tolerance: f64,
    /// Weight `ρ` of the squared output-bound slack `s`: output bounds are softened as
    /// `y_min − s ≤ y ≤ y_max + s`, `s ≥ 0` (one slack per bounded output, in output units),
    /// so an unreachable output bound never makes the QP infeasible.
    pub slack_weight: f64,
    /// Weight of the linear slack term (makes the penalty exact for small violations).
    pub slack_linear_weight: f64,
    /// Relative size of the input perturbation of [`SensitivityMethod::Perturbation`] and
    /// [`SensitivityMethod::LtvDirectional`], times the input scale.
    pub perturbation_step: f64,
    /// Added to the diagonal of the move block of the QP Hessian, relative to its largest
    /// diagonal entry: with `λ = 0` (the study's CSTR) `H = GᵀΓG` may be nearly singular.
    pub hessian_regularisation: f64,
    /// Disturbance model `C/D`.
    pub disturbance: DisturbanceFilter,
    /// QP backend.
    pub qp_backend: QpBackend,
    /// QP settings.
    pub qp: QpSettings,
}

impl Default for EpsacSettings {
    fn default() -> Self {
        Self {
            cost: TrackingCost::default(),
            sensitivity: SensitivityMethod::Ltv,
            max_iterations: 10,
            tolerance: 1e-8,
            slack_weight: 1e6,
            slack_linear_weight: 1e3,
            perturbation_step: 1e-6,
            hessian_regularisation: 1e-9,
            disturbance: DisturbanceFilter::Integrating,
            qp_backend: QpBackend::Automatic,
            qp: QpSettings::default(),
        }
    }
}

fn invalid(field: &str, value: impl ToString, accepted: &str) -> ControlError {
    ControlError::InvalidSetting {
        field: field.to_string(),
        value: value.to_string(),
        accepted: accepted.to_string(),
    }
}

impl EpsacSettings {
    /// Checks every field against the model's dimensions.
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ControlError> {
        self.cost.validate(info)?;
        if self.max_iterations < 1 {
            return Err(invalid(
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
                return Err(invalid(field, v, "a finite number > 0"));
            }
        }
        let non_negative = [
            ("hessian_regularisation", self.hessian_regularisation),
            ("slack_weight", self.slack_weight),
            ("slack_linear_weight", self.slack_linear_weight),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(field, v, "a finite number ≥ 0"));
            }
        }
        if self.slack_weight <= 0.0 {
            return Err(invalid(
                "slack_weight",
                self.slack_weight,
                "a finite number > 0 (the slack must have a positive quadratic weight)",
            ));
        }
        self.disturbance.validate()?;
        self.qp.validate().map_err(|e| match e {
            crate::solve::qp::QpError::InvalidSetting {
                field,
                value,
                accepted,
            } => invalid(&format!("qp.{field}"), value, accepted),
            other => invalid("qp", other, "valid QP settings"),
        })
    }
}
