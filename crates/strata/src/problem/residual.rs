//! Goals as residuals: every goal of the lexicographic chapter (eqs. (6)-(8) and the extremum
//! goal with its threshold) written as one residual per sample of the horizon, so that a
//! Gauss–Newton solver can minimise what the genetic algorithm scores.
//!
//! At sample `j` a goal asks its signal `v_j` to lie in a band `[low_j, high_j]`, and its
//! residual is the signed distance to the band, `r_j = pos(v_j − high_j) + neg(v_j − low_j)`:
//!
//! - range `[low, high]`, eq. (6): the band itself at every sample;
//! - setpoint, eqs. (7)-(8): the zero-width band `[w_j, w_j]` around the reference trajectory
//!   (`r_j = v_j − w_j`), widened with a tolerance `τ` to `w_j ± (1 − α^{j+1})·τ`; a NaN
//!   reference (a closed-loop reference not yet set) gives no term;
//! - extremum with threshold `t`: `(−∞, t]` when minimising, `[t, ∞)` when maximising.
//!
//! The goal's objective [`Goal::objective`] is then exactly `J = Σ_j r_j²` for range and
//! setpoint goals ([`ResidualOrder::Squared`]) and `J = Σ_j |r_j|` for extremum goals, whose
//! cost is linear, and for range and setpoint goals with `order = 1` ([`ResidualOrder::Linear`],
//! the ℓ1 form). The bands do not depend on the
//! plan, so a linearisation of the signal, `v_j ≈ v̄_j + ∇v_j·U`, makes every residual a hinge
//! of an affine function of the decisions.

use super::{ExtremumSense, Goal, GoalKind, HorizonView};

/// How a goal's residuals add up to its objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResidualOrder {
    /// `J = Σ r²` (range and setpoint goals).
    Squared,
    /// `J = Σ |r|` (extremum goals: a linear cost beyond the threshold).
    Linear,
}

impl ResidualOrder {
    /// The contribution of one residual to `J`.
    #[inline]
    pub fn cost(self, residual: f64) -> f64 {
        match self {
            Self::Squared => residual * residual,
            Self::Linear => residual.abs(),
        }
    }
}

/// The band one sample of a goal asks its signal to lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualBand {
    /// The sample `j` of the horizon (`ŷ(k+j+1|k)` for outputs, `u(k+j)` for inputs).
    pub sample: usize,
    /// Lower edge (`−∞`: none).
    pub low: f64,
    /// Upper edge (`+∞`: none).
    pub high: f64,
}

impl ResidualBand {
    /// The signed distance of `value` to the band: `pos(v − high) + neg(v − low)`.
    #[inline]
    pub fn residual(&self, value: f64) -> f64 {
        (value - self.high).max(0.0) + (value - self.low).min(0.0)
    }
}

impl Goal {
    /// How this goal's residuals add up to its objective.
    pub fn residual_order(&self) -> ResidualOrder {
        match self.kind {
            GoalKind::Extremum { .. } => ResidualOrder::Linear,
            _ => self.order,
        }
    }

    /// Writes (after clearing `out`) the bands of the goal's samples `0..samples`; `reference`
    /// is the trajectory of [`reference_trajectory`](Self::reference_trajectory) (read by
    /// setpoint goals only, which give no band where it is NaN or beyond its length). An
    /// extremum goal not yet resolved (no threshold) uses 0, as [`objective`](Self::objective).
    pub fn residual_bands(&self, reference: &[f64], samples: usize, out: &mut Vec<ResidualBand>) {
        out.clear();
        match self.kind {
            GoalKind::Range(band) => out.extend((0..samples).map(|sample| ResidualBand {
                sample,
                low: band.low,
                high: band.high,
            })),
            GoalKind::Setpoint {
                smoothing,
                tolerance,
                ..
            } => {
                for (sample, &w) in reference.iter().enumerate().take(samples) {
                    if w.is_nan() {
                        continue;
                    }
                    let half = if tolerance > 0.0 {
                        tolerance * (1.0 - smoothing.powi(sample as i32 + 1))
                    } else {
                        0.0
                    };
                    out.push(ResidualBand {
                        sample,
                        low: w - half,
                        high: w + half,
                    });
                }
            }
            GoalKind::Extremum { sense, threshold } => {
                let t = threshold.unwrap_or(0.0);
                let (low, high) = match sense {
                    ExtremumSense::Minimize => (f64::NEG_INFINITY, t),
                    ExtremumSense::Maximize => (t, f64::INFINITY),
                };
                out.extend((0..samples).map(|sample| ResidualBand { sample, low, high }));
            }
        }
    }

    /// Writes (after clearing `out`) the residuals `r_j` of the goal over `horizon`, one per
    /// band of [`residual_bands`](Self::residual_bands), so that
    /// `Σ order.cost(r_j) = objective(horizon, reference)` up to rounding.
    pub fn residuals(
        &self,
        horizon: &HorizonView<'_>,
        reference: &[f64],
        bands: &mut Vec<ResidualBand>,
        out: &mut Vec<f64>,
    ) {
        let samples = match self.signal {
            super::GoalSignal::Output(_) => horizon.outputs.len() / horizon.output_dim.max(1),
            super::GoalSignal::Input(_) => horizon.inputs.len() / horizon.input_dim.max(1),
        };
        self.residual_bands(reference, samples, bands);
        let values: Vec<f64> = horizon.values(self.signal).collect();
        out.clear();
        out.extend(bands.iter().map(|b| b.residual(values[b.sample])));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::GoalSignal;

    #[test]
    fn a_range_residual_is_the_signed_distance_to_the_band() {
        let b = ResidualBand {
            sample: 0,
            low: 40.0,
            high: 60.0,
        };
        assert_eq!(b.residual(50.0).to_bits(), 0.0f64.to_bits());
        assert!((b.residual(62.0) - 2.0).abs() < 1e-15);
        assert!((b.residual(37.0) + 3.0).abs() < 1e-15);
    }

    #[test]
    fn a_nan_reference_gives_no_band() {
        let g = Goal::setpoint("g", GoalSignal::Output(0), 1.0, 0.5);
        let mut bands = Vec::new();
        g.residual_bands(&[1.0, f64::NAN, 2.0], 3, &mut bands);
        assert_eq!(
            bands.iter().map(|b| b.sample).collect::<Vec<_>>(),
            vec![0, 2]
        );
        assert_eq!(g.residual_order(), ResidualOrder::Squared);
    }
}
