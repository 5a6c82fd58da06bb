//! Model equations written once, generic over the scalar type.

use super::{ModelInfo, Parameter, Scalar};
use crate::error::ModelError;

/// Continuous-time dynamics `ẋ = f(x, u)`, `y = g(x)`, with named parameters.
///
/// Turn it into a [`DiscreteModel`](super::DiscreteModel) with
/// [`Discretized`](super::Discretized) (an integrator, a sample time and a substep count).
pub trait ContinuousDynamics: Clone + Send + Sync + 'static {
    /// Names, units and dimensions.
    fn info(&self) -> &ModelInfo;
    /// Writes `f(x, u)` into `dx` (in the model's own time unit).
    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]);
    /// Writes `g(x)` into `y`. Default: the outputs are the states, in order (override
    /// [`outputs_are_states`](Self::outputs_are_states) to say so and skip the copy).
    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        copy_states(x, y);
    }
    /// Whether `g(x) = x` (lets predictions skip the output map).
    fn outputs_are_states(&self) -> bool {
        false
    }
    /// Current parameter values. Default: none.
    fn parameters(&self) -> Vec<Parameter> {
        Vec::new()
    }
    /// Sets a parameter by name; unknown names and invalid values are errors. Default: every
    /// name is unknown.
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        no_parameter(self.info(), name, value)
    }
}

/// Discrete-time dynamics `x(k+1) = F(x(k), u(k))`, `y = g(x)`, stated directly as a difference
/// equation (the two-tank plant is published this way).
pub trait DiscreteDynamics: Clone + Send + Sync + 'static {
    /// Names, units and dimensions.
    fn info(&self) -> &ModelInfo;
    /// Sample time of the difference equation in seconds.
    fn sample_time(&self) -> f64;
    /// Writes `F(x, u)` into `x_next`.
    fn step<S: Scalar>(&self, x: &[S], u: &[S], x_next: &mut [S]);
    /// Writes `g(x)` into `y`. Default: the outputs are the states, in order (override
    /// [`outputs_are_states`](Self::outputs_are_states) to say so and skip the copy).
    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        copy_states(x, y);
    }
    /// Whether `g(x) = x` (lets predictions skip the output map).
    fn outputs_are_states(&self) -> bool {
        false
    }
    /// Current parameter values. Default: none.
    fn parameters(&self) -> Vec<Parameter> {
        Vec::new()
    }
    /// Sets a parameter by name; unknown names and invalid values are errors. Default: every
    /// name is unknown.
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        no_parameter(self.info(), name, value)
    }
}

/// The default output map: `y = x` (as many entries as both have).
fn copy_states<S: Scalar>(x: &[S], y: &mut [S]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi = *xi;
    }
}

/// The default answer of a model without parameters.
pub(crate) fn no_parameter(info: &ModelInfo, name: &str, _value: f64) -> Result<(), ModelError> {
    Err(ModelError::UnknownParameter {
        model: info.name.clone(),
        name: name.to_string(),
        known: "(none: the model has no parameters)".into(),
    })
}
