//! The settings EPSAC and NMPC share: how their tracking QP is regularised, scaled and solved,
//! and the time budget of one step. A scenario file writes them beside the controller's own
//! keys in one flat `[controller]` table; the scenario layer splits the table by these field
//! names.

use std::time::Duration;

use serde::Deserialize;

use crate::error::ControlError;
use crate::model::ModelInfo;
use crate::problem::Bounds;
use crate::solve::qp::{QpBackend, QpError, QpSettings};

/// Settings of the tracking QP of [`EpsacSettings`](super::EpsacSettings) and
/// [`NmpcSettings`](super::NmpcSettings).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingQpSettings {
    /// Added to the diagonal of the move block of the QP Hessian, relative to its largest
    /// diagonal entry: with `λ = 0` (the study's CSTR) `H = GᵀΓG` may be nearly singular.
    pub hessian_regularisation: f64,
    /// Scale `s_i > 0` of each input (conditioning): the QP works with `δu_i / s_i`, so that
    /// inputs of very different magnitude (the CSTR's `V̇/V_R` and `Q̇_K` differ by about 1e5)
    /// give a well-conditioned QP. Empty: the width of the input bounds where finite, else 1.
    pub input_scaling: Vec<f64>,
    /// QP backend (default automatic: dense active set up to
    /// [`DENSE_VARIABLE_LIMIT`](crate::solve::qp::DENSE_VARIABLE_LIMIT) variables, Clarabel above).
    pub qp_backend: QpBackend,
    /// QP settings (not part of the scenario format: always their defaults there).
    #[serde(skip)]
    pub qp: QpSettings,
    /// Time budget of one step, seconds in data: no new iteration starts once it has run out,
    /// and the dense QP stops at it; the last iterate is applied with status `out_of_time`.
    /// Default `None` (no budget: a budget makes results depend on the machine).
    #[serde(deserialize_with = "super::settings_data::seconds")]
    pub max_duration: Option<Duration>,
}

impl Default for TrackingQpSettings {
    fn default() -> Self {
        Self {
            hessian_regularisation: 1e-9,
            input_scaling: Vec::new(),
            qp_backend: QpBackend::Automatic,
            qp: QpSettings::default(),
            max_duration: None,
        }
    }
}

impl TrackingQpSettings {
    /// Every problem of these settings for a model with `info`: the Hessian regularisation
    /// (≥ 0), the input scales (none, or one finite number > 0 per input), the time budget
    /// (> 0 or none) and the QP settings (reported under `qp.`).
    pub fn problems(&self, info: &ModelInfo) -> Vec<ControlError> {
        let mut problems = Vec::new();
        let h = self.hessian_regularisation;
        if !(h.is_finite() && h >= 0.0) {
            problems.push(ControlError::invalid(
                "hessian_regularisation",
                h,
                "a finite number ≥ 0",
            ));
        }
        let scaling = &self.input_scaling;
        if !scaling.is_empty() && scaling.len() != info.input_dim() {
            problems.push(ControlError::DimensionMismatch {
                what: "input_scaling".into(),
                expected: info.input_dim(),
                found: scaling.len(),
            });
        }
        if let Some(v) = scaling.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            problems.push(ControlError::invalid(
                "input_scaling",
                v,
                "finite numbers > 0",
            ));
        }
        if self.max_duration.is_some_and(|d| d.is_zero()) {
            problems.push(ControlError::invalid(
                "max_duration",
                "0 s",
                "a time budget > 0 seconds (or none)",
            ));
        }
        if let Err(e) = self.qp.validate() {
            problems.push(match e {
                QpError::InvalidSetting {
                    field,
                    value,
                    accepted,
                } => ControlError::invalid(format!("qp.{field}"), value, accepted),
                other => ControlError::invalid("qp", other, "valid QP settings"),
            });
        }
        problems
    }

    /// Checks every field against the model's dimensions; the error holds every problem.
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ControlError> {
        ControlError::from_problems(self.problems(info))
    }

    /// The input scales `s_i` in use with these bounds.
    pub fn input_scales(&self, bounds: &Bounds) -> Vec<f64> {
        crate::solve::input_scales(&self.input_scaling, bounds)
    }
}
