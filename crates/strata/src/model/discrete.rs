//! The discrete-time model every controller and the simulator work with.

use nalgebra::DMatrix;

use super::{ModelInfo, Parameter, finite_difference_jacobians, finite_difference_output_jacobian};
use crate::error::ModelError;

/// A discrete-time model `x(k+1) = F(x(k), u(k))`, `y(k) = g(x(k))`, evaluated in `f64`.
///
/// This trait is object safe: the simulator holds the plant and the controllers hold their
/// prediction models as `Box<dyn DiscreteModel>`, so a plant and a controller's model may differ
/// (parameters, substeps, integrator) to simulate model mismatch.
///
/// `step` and `output` are required; the Jacobians default to central finite differences and
/// are overridden with exact forward-mode derivatives by [`Discretized`](super::Discretized)
/// and [`ExactDiscrete`](super::ExactDiscrete).
pub trait DiscreteModel: Send + Sync {
    /// Names, units and dimensions.
    fn info(&self) -> &ModelInfo;
    /// Sample time `Ts` in seconds.
    fn sample_time(&self) -> f64;
    /// Writes `F(x, u)` into `x_next`.
    fn step(&self, x: &[f64], u: &[f64], x_next: &mut [f64]);
    /// Writes `g(x)` into `y`.
    fn output(&self, x: &[f64], y: &mut [f64]);
    /// Whether `g(x) = x`, so that a prediction may copy states instead of calling
    /// [`output`](Self::output).
    fn outputs_are_states(&self) -> bool {
        false
    }
    /// Writes `A = ∂F/∂x` (n×n) and `B = ∂F/∂u` (n×m) at `(x, u)`.
    fn jacobians(&self, x: &[f64], u: &[f64], a: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
        finite_difference_jacobians(self, x, u, a, b);
    }
    /// One step with forward sensitivities along `directions` tangent directions: writes
    /// `x_next = F(x, u)` and `next_tangents = A·state_tangents + B·input_tangents`, where the
    /// tangent arrays are row-major (`n×directions`, `m×directions`, `n×directions`: entry
    /// `(i, c)` at `i·directions + c`). This is the LTV sensitivity recursion
    /// `S_{k+1} = A_k·S_k + B_k·E_k` without forming `A_k`, `B_k`. The default forms them with
    /// [`jacobians`](Self::jacobians); the built-in wrappers propagate all directions through
    /// the integrator with vector dual numbers.
    #[allow(clippy::too_many_arguments)]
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
        let (n, m) = (x.len(), u.len());
        let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
        self.step(x, u, x_next);
        self.jacobians(x, u, &mut a, &mut b);
        for i in 0..n {
            for c in 0..directions {
                let mut v = 0.0;
                for q in 0..n {
                    v += a[(i, q)] * state_tangents[q * directions + c];
                }
                for l in 0..m {
                    v += b[(i, l)] * input_tangents[l * directions + c];
                }
                next_tangents[i * directions + c] = v;
            }
        }
    }
    /// Writes `C = ∂g/∂x` (p×n) at `x`.
    fn output_jacobian(&self, x: &[f64], c: &mut DMatrix<f64>) {
        finite_difference_output_jacobian(self, x, c);
    }
    /// Current parameter values. Default: none.
    fn parameters(&self) -> Vec<Parameter> {
        Vec::new()
    }
    /// Sets a parameter by name; unknown names and invalid values are errors. Default: every
    /// name is unknown.
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        super::dynamics::no_parameter(self.info(), name, value)
    }
    /// A boxed copy (models are cloned to give a controller its own prediction model).
    fn clone_box(&self) -> Box<dyn DiscreteModel>;

    /// Allocating convenience for [`step`](Self::step).
    fn next_state(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let mut next = vec![0.0; x.len()];
        self.step(x, u, &mut next);
        next
    }
    /// Allocating convenience for [`output`](Self::output).
    fn output_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.info().output_dim()];
        self.output(x, &mut y);
        y
    }
}

impl Clone for Box<dyn DiscreteModel> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

impl std::fmt::Debug for dyn DiscreteModel + '_ {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "DiscreteModel({}, Ts = {} s)",
            self.info().name,
            self.sample_time()
        )
    }
}
