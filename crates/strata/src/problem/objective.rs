//! What a control problem asks for: a quadratic tracking objective (eq. 2 of the
//! NMPC-vs-EPSAC study) or prioritised goals (the lexicographic chapter).

use super::{Horizon, Priorities};
use crate::error::ControlError;
use crate::model::ModelInfo;

/// The quadratic tracking objective, SPEC B.1:
///
/// ```text
/// J = Σ_{k=N1..N2} Σ_i γ_i (w_i(t+k|t) − y_i(t+k|t))²  +  Σ_{k=1..Nu} Σ_i λ_i Δu_i(t+k−1|t)²
///     [+ Σ_{k=0..N2−1} Σ_i ρ_i (u_i(t+k|t) − u_ref,i)²]  [+ Σ_i γ_T,i (w_i − y_i(t+N2|t))²]
/// ```
///
/// Outputs without a reference (NaN) do not enter the first term whatever their weight. The
/// move term sums over every planned move (beyond `Nu` they are zero for a control horizon;
/// the stair-like plan moves at every sample).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tracking {
    /// Output weights `γ_i ≥ 0`, one per output; empty means `γ_i = 1` (the study's value).
    pub output_weights: Vec<f64>,
    /// Move weights `λ_i ≥ 0`, one per input; empty means `λ_i = 0` (the study's CSTR value).
    pub move_weights: Vec<f64>,
    /// Input weights `ρ_i ≥ 0` toward [`input_reference`](Self::input_reference); empty: none.
    pub input_weights: Vec<f64>,
    /// Input reference `u_ref` (one per input); needed when any input weight is > 0.
    pub input_reference: Vec<f64>,
    /// Terminal weights `γ_T,i ≥ 0` on the last predicted sample, added to `γ_i` there; empty:
    /// none.
    pub terminal_weights: Vec<f64>,
}

/// The objective of a [`ControlProblem`](super::ControlProblem).
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// Track the references (EPSAC, and the GA on the same cost).
    Tracking(Tracking),
    /// Prioritised goals in levels (LMGA / PSMGA).
    Prioritised(Priorities),
}

impl Objective {
    /// `tracking` or `prioritised`, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Tracking(_) => "tracking",
            Self::Prioritised(_) => "prioritised",
        }
    }
}

impl Tracking {
    /// Checks the weights against the model's dimensions.
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ControlError> {
        let lists = [
            ("output_weights", &self.output_weights, info.output_dim()),
            ("move_weights", &self.move_weights, info.input_dim()),
            ("input_weights", &self.input_weights, info.input_dim()),
            (
                "terminal_weights",
                &self.terminal_weights,
                info.output_dim(),
            ),
        ];
        for (field, values, dim) in lists {
            if !values.is_empty() && values.len() != dim {
                return Err(ControlError::DimensionMismatch {
                    what: field.into(),
                    expected: dim,
                    found: values.len(),
                });
            }
            if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(ControlError::invalid(field, v, "finite numbers ≥ 0"));
            }
        }
        if self.input_weights.iter().any(|w| *w > 0.0) {
            if self.input_reference.len() != info.input_dim() {
                return Err(ControlError::DimensionMismatch {
                    what: "input_reference".into(),
                    expected: info.input_dim(),
                    found: self.input_reference.len(),
                });
            }
            if let Some(v) = self.input_reference.iter().find(|v| !v.is_finite()) {
                return Err(ControlError::invalid(
                    "input_reference",
                    v,
                    "finite numbers",
                ));
            }
        }
        Ok(())
    }

    /// `γ_i` of output `i`.
    pub fn output_weight(&self, i: usize) -> f64 {
        self.output_weights.get(i).copied().unwrap_or(1.0)
    }

    /// `λ_i` of input `i`.
    pub fn move_weight(&self, i: usize) -> f64 {
        self.move_weights.get(i).copied().unwrap_or(0.0)
    }

    /// `ρ_i` of input `i`.
    pub fn input_weight(&self, i: usize) -> f64 {
        self.input_weights.get(i).copied().unwrap_or(0.0)
    }

    /// `γ_T,i` of output `i`.
    pub fn terminal_weight(&self, i: usize) -> f64 {
        self.terminal_weights.get(i).copied().unwrap_or(0.0)
    }

    /// `J` of one predicted horizon: `outputs[(k−1)·p + i] = y_i(t+k|t)`, `k = 1..N2` (the
    /// output offset of the estimate included), `plan[k·m + i] = u_i(t+k|t)`, `k = 0..N2−1`,
    /// `reference[i] = w_i` (held over the horizon, NaN: none), `previous[i] = u_i(t−1)`.
    pub fn cost(
        &self,
        horizon: &Horizon,
        outputs: &[f64],
        plan: &[f64],
        reference: &[f64],
        previous: &[f64],
    ) -> f64 {
        let (p, m) = (reference.len(), previous.len());
        let mut j = 0.0;
        for k in horizon.first_sample..=horizon.prediction {
            for (i, w) in reference.iter().enumerate() {
                if !w.is_finite() {
                    continue;
                }
                let mut gamma = self.output_weight(i);
                if k == horizon.prediction {
                    gamma += self.terminal_weight(i);
                }
                let e = w - outputs[(k - 1) * p + i];
                j += gamma * e * e;
            }
        }
        for k in 0..horizon.prediction {
            for i in 0..m {
                let lambda = self.move_weight(i);
                if lambda > 0.0 {
                    let before = if k == 0 {
                        previous[i]
                    } else {
                        plan[(k - 1) * m + i]
                    };
                    let du = plan[k * m + i] - before;
                    j += lambda * du * du;
                }
            }
        }
        for i in 0..m {
            let rho = self.input_weight(i);
            if rho > 0.0 {
                for k in 0..horizon.prediction {
                    let e = plan[k * m + i] - self.input_reference[i];
                    j += rho * e * e;
                }
            }
        }
        j
    }
}
