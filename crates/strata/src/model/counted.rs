//! A discrete model that counts its evaluations, for `strata bench`'s "model evaluations per
//! step" (the work a controller asks of the model, separate from its own linear algebra).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::DMatrix;

use super::{DiscreteModel, ModelInfo, Parameter};
use crate::error::ModelError;

/// Evaluation counters shared by a [`Counted`] model and all its clones.
#[derive(Debug, Default)]
pub struct ModelCounts {
    steps: AtomicU64,
    tangent_passes: AtomicU64,
    tangent_directions: AtomicU64,
    jacobians: AtomicU64,
    outputs: AtomicU64,
    output_jacobians: AtomicU64,
}

/// A snapshot of [`ModelCounts`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Evaluations {
    /// Calls of `F(x, u)` in `f64` ([`DiscreteModel::step`]).
    pub steps: u64,
    /// Calls of [`DiscreteModel::step_tangents`] (one step with forward sensitivities).
    pub tangent_passes: u64,
    /// Tangent directions carried by those calls, summed.
    pub tangent_directions: u64,
    /// Calls of [`DiscreteModel::jacobians`] (`A`, `B`).
    pub jacobians: u64,
    /// Calls of [`DiscreteModel::output`].
    pub outputs: u64,
    /// Calls of [`DiscreteModel::output_jacobian`].
    pub output_jacobians: u64,
}

impl Evaluations {
    /// `self − earlier`, entry by entry.
    pub fn since(&self, earlier: &Self) -> Self {
        Self {
            steps: self.steps - earlier.steps,
            tangent_passes: self.tangent_passes - earlier.tangent_passes,
            tangent_directions: self.tangent_directions - earlier.tangent_directions,
            jacobians: self.jacobians - earlier.jacobians,
            outputs: self.outputs - earlier.outputs,
            output_jacobians: self.output_jacobians - earlier.output_jacobians,
        }
    }
}

impl ModelCounts {
    /// The counts so far.
    pub fn snapshot(&self) -> Evaluations {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        Evaluations {
            steps: get(&self.steps),
            tangent_passes: get(&self.tangent_passes),
            tangent_directions: get(&self.tangent_directions),
            jacobians: get(&self.jacobians),
            outputs: get(&self.outputs),
            output_jacobians: get(&self.output_jacobians),
        }
    }
}

fn bump(counter: &AtomicU64, by: u64) {
    counter.fetch_add(by, Ordering::Relaxed);
}

/// `inner`, with every evaluation counted in shared [`ModelCounts`]; clones (a controller's
/// estimator gets one) count into the same counters. Each call costs one more virtual call
/// and an atomic increment: time a run without it.
#[derive(Debug)]
pub struct Counted {
    inner: Box<dyn DiscreteModel>,
    counts: Arc<ModelCounts>,
}

impl Counted {
    /// Wraps `inner`, counting into `counts`.
    pub fn new(inner: Box<dyn DiscreteModel>, counts: Arc<ModelCounts>) -> Self {
        Self { inner, counts }
    }
}

impl DiscreteModel for Counted {
    fn info(&self) -> &ModelInfo {
        self.inner.info()
    }

    fn sample_time(&self) -> f64 {
        self.inner.sample_time()
    }

    fn step(&self, x: &[f64], u: &[f64], x_next: &mut [f64]) {
        bump(&self.counts.steps, 1);
        self.inner.step(x, u, x_next);
    }

    fn output(&self, x: &[f64], y: &mut [f64]) {
        bump(&self.counts.outputs, 1);
        self.inner.output(x, y);
    }

    fn outputs_are_states(&self) -> bool {
        self.inner.outputs_are_states()
    }

    fn jacobians(&self, x: &[f64], u: &[f64], a: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
        bump(&self.counts.jacobians, 1);
        self.inner.jacobians(x, u, a, b);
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
        bump(&self.counts.tangent_passes, 1);
        bump(&self.counts.tangent_directions, directions as u64);
        self.inner.step_tangents(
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
        bump(&self.counts.output_jacobians, 1);
        self.inner.output_jacobian(x, c);
    }

    fn parameters(&self) -> Vec<Parameter> {
        self.inner.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        self.inner.set_parameter(name, value)
    }

    fn clone_box(&self) -> Box<dyn DiscreteModel> {
        Box::new(Self {
            inner: self.inner.clone_box(),
            counts: Arc::clone(&self.counts),
        })
    }
}
