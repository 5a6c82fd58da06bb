//! What a controller and its estimator see at one sample: the measurements, the reference,
//! the input applied before, and — opaque to controllers — the plant's true state for the
//! estimators that assume it is measured.
//!
//! Ground floor: imports nothing of the crate, so that the estimators and the controllers
//! both build on it.

/// What the controller sees at sample `k`.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Sample index `k`.
    pub step: usize,
    /// Time `t = k·Ts` in seconds.
    pub time: f64,
    /// Measured outputs `y(k)` (with measurement noise, if any).
    pub outputs: &'a [f64],
    /// The plant's true state `x(k)`, opaque: only the estimators that assume the state is
    /// measured ([`StateFeedback`](crate::estimate::StateFeedback) and the one-step
    /// compensation on the plant state) read it; controllers predict from their estimator's
    /// estimate.
    pub plant_state: PlantState<'a>,
    /// The input applied at the previous sample, `u(k−1)`.
    pub previous_input: &'a [f64],
    /// Current output references `w(k)` (NaN where an output has none).
    pub reference: &'a [f64],
    /// Current values of measured disturbances named in the scenario (for example `theta0`),
    /// as `(parameter name, value)`.
    pub measured_disturbances: &'a [(String, f64)],
}

/// The plant's true state `x(k)` inside an [`Observation`]. Anyone may write it (the
/// simulator, a test, a binding); only the crate's state-feedback estimators read it, so a
/// controller cannot use the truth by accident.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlantState<'a>(&'a [f64]);

impl<'a> PlantState<'a> {
    /// The true state `x(k)` (empty where it is unknown, as on a real plant).
    pub fn new(state: &'a [f64]) -> Self {
        Self(state)
    }

    /// No true state: a real plant, where only the measurements are known.
    pub fn unknown() -> Self {
        Self(&[])
    }

    /// The state, for the state-feedback estimators.
    pub(crate) fn read(self) -> &'a [f64] {
        self.0
    }
}
