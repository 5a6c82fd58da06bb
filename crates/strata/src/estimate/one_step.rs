//! The chapter's feedback compensation (SPEC A.4, Step 3).

use super::estimator::check_len;
use super::{EstimateStatus, Estimator, MeasuredDisturbances, OutputsAsStates, StateFeedback};
use crate::error::ControlError;
use crate::model::DiscreteModel;
use crate::observation::Observation;

/// Where the state estimate of [`OneStepCompensation`] comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StateSource {
    /// The measured outputs are the states ([`OutputsAsStates`]).
    #[default]
    Outputs,
    /// The plant's true state ([`StateFeedback`]).
    PlantState,
}

/// `x̂(k)` from a [`StateSource`], and the output offset
/// `e(k) = y(k) − ŷ(k|k−1)`, `ŷ(k|k−1) = g(F(x̂(k−1), u(k−1)))` the uncompensated one-step
/// prediction made at the previous sample with the applied input (`e = 0` at the first
/// sample). A non-finite `e` is set to 0 with [`EstimateStatus::OffsetDisabled`].
#[derive(Debug, Clone)]
pub struct OneStepCompensation {
    model: Box<dyn DiscreteModel>,
    source: Box<dyn Estimator>,
    previous: Vec<f64>,
    started: bool,
    one_step: Vec<f64>,
    one_step_output: Vec<f64>,
    offset: Vec<f64>,
    measured: MeasuredDisturbances,
}

impl OneStepCompensation {
    /// The compensation on `model` (the controller's prediction model, copied), with the state
    /// from `source`.
    pub fn new(model: Box<dyn DiscreteModel>, source: StateSource) -> Result<Self, ControlError> {
        let info = model.info().clone();
        let source: Box<dyn Estimator> = match source {
            StateSource::Outputs => Box::new(OutputsAsStates::new(&info)?),
            StateSource::PlantState => Box::new(StateFeedback::new(&info)),
        };
        Ok(Self {
            model,
            source,
            previous: vec![0.0; info.state_dim()],
            started: false,
            one_step: vec![0.0; info.state_dim()],
            one_step_output: vec![0.0; info.output_dim()],
            offset: vec![0.0; info.output_dim()],
            measured: MeasuredDisturbances::default(),
        })
    }
}

impl Estimator for OneStepCompensation {
    fn name(&self) -> &'static str {
        "one_step_compensation"
    }

    fn estimate(&mut self, obs: &Observation<'_>) -> Result<EstimateStatus, ControlError> {
        check_len("observation.outputs", obs.outputs.len(), self.offset.len())?;
        check_len(
            "observation.previous_input",
            obs.previous_input.len(),
            self.model.info().input_dim(),
        )?;
        let status = self.source.estimate(obs)?;
        self.offset.fill(0.0);
        let mut result = status;
        if self.started {
            self.model
                .step(&self.previous, obs.previous_input, &mut self.one_step);
            self.model.output(&self.one_step, &mut self.one_step_output);
            for ((e, y), y_hat) in self
                .offset
                .iter_mut()
                .zip(obs.outputs)
                .zip(&self.one_step_output)
            {
                let value = y - y_hat;
                if value.is_finite() {
                    *e = value;
                } else if result == EstimateStatus::Updated {
                    result = EstimateStatus::OffsetDisabled;
                }
            }
            if result == EstimateStatus::OffsetDisabled {
                self.offset.fill(0.0);
            }
        }
        // The one-step prediction above used the parameters of the last interval; the
        // measured values of this sample hold from now on.
        self.measured
            .apply(self.model.as_mut(), obs.measured_disturbances);
        self.previous.copy_from_slice(self.source.state());
        self.started = true;
        Ok(result)
    }

    fn state(&self) -> &[f64] {
        self.source.state()
    }

    fn output_offset(&self) -> &[f64] {
        &self.offset
    }

    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }
}
