//! Plain control horizon: `Nu` free moves per input, the input held afterwards.

use super::clipped_step;
use crate::error::ControlError;
use crate::problem::Bounds;

/// `u(k+j) = u(k+j−1) + Δu(k+j)` for `j < Nu`, `u(k+j) = u(k+Nu−1)` after; the decision vector
/// holds the `Nu` moves of every input. Moves are clipped like [`StairLike`](super::StairLike)'s.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlHorizon {
    /// Control horizon `Nu ≥ 1` (free moves per input).
    pub moves: usize,
}

impl Default for ControlHorizon {
    fn default() -> Self {
        Self { moves: 1 }
    }
}

impl ControlHorizon {
    /// Checks `Nu ≥ 1`.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.moves == 0 {
            return Err(ControlError::InvalidSetting {
                field: "moves".into(),
                value: "0".into(),
                accepted: "a control horizon Nu ≥ 1".into(),
            });
        }
        Ok(())
    }

    /// Writes `out[j·nu + i] = u_i(k+j)`, see [`Parametrization::plan`](super::Parametrization::plan).
    pub fn plan(
        &self,
        decision: &[f64],
        previous: &[f64],
        bounds: &Bounds,
        horizon: usize,
        out: &mut [f64],
    ) {
        let nu = previous.len();
        for i in 0..nu {
            let mut u = previous[i];
            for j in 0..horizon {
                if j < self.moves {
                    u = clipped_step(bounds, i, u, decision[i * self.moves + j]);
                }
                out[j * nu + i] = u;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Interval;

    #[test]
    fn held_after_the_moves() {
        let bounds = Bounds {
            input: vec![
                Interval {
                    low: 0.0,
                    high: 10.0
                };
                2
            ],
            input_rate: vec![
                Interval {
                    low: -2.0,
                    high: 2.0
                };
                2
            ],
            output: vec![],
        };
        let c = ControlHorizon { moves: 2 };
        let mut out = [0.0; 8];
        c.plan(&[1.0, 1.5, -1.0, -3.0], &[5.0, 1.0], &bounds, 4, &mut out);
        let expected = [6.0, 0.0, 7.5, 0.0, 7.5, 0.0, 7.5, 0.0];
        for (a, b) in out.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{out:?}");
        }
    }
}
