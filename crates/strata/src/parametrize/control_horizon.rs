//! Control horizon with move blocking: `Nu` free moves per input, each held for `b` samples,
//! the input held after the last one.

use super::clipped_step;
use crate::bounds::Bounds;
use crate::error::ControlError;

/// Move `q` of each input happens at sample `q·b` and is held for `b` samples:
/// `u(k+j) = u(k+j−1) + Δu_q` when `j = q·b`, `q < Nu`, else `u(k+j) = u(k+j−1)`. With `b = 1`
/// this is the plain control horizon (`Nu` moves, then the input held); Chen et al. hold each
/// move for `b = 2` samples (SPEC B.6). The decision vector holds the `Nu` moves of every input
/// (`decision[i·Nu + q]`); moves are clipped like [`StairLike`](super::StairLike)'s. `Nu` comes
/// from the problem's [`Horizon`](crate::problem::Horizon).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControlHorizon {
    /// Samples `b ≥ 1` each move is held for (move blocking); 1: a move every sample.
    pub block: usize,
}

impl Default for ControlHorizon {
    /// `b = 1`: the plain control horizon.
    fn default() -> Self {
        Self { block: 1 }
    }
}

impl ControlHorizon {
    /// Checks `b ≥ 1` and that the `moves` blocks fit in the prediction horizon.
    pub fn validate(&self, moves: usize, prediction: usize) -> Result<(), ControlError> {
        if self.block == 0 || self.block.checked_mul(moves).is_none_or(|n| n > prediction) {
            return Err(ControlError::InvalidSetting {
                field: "block".into(),
                value: self.block.to_string(),
                accepted: format!(
                    "an integer b ≥ 1 with Nu·b ≤ N2 ({moves} moves in {prediction} samples)"
                ),
            });
        }
        Ok(())
    }

    /// Which move acts at sample `j` of the plan: `min(⌊j/b⌋, Nu−1)`.
    #[inline]
    pub fn move_at(&self, moves: usize, j: usize) -> usize {
        (j / self.block).min(moves - 1)
    }

    /// Writes `out[j·nu + i] = u_i(k+j)` for `moves` moves per input, see
    /// [`Parametrization::plan`](super::Parametrization::plan).
    pub fn plan(
        &self,
        moves: usize,
        decision: &[f64],
        previous: &[f64],
        bounds: &Bounds,
        horizon: usize,
        out: &mut [f64],
    ) {
        let nu = previous.len();
        let b = self.block;
        for i in 0..nu {
            let mut u = previous[i];
            for j in 0..horizon {
                if j % b == 0 && j / b < moves {
                    u = clipped_step(bounds, i, u, decision[i * moves + j / b]);
                }
                out[j * nu + i] = u;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bounds::Interval;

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
        let c = ControlHorizon::default();
        let mut out = [0.0; 8];
        c.plan(
            2,
            &[1.0, 1.5, -1.0, -3.0],
            &[5.0, 1.0],
            &bounds,
            4,
            &mut out,
        );
        let expected = [6.0, 0.0, 7.5, 0.0, 7.5, 0.0, 7.5, 0.0];
        for (a, b) in out.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{out:?}");
        }
    }

    #[test]
    fn blocked_moves_are_held_for_b_samples() {
        let bounds = Bounds {
            input: vec![Interval::UNBOUNDED],
            input_rate: vec![Interval::UNBOUNDED],
            output: vec![],
        };
        let c = ControlHorizon { block: 2 };
        let mut out = [0.0; 6];
        c.plan(2, &[1.0, 2.0], &[0.0], &bounds, 6, &mut out);
        assert_eq!(
            out.map(|v| v.to_bits()),
            [1.0, 1.0, 3.0, 3.0, 3.0, 3.0].map(f64::to_bits)
        );
        assert_eq!(
            (0..6).map(|j| c.move_at(2, j)).collect::<Vec<_>>(),
            [0, 0, 1, 1, 1, 1]
        );
        assert!(c.validate(3, 5).is_err());
        assert!(c.validate(2, 4).is_ok());
    }
}
