//! The one implementation of [`DiscreteModel`] shared by the built-in wrappers
//! ([`Discretized`](super::Discretized), [`ExactDiscrete`](super::ExactDiscrete)): any discrete
//! map that can be evaluated in every scalar type gets exact dual-number Jacobians and
//! vector-dual forward sensitivities.

use nalgebra::DMatrix;
use num_dual::Dual64;

use super::jacobian::dual_jacobian;
use super::{DiscreteModel, ModelInfo, Parameter, Scalar};
use crate::error::ModelError;

/// A discrete model whose step and output map are generic over the scalar type.
pub(crate) trait GenericModel: Clone + Send + Sync + 'static {
    fn info(&self) -> &ModelInfo;
    fn sample_time(&self) -> f64;
    fn generic_step<S: Scalar>(&self, x: &[S], u: &[S], x_next: &mut [S]);
    fn generic_output<S: Scalar>(&self, x: &[S], y: &mut [S]);
    fn outputs_are_states(&self) -> bool;
    fn parameters(&self) -> Vec<Parameter>;
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError>;
}

impl<T: GenericModel> DiscreteModel for T {
    fn info(&self) -> &ModelInfo {
        GenericModel::info(self)
    }

    fn sample_time(&self) -> f64 {
        GenericModel::sample_time(self)
    }

    #[inline]
    fn step(&self, x: &[f64], u: &[f64], x_next: &mut [f64]) {
        self.generic_step(x, u, x_next);
    }

    #[inline]
    fn output(&self, x: &[f64], y: &mut [f64]) {
        self.generic_output(x, y);
    }

    fn outputs_are_states(&self) -> bool {
        GenericModel::outputs_are_states(self)
    }

    fn jacobians(&self, x: &[f64], u: &[f64], a: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
        // All n + m unit directions at once: ⌈(n + m)/4⌉ vector-dual passes instead of n + m
        // scalar-dual ones.
        let (n, m) = (x.len(), u.len());
        let d = n + m;
        let mut state_seeds = vec![0.0; n * d];
        let mut input_seeds = vec![0.0; m * d];
        for i in 0..n {
            state_seeds[i * d + i] = 1.0;
        }
        for l in 0..m {
            input_seeds[l * d + n + l] = 1.0;
        }
        let mut x_next = vec![0.0; n];
        let mut tangents = vec![0.0; n * d];
        super::tangent::step_tangents(
            self,
            x,
            u,
            &state_seeds,
            &input_seeds,
            d,
            &mut x_next,
            &mut tangents,
        );
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = tangents[i * d + j];
            }
            for l in 0..m {
                b[(i, l)] = tangents[i * d + n + l];
            }
        }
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
        let p = GenericModel::info(self).output_dim();
        dual_jacobian(x, p, c, |z: &[Dual64], out: &mut [Dual64]| {
            self.generic_output(z, out)
        });
    }

    fn parameters(&self) -> Vec<Parameter> {
        GenericModel::parameters(self)
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        GenericModel::set_parameter(self, name, value)
    }

    fn clone_box(&self) -> Box<dyn DiscreteModel> {
        Box::new(self.clone())
    }
}
