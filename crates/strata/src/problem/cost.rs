//! The quadratic tracking cost of predictive control (eq. 2 of the NMPC-vs-EPSAC study):
//!
//! ```text
//! J = Σ_{k=N1..N2} Σ_i γ_i (w_i(t+k|t) − y_i(t+k|t))²  +  Σ_{k=1..Nu} Σ_i λ_i Δu_i(t+k−1|t)²
//! ```
//! with the moves beyond the control horizon `Nu` zero (the input is held).

use crate::error::ControlError;
use crate::model::ModelInfo;
use crate::problem::Bounds;

/// Horizons, weights and input scaling of the tracking cost.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingCost {
    /// First predicted sample in the cost, `N1 ≥ 1`.
    pub first_sample: usize,
    /// Prediction horizon `N2 ≥ N1` (samples).
    pub prediction_horizon: usize,
    /// Control horizon `Nu`, `1 ≤ Nu ≤ N2`: free moves; the input is held after them.
    pub control_horizon: usize,
    /// Output weights `γ_i ≥ 0`, one per output; empty means `γ_i = 1` (the study's value).
    pub output_weights: Vec<f64>,
    /// Move weights `λ_i ≥ 0`, one per input; empty means `λ_i = 0` (the study's CSTR value).
    pub move_weights: Vec<f64>,
    /// Scale `s_i > 0` of each input: the optimiser works with `δu_i / s_i`, so that inputs of
    /// very different magnitude (the CSTR's `V̇/V_R` and `Q̇_K` differ by about 1e5) give a
    /// well-conditioned QP. Empty: the width of the input bounds where finite, else 1.
    pub input_scaling: Vec<f64>,
}

impl Default for TrackingCost {
    /// `N1 = 1`, `N2 = 10`, `Nu = 2` (the study's robot experiment), `γ = 1`, `λ = 0`.
    fn default() -> Self {
        Self {
            first_sample: 1,
            prediction_horizon: 10,
            control_horizon: 2,
            output_weights: Vec::new(),
            move_weights: Vec::new(),
            input_scaling: Vec::new(),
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

impl TrackingCost {
    /// Checks horizons, weights and scaling against the model's dimensions.
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ControlError> {
        if self.first_sample < 1 {
            return Err(invalid(
                "first_sample",
                self.first_sample,
                "an integer N1 ≥ 1 (y(t) cannot be changed by u(t))",
            ));
        }
        if self.prediction_horizon < self.first_sample {
            return Err(invalid(
                "prediction_horizon",
                self.prediction_horizon,
                &format!("an integer N2 ≥ N1 = {}", self.first_sample),
            ));
        }
        if self.control_horizon < 1 || self.control_horizon > self.prediction_horizon {
            return Err(invalid(
                "control_horizon",
                self.control_horizon,
                &format!(
                    "an integer Nu with 1 ≤ Nu ≤ N2 = {}",
                    self.prediction_horizon
                ),
            ));
        }
        let lists = [
            (
                "output_weights",
                &self.output_weights,
                info.output_dim(),
                true,
            ),
            ("move_weights", &self.move_weights, info.input_dim(), true),
            (
                "input_scaling",
                &self.input_scaling,
                info.input_dim(),
                false,
            ),
        ];
        for (field, values, dim, zero_allowed) in lists {
            if !values.is_empty() && values.len() != dim {
                return Err(ControlError::DimensionMismatch {
                    what: field.into(),
                    expected: dim,
                    found: values.len(),
                });
            }
            for v in values.iter() {
                let ok = v.is_finite() && if zero_allowed { *v >= 0.0 } else { *v > 0.0 };
                if !ok {
                    let accepted = if zero_allowed {
                        "finite numbers ≥ 0"
                    } else {
                        "finite numbers > 0"
                    };
                    return Err(invalid(field, v, accepted));
                }
            }
        }
        Ok(())
    }

    /// Number of predicted samples in the cost, `N2 − N1 + 1`.
    pub fn cost_samples(&self) -> usize {
        self.prediction_horizon + 1 - self.first_sample
    }

    /// `γ_i` of output `i`.
    pub fn output_weight(&self, i: usize) -> f64 {
        self.output_weights.get(i).copied().unwrap_or(1.0)
    }

    /// `λ_i` of input `i`.
    pub fn move_weight(&self, i: usize) -> f64 {
        self.move_weights.get(i).copied().unwrap_or(0.0)
    }

    /// The input scales `s_i` in use with these bounds.
    pub fn input_scales(&self, bounds: &Bounds) -> Vec<f64> {
        if !self.input_scaling.is_empty() {
            return self.input_scaling.clone();
        }
        bounds
            .input
            .iter()
            .map(|b| {
                let width = b.high - b.low;
                if width.is_finite() && width > 0.0 {
                    width
                } else {
                    1.0
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plants::PlantKind;

    #[test]
    fn default_is_valid_and_bad_horizons_name_the_field() {
        let info = PlantKind::Robot.info();
        assert!(TrackingCost::default().validate(&info).is_ok());
        let cases = [
            (
                TrackingCost {
                    first_sample: 0,
                    ..Default::default()
                },
                "first_sample",
            ),
            (
                TrackingCost {
                    control_horizon: 11,
                    ..Default::default()
                },
                "control_horizon",
            ),
            (
                TrackingCost {
                    control_horizon: 0,
                    ..Default::default()
                },
                "control_horizon",
            ),
            (
                TrackingCost {
                    first_sample: 5,
                    prediction_horizon: 4,
                    ..Default::default()
                },
                "prediction_horizon",
            ),
            (
                TrackingCost {
                    move_weights: vec![0.1, -1.0],
                    ..Default::default()
                },
                "move_weights",
            ),
            (
                TrackingCost {
                    output_weights: vec![f64::NAN, 1.0],
                    ..Default::default()
                },
                "output_weights",
            ),
            (
                TrackingCost {
                    input_scaling: vec![0.0, 1.0],
                    ..Default::default()
                },
                "input_scaling",
            ),
        ];
        for (cost, name) in cases {
            match cost.validate(&info) {
                Err(ControlError::InvalidSetting { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: expected an invalid-setting error, got {other:?}"),
            }
        }
    }

    #[test]
    fn scales_come_from_finite_bounds() {
        let info = PlantKind::Cstr.info();
        let mut bounds = Bounds::unbounded(&info);
        bounds.input[0] = crate::problem::Interval {
            low: 3.0,
            high: 35.0,
        };
        let scales = TrackingCost::default().input_scales(&bounds);
        assert!((scales[0] - 32.0).abs() < 1e-12 && (scales[1] - 1.0).abs() < 1e-12);
    }
}
