//! A difference equation used directly as a discrete model.

use nalgebra::DMatrix;
use num_dual::Dual64;

use super::jacobian::{dual_jacobian, dual_state_input_jacobians};
use super::{DiscreteDynamics, DiscreteModel, ModelInfo, Parameter};
use crate::error::ModelError;

/// Wraps [`DiscreteDynamics`] as a [`DiscreteModel`] with exact dual-number Jacobians.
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

impl<M: DiscreteDynamics> DiscreteModel for ExactDiscrete<M> {
    fn info(&self) -> &ModelInfo {
        self.model.info()
    }

    fn sample_time(&self) -> f64 {
        self.model.sample_time()
    }

    #[inline]
    fn step(&self, x: &[f64], u: &[f64], x_next: &mut [f64]) {
        self.model.step(x, u, x_next);
    }

    #[inline]
    fn output(&self, x: &[f64], y: &mut [f64]) {
        self.model.output(x, y);
    }

    fn outputs_are_states(&self) -> bool {
        self.model.outputs_are_states()
    }

    fn jacobians(&self, x: &[f64], u: &[f64], a: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
        dual_state_input_jacobians(x, u, a, b, |x, u, out| self.model.step(x, u, out));
    }

    fn step_tangents(
        &self,
        x: &[f64],
        u: &[f64],
        state_tangents: &[f64],
        input_tangents: &[f64],
        directions: usize,
        x_next: &mut [f64],
        next_tangents: &mut [f64],
    ) {
        super::tangent::step_tangents(
            self,
            x,
            u,
            state_tangents,
            input_tangents,
            directions,
            x_next,
            next_tangents,
        );
    }

    fn output_jacobian(&self, x: &[f64], c: &mut DMatrix<f64>) {
        let p = self.model.info().output_dim();
        dual_jacobian(x, p, c, |z: &[Dual64], out: &mut [Dual64]| {
            self.model.output(z, out)
        });
    }

    fn parameters(&self) -> Vec<Parameter> {
        self.model.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        self.model.set_parameter(name, value)
    }

    fn clone_box(&self) -> Box<dyn DiscreteModel> {
        Box::new(self.clone())
    }
}

impl<M: DiscreteDynamics> super::tangent::GenericStep for ExactDiscrete<M> {
    fn generic_step<S: crate::model::Scalar>(&self, x: &[S], u: &[S], x_next: &mut [S]) {
        self.model.step(x, u, x_next);
    }
}
