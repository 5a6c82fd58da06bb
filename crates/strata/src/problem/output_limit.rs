//! Whether an output bound is hard or soft (acados' `idxsh`: which constraints get slacks).

use crate::error::ControlError;

/// Default quadratic weight `ρ` of a soft output bound's slack.
pub const DEFAULT_SOFT_QUADRATIC: f64 = 1e6;
/// Default linear weight of a soft output bound's slack.
pub const DEFAULT_SOFT_LINEAR: f64 = 1e3;

/// How the bounds `y_min ≤ y ≤ y_max` of one output are treated by the controllers.
///
/// - EPSAC: a hard bound is a constraint row of the QP (an unreachable one makes the QP
///   infeasible and the fallback input is applied); a soft bound gets a slack `s ≥ 0`,
///   `y_min − s ≤ y ≤ y_max + s`, with the cost `ρ·s² + ρ₁·s` (one slack per output).
/// - LMGA / PSMGA: a hard bound is a lethal penalty on the predictions (an individual whose
///   prediction leaves it dies); a soft bound is not looked at by the GA — a priority is the
///   GA's way of weighting a soft limit, so write it as a range goal in its level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutputLimit {
    /// The bound must hold at every predicted sample.
    Hard,
    /// The bound may be violated at a price.
    Soft {
        /// Weight `ρ > 0` of the squared slack.
        quadratic: f64,
        /// Weight `ρ₁ ≥ 0` of the slack itself (exact penalty for small violations).
        linear: f64,
    },
}

impl Default for OutputLimit {
    /// Soft, `ρ = 1e6`, `ρ₁ = 1e3`: the plain `[low, high]` form of a scenario file.
    fn default() -> Self {
        Self::Soft {
            quadratic: DEFAULT_SOFT_QUADRATIC,
            linear: DEFAULT_SOFT_LINEAR,
        }
    }
}

impl OutputLimit {
    /// Whether the bound is hard.
    pub fn is_hard(&self) -> bool {
        matches!(self, Self::Hard)
    }

    /// Checks the weights (`field` names the output in messages).
    pub fn validate(&self, field: &str) -> Result<(), ControlError> {
        if let Self::Soft { quadratic, linear } = *self {
            if !(quadratic.is_finite() && quadratic > 0.0) {
                return Err(ControlError::InvalidSetting {
                    field: format!("{field}.weight"),
                    value: quadratic.to_string(),
                    accepted: "a finite slack weight > 0".into(),
                });
            }
            if !(linear.is_finite() && linear >= 0.0) {
                return Err(ControlError::InvalidSetting {
                    field: format!("{field}.linear_weight"),
                    value: linear.to_string(),
                    accepted: "a finite linear slack weight ≥ 0".into(),
                });
            }
        }
        Ok(())
    }
}
