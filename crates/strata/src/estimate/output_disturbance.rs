//! EPSAC's disturbance model as an estimator (SPEC B.4).

use super::estimator::{check_len, check_observation};
use super::{
    DisturbanceFilter, EstimateStatus, Estimator, MeasuredDisturbances, ParallelModelDisturbance,
};
use crate::error::ControlError;
use crate::model::DiscreteModel;
use crate::observation::Observation;

/// `x̂(k)`: the model run in parallel with the plant, from a known initial state and driven
/// by the applied inputs only; output offset `n(t+k|t)` of the disturbance `n = y − g(x̂)`,
/// integrating or filtered ([`DisturbanceFilter`]). Never reads the plant's true state.
#[derive(Debug, Clone)]
pub struct OutputDisturbance {
    model: Box<dyn DiscreteModel>,
    parallel: ParallelModelDisturbance,
    initial_state: Vec<f64>,
    measured: MeasuredDisturbances,
}

impl OutputDisturbance {
    /// The model in parallel on `model` (the controller's prediction model, copied), started
    /// at `initial_state` (the plant's initial state as the scenario states it).
    pub fn new(
        model: Box<dyn DiscreteModel>,
        filter: DisturbanceFilter,
        initial_state: Vec<f64>,
    ) -> Result<Self, ControlError> {
        filter.validate()?;
        let info = model.info();
        check_len(
            "estimator initial state",
            initial_state.len(),
            info.state_dim(),
        )?;
        if let Some(v) = initial_state.iter().find(|v| !v.is_finite()) {
            return Err(ControlError::InvalidSetting {
                field: "estimator.initial_state".into(),
                value: v.to_string(),
                accepted: "finite numbers".into(),
            });
        }
        Ok(Self {
            parallel: ParallelModelDisturbance::new(filter, info.state_dim(), info.output_dim()),
            model,
            initial_state,
            measured: MeasuredDisturbances::default(),
        })
    }
}

impl Estimator for OutputDisturbance {
    fn name(&self) -> &'static str {
        "output_disturbance"
    }

    fn estimate(&mut self, obs: &Observation<'_>) -> Result<EstimateStatus, ControlError> {
        check_observation(obs, self.model.info())?;
        if self.parallel.is_started() {
            self.parallel
                .advance(self.model.as_ref(), obs.previous_input);
        } else {
            self.parallel.start(&self.initial_state);
        }
        // The step above used the parameters of the last interval; the measured values of this
        // sample hold from now on.
        self.measured
            .apply(self.model.as_mut(), obs.measured_disturbances);
        if !obs.outputs.iter().all(|v| v.is_finite()) {
            return Ok(EstimateStatus::NonFiniteMeasurement);
        }
        Ok(if self.parallel.update(self.model.as_ref(), obs.outputs) {
            EstimateStatus::Updated
        } else {
            EstimateStatus::NonFiniteModel
        })
    }

    fn state(&self) -> &[f64] {
        self.parallel.state()
    }

    fn output_offset(&self) -> &[f64] {
        self.parallel.prediction()
    }

    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }
}
