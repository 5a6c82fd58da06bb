//! The exact step Jacobians of the discretised model along a base trajectory (SPEC B.2, B.3):
//! `A_k = ∂F/∂x` and `B_k = ∂F/∂u` at `(x(t+k|t), u_base(t+k|t))`, `k = 0..N2−1`, and
//! `C_k = ∂g/∂x` at `x(t+k|t)`, `k = N1..N2`, taken once per iterate and shared by the two
//! consumers that need them: the forward sensitivities `S_{k+1} = A_k·S_k + B_k·E_k` (when the
//! decisions outnumber the `n + m` directions of `[A_k | B_k]`, forming the Jacobians is the
//! cheaper pass) and the discrete adjoint `λ_k = A_kᵀ·λ_{k+1} + C_kᵀ·e_k` of the gradient. An
//! SQP iterate that needs both `G` and the gradient thus pays one pass of `n + m` directions
//! through the integrator, not two.

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::PredictionDims;
use super::sensitivity::unit_seeds;
use crate::model::{DiscreteModel, all_finite};

/// `[A_k | B_k]` and `C_k` along one base trajectory, in buffers allocated once.
#[derive(Debug, Clone)]
pub struct StepJacobians {
    dims: PredictionDims,
    /// `[A_k | B_k]`, `n × (n + m)` row-major per sample `k = 0..N2−1`.
    ab: Vec<f64>,
    /// `C_k`, `p × n` column-major per sample `k = 1..N2` (filled from `N1` on; empty when the
    /// outputs are the states).
    c: Vec<f64>,
    identity: bool,
    state_seeds: Vec<f64>,
    input_seeds: Vec<f64>,
    x_next: Vec<f64>,
    output_jacobian: DMatrix<f64>,
}

impl StepJacobians {
    /// Buffers for these dimensions.
    pub fn new(d: PredictionDims) -> Self {
        let directions = d.n + d.m;
        Self {
            dims: d,
            ab: vec![0.0; d.n2 * d.n * directions],
            c: vec![0.0; d.n2 * d.p * d.n],
            identity: false,
            state_seeds: unit_seeds(d.n, directions, 0),
            input_seeds: unit_seeds(d.m, directions, d.n),
            x_next: vec![0.0; d.n],
            output_jacobian: DMatrix::zeros(d.p, d.n),
        }
    }

    /// Takes the Jacobians along the base states `states` (`x(t+k|t)`, `k = 0..N2`, from
    /// [`rollout`](super::rollout)) and the base plan `base`; returns whether they are finite.
    pub fn compute<M: DiscreteModel + ?Sized>(
        &mut self,
        model: &M,
        states: &[f64],
        base: &[f64],
    ) -> bool {
        let d = self.dims;
        let (n, m, p) = (d.n, d.m, d.p);
        let directions = n + m;
        let block = n * directions;
        self.identity = p == n && model.outputs_are_states();
        for k in 0..d.n2 {
            model.step_tangents(
                &states[k * n..(k + 1) * n],
                &base[k * m..(k + 1) * m],
                &self.state_seeds,
                &self.input_seeds,
                directions,
                &mut self.x_next,
                &mut self.ab[k * block..(k + 1) * block],
            );
        }
        self.output_jacobians(model, states)
    }

    /// The rollout of `plan` from `x0` and the Jacobians along it in one pass through the
    /// integrator: the states `x(t+k|t)`, `k = 0..N2`, are the values of the tangent
    /// integration (the real parts of the dual numbers), the outputs those of each state.
    /// They are [`rollout`](super::rollout)'s to rounding: bit for bit where the model's
    /// operations on dual numbers compute their values as on plain numbers (the CSTR), not
    /// quite where it divides by a dual number, whose value `num-dual` forms as `a·(1/b)`
    /// (the robot's last bit). Returns whether the states and outputs are finite, then whether
    /// the Jacobians are.
    pub fn rollout_and_compute<M: DiscreteModel + ?Sized>(
        &mut self,
        model: &M,
        x0: &[f64],
        plan: &[f64],
        states: &mut [f64],
        outputs: &mut [f64],
    ) -> (bool, bool) {
        let d = self.dims;
        let (n, m, p) = (d.n, d.m, d.p);
        let directions = n + m;
        let block = n * directions;
        self.identity = p == n && model.outputs_are_states();
        states[..n].copy_from_slice(x0);
        for k in 0..d.n2 {
            let (done, rest) = states.split_at_mut((k + 1) * n);
            model.step_tangents(
                &done[k * n..],
                &plan[k * m..(k + 1) * m],
                &self.state_seeds,
                &self.input_seeds,
                directions,
                &mut rest[..n],
                &mut self.ab[k * block..(k + 1) * block],
            );
            model.output(&rest[..n], &mut outputs[k * p..(k + 1) * p]);
        }
        let trajectory = all_finite(&states[..(d.n2 + 1) * n]) && all_finite(&outputs[..d.n2 * p]);
        (trajectory, self.output_jacobians(model, states))
    }

    /// `C_k` along `states` (unless the outputs are the states); whether every Jacobian is
    /// finite.
    fn output_jacobians<M: DiscreteModel + ?Sized>(&mut self, model: &M, states: &[f64]) -> bool {
        let d = self.dims;
        let (n, p) = (d.n, d.p);
        if !self.identity {
            for sample in d.n1.max(1)..=d.n2 {
                model.output_jacobian(
                    &states[sample * n..(sample + 1) * n],
                    &mut self.output_jacobian,
                );
                self.c[(sample - 1) * p * n..sample * p * n]
                    .copy_from_slice(self.output_jacobian.as_slice());
            }
        }
        // `C` only where it is not `I`.
        all_finite(&self.ab) && (self.identity || all_finite(&self.c))
    }

    /// The dimensions.
    pub fn dims(&self) -> PredictionDims {
        self.dims
    }

    /// `[A_k | B_k]` of sample `k`: row `i` holds `∂F_i/∂x` then `∂F_i/∂u`.
    pub fn state_and_input(&self, k: usize) -> &[f64] {
        let block = self.dims.n * (self.dims.n + self.dims.m);
        &self.ab[k * block..(k + 1) * block]
    }

    /// `C_k` of sample `k ≥ N1` (`p × n`, column-major), or `None` when the outputs are the
    /// states (`C = I`).
    pub fn output(&self, sample: usize) -> Option<&[f64]> {
        if self.identity {
            return None;
        }
        let size = self.dims.p * self.dims.n;
        Some(&self.c[(sample - 1) * size..sample * size])
    }
}
