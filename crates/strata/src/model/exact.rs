//! A difference equation used directly as a discrete model.

use super::generic::GenericModel;
use super::{DiscreteDynamics, ModelInfo, Parameter, Scalar};
use crate::error::ModelError;

/// Wraps [`DiscreteDynamics`] as a [`DiscreteModel`](super::DiscreteModel) with exact
/// dual-number Jacobians.
#[derive(Debug, Clone)]
pub struct ExactDiscrete<M: DiscreteDynamics> {
    model: M,
}

impl<M: DiscreteDynamics> ExactDiscrete<M> {
    /// Wraps the difference equation.
    pub fn new(model: M) -> Self {
        Self { model }
    }

    /// The wrapped equations.
    pub fn model(&self) -> &M {
        &self.model
    }
}

impl<M: DiscreteDynamics> GenericModel for ExactDiscrete<M> {
    fn info(&self) -> &ModelInfo {
        self.model.info()
    }

    fn sample_time(&self) -> f64 {
        self.model.sample_time()
    }

    #[inline]
    fn generic_step<S: Scalar>(&self, x: &[S], u: &[S], x_next: &mut [S]) {
        self.model.step(x, u, x_next);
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
