//! A continuous model plus an integrator and a sample time is a discrete model.

use super::generic::GenericModel;
use super::{ContinuousDynamics, Integrator, ModelInfo, Parameter, Scalar};
use crate::error::ModelError;

/// States up to this size are integrated with a stack buffer (no allocation per step).
const STACK_STATES: usize = 12;

/// A [`ContinuousDynamics`] discretised with a fixed-step integrator over the sample time,
/// inputs held constant over each sample (zero-order hold).
///
/// The Jacobians are exact derivatives of the discrete map (the integrator itself is
/// differentiated with dual numbers), so they equal the sensitivities of what `step` computes.
#[derive(Debug, Clone)]
pub struct Discretized<M: ContinuousDynamics> {
    model: M,
    sample_time: f64,
    substeps: usize,
    integrator: Integrator,
}

impl<M: ContinuousDynamics> Discretized<M> {
    /// Discretises `model` with sample time `sample_time` (seconds), `substeps` integrator steps
    /// per sample and the given method.
    pub fn new(
        model: M,
        sample_time: f64,
        substeps: usize,
        integrator: Integrator,
    ) -> Result<Self, ModelError> {
        if !(sample_time.is_finite() && sample_time > 0.0) {
            return Err(ModelError::InvalidSetting {
                field: "sample_time".into(),
                value: sample_time.to_string(),
                accepted: "a finite number of seconds > 0".into(),
            });
        }
        if substeps == 0 {
            return Err(ModelError::InvalidSetting {
                field: "substeps".into(),
                value: "0".into(),
                accepted: "an integer ≥ 1".into(),
            });
        }
        Ok(Self {
            model,
            sample_time,
            substeps,
            integrator,
        })
    }

    /// The continuous model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Mutable access to the continuous model (for parameter changes).
    pub fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }

    /// Integrator substeps per sample.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Integration method.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    fn substep_length(&self) -> f64 {
        self.sample_time / self.model.info().seconds_per_time_unit / self.substeps as f64
    }

    /// Integrates one sample in any scalar type.
    pub fn step_generic<S: Scalar>(&self, x: &[S], u: &[S], x_next: &mut [S]) {
        let n = x.len();
        x_next.copy_from_slice(x);
        let h = self.substep_length();
        if n <= STACK_STATES {
            let mut work = [S::from(0.0); 5 * STACK_STATES];
            self.integrator
                .integrate(&self.model, x_next, u, h, self.substeps, &mut work);
        } else {
            let mut work = vec![S::from(0.0); 5 * n];
            self.integrator
                .integrate(&self.model, x_next, u, h, self.substeps, &mut work);
        }
    }
}

impl<M: ContinuousDynamics> GenericModel for Discretized<M> {
    fn info(&self) -> &ModelInfo {
        self.model.info()
    }

    fn sample_time(&self) -> f64 {
        self.sample_time
    }

    #[inline]
    fn generic_step<S: Scalar>(&self, x: &[S], u: &[S], x_next: &mut [S]) {
        self.step_generic(x, u, x_next);
    }

    #[inline]
    fn generic_output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        self.model.output(x, y);
    }

    fn outputs_are_states(&self) -> bool {
        self.model.outputs_are_states()
    }

    fn parameters(&self) -> Vec<Parameter> {
        self.model.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        self.model.set_parameter(name, value)
    }
}
