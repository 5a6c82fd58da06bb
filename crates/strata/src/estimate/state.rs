//! The two estimators without a model: the plant's true state, and the outputs as states.

use super::estimator::check_len;
use super::{EstimateStatus, Estimator};
use crate::error::ControlError;
use crate::model::ModelInfo;
use crate::observation::Observation;

/// A state copied from the observation, and a zero output offset.
#[derive(Debug, Clone, PartialEq)]
struct Copied {
    state: Vec<f64>,
    offset: Vec<f64>,
}

impl Copied {
    fn new(info: &ModelInfo) -> Self {
        Self {
            state: vec![0.0; info.state_dim()],
            offset: vec![0.0; info.output_dim()],
        }
    }

    fn take(&mut self, what: &str, values: &[f64]) -> Result<EstimateStatus, ControlError> {
        check_len(what, values.len(), self.state.len())?;
        self.state.copy_from_slice(values);
        Ok(if self.state.iter().all(|v| v.is_finite()) {
            EstimateStatus::Updated
        } else {
            EstimateStatus::NonFiniteMeasurement
        })
    }
}

/// `x̂(k) = x(k)`, the plant's true state (state feedback); no output offset.
#[derive(Debug, Clone, PartialEq)]
pub struct StateFeedback(Copied);

impl StateFeedback {
    /// For a model of these dimensions.
    pub fn new(info: &ModelInfo) -> Self {
        Self(Copied::new(info))
    }
}

impl Estimator for StateFeedback {
    fn name(&self) -> &'static str {
        "state_feedback"
    }
    fn estimate(&mut self, obs: &Observation<'_>) -> Result<EstimateStatus, ControlError> {
        self.0
            .take("observation.plant_state", obs.plant_state.read())
    }
    fn state(&self) -> &[f64] {
        &self.0.state
    }
    fn output_offset(&self) -> &[f64] {
        &self.0.offset
    }
    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }
}

/// `x̂(k) = y(k)`: the measured outputs are the states, for a model whose outputs are its
/// states by name (the two-tank levels, the CSTR); no output offset.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputsAsStates(Copied);

impl OutputsAsStates {
    /// For a model whose outputs are its states; an error names what is missing otherwise.
    pub fn new(info: &ModelInfo) -> Result<Self, ControlError> {
        let same = info.state_dim() == info.output_dim()
            && info
                .states
                .iter()
                .zip(&info.outputs)
                .all(|(s, y)| s.name == y.name);
        if !same {
            let names = |v: &[crate::model::Signal]| {
                v.iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            return Err(ControlError::InvalidSetting {
                field: "estimator.kind".into(),
                value: format!(
                    "outputs_as_states, but the outputs ({}) are not the states ({})",
                    names(&info.outputs),
                    names(&info.states)
                ),
                accepted: "state_feedback or output_disturbance for this model".into(),
            });
        }
        Ok(Self(Copied::new(info)))
    }
}

impl Estimator for OutputsAsStates {
    fn name(&self) -> &'static str {
        "outputs_as_states"
    }
    fn estimate(&mut self, obs: &Observation<'_>) -> Result<EstimateStatus, ControlError> {
        self.0.take("observation.outputs", obs.outputs)
    }
    fn state(&self) -> &[f64] {
        &self.0.state
    }
    fn output_offset(&self) -> &[f64] {
        &self.0.offset
    }
    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }
}
