//! The interface of every estimator.

use crate::error::ControlError;
use crate::observation::Observation;

/// How an estimate was obtained at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum EstimateStatus {
    /// Updated from the measurement.
    Updated,
    /// The measurement was not finite: the update was skipped and the previous output offset
    /// kept (the state estimate was still predicted forward).
    NonFiniteMeasurement,
    /// The estimator's model gave non-finite values: the estimate cannot be used.
    NonFiniteModel,
    /// The output offset came out non-finite and was set to 0 for this sample (the
    /// predictions are uncompensated).
    OffsetDisabled,
    /// A measurement was not finite: a filter with a model of the state (the EKF) skipped the
    /// update and kept its prediction, which the controller may use.
    Predicted,
    /// The filter diverged (non-finite estimate or covariance, or an innovation covariance
    /// that is not positive definite) and was reset to its prediction and initial covariance.
    Reset,
}

impl EstimateStatus {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Updated => "updated",
            Self::NonFiniteMeasurement => "non_finite_measurement",
            Self::NonFiniteModel => "non_finite_model",
            Self::OffsetDisabled => "offset_disabled",
            Self::Predicted => "predicted",
            Self::Reset => "reset",
        }
    }

    /// The `estimate_status` diagnostic of every controller: 0 updated, 1 non-finite
    /// measurement, 2 non-finite model, 3 offset disabled, 4 predicted only, 5 reset.
    pub fn code(self) -> f64 {
        match self {
            Self::Updated => 0.0,
            Self::NonFiniteMeasurement => 1.0,
            Self::NonFiniteModel => 2.0,
            Self::OffsetDisabled => 3.0,
            Self::Predicted => 4.0,
            Self::Reset => 5.0,
        }
    }

    /// Whether a controller may optimise on this estimate (every status but a non-finite
    /// measurement or model).
    pub fn is_usable(self) -> bool {
        !matches!(self, Self::NonFiniteMeasurement | Self::NonFiniteModel)
    }

    /// Whether the estimate is usable but degraded, so that a solved step reports
    /// [`ControlStatus::DegradedEstimate`](crate::control::ControlStatus::DegradedEstimate).
    pub fn is_degraded(self) -> bool {
        matches!(self, Self::OffsetDisabled | Self::Predicted | Self::Reset)
    }
}

/// An estimator: per sample, from the observation, the state estimate `x̂(k)` the controller
/// predicts from and an output offset added to every predicted output (`e(k)` of the
/// chapter's compensation, `n(t+k|t)` of EPSAC's disturbance model, 0 for none).
///
/// Numerical trouble is a status; an `Err` is for wrong dimensions.
pub trait Estimator: Send + std::fmt::Debug {
    /// Short name for reports (`state_feedback`, `outputs_as_states`, …).
    fn name(&self) -> &'static str;
    /// Updates the estimate with the observation of sample `k`.
    fn estimate(&mut self, observation: &Observation<'_>) -> Result<EstimateStatus, ControlError>;
    /// `x̂(k)` after the last [`estimate`](Self::estimate).
    fn state(&self) -> &[f64];
    /// The output offset after the last [`estimate`](Self::estimate), one value per output.
    fn output_offset(&self) -> &[f64];
    /// Model parameters estimated alongside the state (the EKF's augmented states, such as
    /// the CSTR's feed concentration `c_A0`), as `(name, value)`: the controller writes them
    /// into its prediction model. Default: none.
    fn estimated_parameters(&self) -> &[(String, f64)] {
        &[]
    }
    /// Diagnostics of the last update (the EKF's innovations and normalised innovation
    /// squared), appended to the controller's. Default: none.
    fn diagnostics(&self) -> &[(&'static str, f64)] {
        &[]
    }
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn Estimator>;
}

impl Clone for Box<dyn Estimator> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Checks that a slice of the observation has the expected length.
pub(crate) fn check_len(what: &str, found: usize, expected: usize) -> Result<(), ControlError> {
    if found == expected {
        Ok(())
    } else {
        Err(ControlError::DimensionMismatch {
            what: what.into(),
            expected,
            found,
        })
    }
}

/// Checks that an observation has one output and one previous input per signal of `info`.
pub(crate) fn check_observation(
    obs: &Observation<'_>,
    info: &crate::model::ModelInfo,
) -> Result<(), ControlError> {
    check_len("observation.outputs", obs.outputs.len(), info.output_dim())?;
    check_len(
        "observation.previous_input",
        obs.previous_input.len(),
        info.input_dim(),
    )
}
