//! Stair-like control strategy, eq. (9) of the lexicographic chapter.

use super::clipped_step;
use crate::bounds::Bounds;
use crate::error::ControlError;

/// `u(k) = u(k−1) + Δu(k)`, `u(k+j) = u(k+j−1) + β^j·Δu(k)`, `1 ≤ j ≤ p−1`: a single decision
/// `Δu(k)` per input fixes the whole planned sequence, and every planned move has the sign of
/// the first (no chattering).
///
/// **Clipping** (the chapter is silent; SPEC A.3): each future move `β^j·Δu(k)` is first
/// clipped to the rate bounds (it can exceed them when β > 1), then the input to the input
/// bounds. The plan is monotone, so once it reaches a bound it stays there. The first move
/// itself is a decision: the GA's lethal penalty keeps it feasible, and the plan clips it too.
#[derive(Debug, Clone, PartialEq)]
pub struct StairLike {
    /// Stair constant `β > 0` of eq. (9), one per input, or a single value for all inputs.
    /// Default `[0.85]` (SPEC A.4).
    pub stair_constant: Vec<f64>,
}

impl Default for StairLike {
    fn default() -> Self {
        Self {
            stair_constant: vec![0.85],
        }
    }
}

impl StairLike {
    /// β of input `i`.
    pub fn beta(&self, i: usize) -> f64 {
        if self.stair_constant.len() == 1 {
            self.stair_constant[0]
        } else {
            self.stair_constant[i]
        }
    }

    /// Checks `β > 0` (finite) and that there is one β or one per input.
    pub fn validate(&self, inputs: usize) -> Result<(), ControlError> {
        if self.stair_constant.len() != 1 && self.stair_constant.len() != inputs {
            return Err(ControlError::InvalidSetting {
                field: "stair_constant".into(),
                value: format!("{} values", self.stair_constant.len()),
                accepted: format!("one value or one per input ({inputs})"),
            });
        }
        if let Some(b) = self
            .stair_constant
            .iter()
            .find(|b| !(b.is_finite() && **b > 0.0))
        {
            return Err(ControlError::InvalidSetting {
                field: "stair_constant".into(),
                value: b.to_string(),
                accepted: "β > 0 (finite)".into(),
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
            let beta = self.beta(i);
            let first = bounds.input_rate[i].clamp(decision[i]);
            if beta <= 1.0 {
                // Every later move β^j·Δu lies between 0 and Δu, so only the input bounds can
                // clip, and a monotone plan clipped step by step equals the unclipped plan
                // clipped once: u(k+j) = clamp(u(k−1) + Δu·Σ_{i≤j} β^i). Written this way the
                // planned inputs do not depend on each other (no chain of clamps).
                let input = bounds.input[i];
                let mut factor = 1.0;
                let mut sum = 1.0;
                out[i] = input.clamp(previous[i] + first * sum);
                for j in 1..horizon {
                    factor *= beta;
                    sum += factor;
                    out[j * nu + i] = input.clamp(previous[i] + first * sum);
                }
            } else {
                let mut u = clipped_step(bounds, i, previous[i], first);
                out[i] = u;
                let mut factor = 1.0;
                for j in 1..horizon {
                    factor *= beta;
                    u = clipped_step(bounds, i, u, factor * first);
                    out[j * nu + i] = u;
                }
            }
        }
    }
}

impl StairLike {
    /// The partial sums `S_j = Σ_{i≤j} β^i`, `sums[i·horizon + j]`, when every β ≤ 1 (the plan
    /// is then `clamp(u(k−1) + Δu·S_j)`); `None` otherwise. Computed exactly as
    /// [`plan`](Self::plan) computes them, so [`plan_with_sums`](Self::plan_with_sums) gives
    /// bit-identical plans.
    pub fn partial_sums(&self, inputs: usize, horizon: usize) -> Option<Vec<f64>> {
        let mut sums = Vec::with_capacity(inputs * horizon);
        for i in 0..inputs {
            let beta = self.beta(i);
            if beta > 1.0 {
                return None;
            }
            let mut factor = 1.0;
            let mut sum = 1.0;
            sums.push(sum);
            for _ in 1..horizon {
                factor *= beta;
                sum += factor;
                sums.push(sum);
            }
        }
        Some(sums)
    }

    /// [`plan`](Self::plan) with the partial sums of [`partial_sums`](Self::partial_sums)
    /// precomputed (the same plan, without recomputing the powers of β).
    #[inline]
    pub fn plan_with_sums(
        sums: &[f64],
        decision: &[f64],
        previous: &[f64],
        bounds: &Bounds,
        horizon: usize,
        out: &mut [f64],
    ) {
        let nu = previous.len();
        for i in 0..nu {
            let first = bounds.input_rate[i].clamp(decision[i]);
            let input = bounds.input[i];
            let base = previous[i];
            for (j, s) in sums[i * horizon..(i + 1) * horizon].iter().enumerate() {
                out[j * nu + i] = input.clamp(base + first * s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bounds::Interval;

    fn bounds() -> Bounds {
        Bounds {
            input: vec![Interval {
                low: 20.0,
                high: 80.0,
            }],
            input_rate: vec![Interval {
                low: -5.0,
                high: 5.0,
            }],
            output: vec![],
        }
    }

    #[test]
    fn geometric_moves() {
        let s = StairLike {
            stair_constant: vec![0.5],
        };
        let mut out = [0.0; 4];
        s.plan(&[4.0], &[30.0], &bounds(), 4, &mut out);
        let expected = [34.0, 36.0, 37.0, 37.5];
        for (a, b) in out.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{out:?}");
        }
    }

    #[test]
    fn clipped_at_the_input_bound_and_rate() {
        let s = StairLike {
            stair_constant: vec![2.0],
        };
        let mut out = [0.0; 4];
        s.plan(&[3.0], &[70.0], &bounds(), 4, &mut out);
        // 73, 73 + min(6, 5) = 78, then 80 (clipped), 80.
        let expected = [73.0, 78.0, 80.0, 80.0];
        for (a, b) in out.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{out:?}");
        }
    }

    #[test]
    fn precomputed_sums_give_the_same_plan_bit_for_bit() {
        let s = StairLike {
            stair_constant: vec![0.85],
        };
        let sums = s.partial_sums(1, 20).expect("β ≤ 1");
        for (first, previous) in [(3.3, 40.0), (-4.9, 22.0), (5.0, 79.0), (0.0, 50.0)] {
            let (mut a, mut b) = ([0.0; 20], [0.0; 20]);
            s.plan(&[first], &[previous], &bounds(), 20, &mut a);
            StairLike::plan_with_sums(&sums, &[first], &[previous], &bounds(), 20, &mut b);
            assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
        let steep = StairLike {
            stair_constant: vec![1.5],
        };
        assert!(steep.partial_sums(1, 20).is_none());
    }

    #[test]
    fn bad_beta_is_rejected() {
        for beta in [0.0, -1.0, f64::NAN] {
            let s = StairLike {
                stair_constant: vec![beta],
            };
            assert!(matches!(
                s.validate(1),
                Err(ControlError::InvalidSetting { field, .. }) if field == "stair_constant"
            ));
        }
    }
}
