//! Control parametrisations: how a few decision variables become the planned input sequence
//! `u(k), …, u(k+p−1)` over the prediction horizon.
//!
//! - [`StairLike`]: eq. (9) of the lexicographic chapter, one decision `Δu(k)` per input.
//! - [`ControlHorizon`]: `Nu` free moves per input, each held for `b` samples (move blocking;
//!   `b = 1` is the plain control horizon), the input held after them.
//!
//! `Nu` and `N2` come from the problem's [`Horizon`](crate::problem::Horizon); the
//! [`MovePlan`](crate::predict::MovePlan) combines the two for the controllers.

mod control_horizon;
mod stair_like;

pub use control_horizon::ControlHorizon;
pub use stair_like::StairLike;

use crate::bounds::{Bounds, Interval};
use crate::error::ControlError;

/// A parametrisation of the planned inputs.
#[derive(Debug, Clone, PartialEq)]
pub enum Parametrization {
    /// Stair-like control strategy, eq. (9): one decision per input.
    StairLike(StairLike),
    /// `Nu` moves per input, each held for `b` samples, the input held after the last.
    ControlHorizon(ControlHorizon),
}

impl Default for Parametrization {
    /// The plain control horizon (`b = 1`).
    fn default() -> Self {
        Self::ControlHorizon(ControlHorizon::default())
    }
}

impl Parametrization {
    /// The stair-like plan with one β for every input.
    pub fn stair_like(beta: f64) -> Self {
        Self::StairLike(StairLike {
            stair_constant: vec![beta],
        })
    }

    /// Decision variables per input for a control horizon of `control` moves.
    pub fn moves_per_input(&self, control: usize) -> usize {
        match self {
            Self::StairLike(_) => 1,
            Self::ControlHorizon(_) => control,
        }
    }

    /// `stair_like` or `control_horizon`, for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Self::StairLike(_) => "stair_like",
            Self::ControlHorizon(_) => "control_horizon",
        }
    }

    /// Checks the settings for a model with `inputs` inputs, `control` moves and `prediction`
    /// predicted samples.
    pub fn validate(
        &self,
        inputs: usize,
        control: usize,
        prediction: usize,
    ) -> Result<(), ControlError> {
        match self {
            Self::StairLike(s) => s.validate(inputs),
            Self::ControlHorizon(c) => c.validate(control, prediction),
        }
    }

    /// Writes the planned inputs `out[j·nu + i] = u_i(k+j)`, `j = 0..horizon−1`, for the
    /// decision vector of `moves` moves per input, from `previous = u(k−1)`. Every planned
    /// input lies inside the input bounds and every planned move inside the rate bounds (moves
    /// that would leave them are clipped; see the variants).
    pub fn plan(
        &self,
        moves: usize,
        decision: &[f64],
        previous: &[f64],
        bounds: &Bounds,
        horizon: usize,
        out: &mut [f64],
    ) {
        match self {
            Self::StairLike(s) => s.plan(decision, previous, bounds, horizon, out),
            Self::ControlHorizon(c) => c.plan(moves, decision, previous, bounds, horizon, out),
        }
    }

    /// Whether the decision vector's own moves (`moves` per input) respect the input and rate
    /// bounds (the GA's lethal penalty); only the inputs listed in `active` are checked.
    #[inline]
    pub fn is_feasible(
        moves: usize,
        decision: &[f64],
        previous: &[f64],
        bounds: &Bounds,
        active: &[usize],
    ) -> bool {
        active.iter().all(|&i| {
            let mut u = previous[i];
            decision[i * moves..(i + 1) * moves].iter().all(|&d| {
                u += d;
                d.is_finite()
                    && bounds.input_rate[i].contains(d, 0.0)
                    && bounds.input[i].contains(u, 0.0)
            })
        })
    }

    /// The interval from which move `j` of input `i` is drawn when the input before it is
    /// `before`: the rate bounds intersected with the moves that keep the input inside its
    /// bounds; `None` when empty.
    pub fn move_interval(bounds: &Bounds, i: usize, before: f64) -> Option<Interval> {
        let rate = bounds.input_rate[i];
        let input = bounds.input[i];
        rate.intersect(&Interval {
            low: input.low - before,
            high: input.high - before,
        })
    }
}

/// The next planned input: the move clipped to the rate bounds, then the input clipped to the
/// input bounds. With `before` inside the input bounds and 0 inside the rate bounds, the result
/// is feasible in both (clipping the input only shortens the move towards 0).
pub(crate) fn clipped_step(bounds: &Bounds, i: usize, before: f64, step: f64) -> f64 {
    bounds.input[i].clamp(before + bounds.input_rate[i].clamp(step))
}
