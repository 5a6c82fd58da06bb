//! The second NLP solver of the NMPC controller: PANOC from Optimization Engine (pure Rust,
//! MIT/Apache) on the same single-shooting problem and the same exact gradient, for
//! cross-checks. Decisions are the scaled input levels of the plan's moves, `z = v/s`, inside
//! the input box; rate and output bounds are not handled by it (an error at construction).

use std::cell::RefCell;
use std::time::Instant;

use optimization_engine::constraints::Rectangle;
use optimization_engine::core::ExitStatus;
use optimization_engine::panoc::{PANOCCache, PANOCOptimizer};
use optimization_engine::{Problem, SolverError};

use crate::control::ControlStatus;
use crate::model::DiscreteModel;
use crate::predict::{
    GradientBuffers, GradientMethod, MovePlan, PredictionDims, TrackingTerms, rollout,
    tracking_gradient,
};
use crate::problem::Tracking;

/// L-BFGS memory of PANOC.
const LBFGS_MEMORY: usize = 10;

/// Buffers of the PANOC solve, allocated once.
#[derive(Debug)]
pub(super) struct PanocWorkspace {
    cache: PANOCCache,
    tolerance: f64,
    z: Vec<f64>,
    low: Vec<f64>,
    high: Vec<f64>,
    scratch: RefCell<Scratch>,
}

impl Clone for PanocWorkspace {
    fn clone(&self) -> Self {
        let n = self.z.len();
        Self {
            cache: PANOCCache::new(n.max(1), self.tolerance, LBFGS_MEMORY),
            tolerance: self.tolerance,
            z: self.z.clone(),
            low: self.low.clone(),
            high: self.high.clone(),
            scratch: RefCell::new(self.scratch.borrow().clone()),
        }
    }
}

#[derive(Debug, Clone)]
struct Scratch {
    plan: Vec<f64>,
    states: Vec<f64>,
    outputs: Vec<f64>,
    shifted: Vec<f64>,
    gradient: GradientBuffers,
}

/// The outcome of one PANOC solve.
pub(super) struct PanocResult {
    pub status: ControlStatus,
    pub iterations: usize,
    pub objective: f64,
    pub residual: f64,
}

impl PanocWorkspace {
    pub fn new(d: PredictionDims, tolerance: f64, low: Vec<f64>, high: Vec<f64>) -> Self {
        let n = d.cols();
        Self {
            cache: PANOCCache::new(n.max(1), tolerance, LBFGS_MEMORY),
            tolerance,
            z: vec![0.0; n],
            low,
            high,
            scratch: RefCell::new(Scratch {
                plan: vec![0.0; d.n2 * d.m],
                states: vec![0.0; (d.n2 + 1) * d.n],
                outputs: vec![0.0; d.n2 * d.p],
                shifted: vec![0.0; d.n2 * d.p],
                gradient: GradientBuffers::new(d),
            }),
        }
    }

    /// Solves from the levels of `plan` (in and out: the solution's plan), with the objective
    /// `tracking`, the references and offset of `terms`, from `x0`.
    #[allow(clippy::too_many_arguments)]
    pub fn solve<M: DiscreteModel + ?Sized>(
        &mut self,
        model: &M,
        move_plan: &MovePlan,
        tracking: &Tracking,
        terms: &TrackingTerms<'_>,
        x0: &[f64],
        scales: &[f64],
        plan: &mut [f64],
        max_iterations: usize,
        deadline: Option<Instant>,
    ) -> PanocResult {
        let m = scales.len();
        let samples = plan.len() / m;
        let moves = move_plan.moves_per_input();
        let start = |q: usize| {
            (0..samples)
                .find(|&k| move_plan.move_at(k) == q)
                .unwrap_or(0)
        };
        for q in 0..moves {
            for l in 0..m {
                self.z[q * m + l] = plan[start(q) * m + l] / scales[l];
            }
        }
        let write_plan = |z: &[f64], out: &mut [f64]| {
            for k in 0..samples {
                let q = move_plan.move_at(k);
                for l in 0..m {
                    out[k * m + l] = z[q * m + l] * scales[l];
                }
            }
        };
        let horizon = move_plan.horizon();
        let scratch = &self.scratch;
        let cost = |z: &[f64], c: &mut f64| -> Result<(), SolverError> {
            let mut s = scratch.borrow_mut();
            let Scratch {
                plan,
                states,
                outputs,
                shifted,
                ..
            } = &mut *s;
            write_plan(z, plan);
            if !rollout(model, x0, plan, states, outputs) {
                return Err(SolverError::NotFiniteComputation(
                    "the model left the finite range",
                ));
            }
            for (y, (o, v)) in shifted
                .iter_mut()
                .zip(outputs.iter().zip(terms.offset.iter().cycle()))
            {
                *y = o + v;
            }
            *c = tracking.cost(horizon, shifted, plan, terms.reference, terms.previous);
            Ok(())
        };
        let gradient = |z: &[f64], g: &mut [f64]| -> Result<(), SolverError> {
            let mut s = scratch.borrow_mut();
            let Scratch {
                plan,
                states,
                outputs,
                gradient,
                ..
            } = &mut *s;
            write_plan(z, plan);
            if !rollout(model, x0, plan, states, outputs)
                || !tracking_gradient(
                    model,
                    move_plan,
                    GradientMethod::Adjoint,
                    terms,
                    states,
                    plan,
                    outputs,
                    gradient,
                    g,
                )
            {
                return Err(SolverError::NotFiniteComputation(
                    "the model left the finite range",
                ));
            }
            for (c, v) in g.iter_mut().enumerate() {
                *v *= scales[c % m];
            }
            Ok(())
        };
        let bounds = Rectangle::new(Some(&self.low), Some(&self.high));
        let problem = Problem::new(&bounds, gradient, cost);
        let mut optimizer =
            PANOCOptimizer::new(problem, &mut self.cache).with_max_iter(max_iterations);
        if let Some(deadline) = deadline {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return PanocResult {
                    status: ControlStatus::OutOfTime,
                    iterations: 0,
                    objective: f64::NAN,
                    residual: f64::NAN,
                };
            }
            optimizer = optimizer.with_max_duration(left);
        }
        match optimizer.solve(&mut self.z) {
            Ok(status) => {
                write_plan(&self.z, plan);
                PanocResult {
                    status: match status.exit_status() {
                        ExitStatus::Converged => ControlStatus::Solved,
                        ExitStatus::NotConvergedIterations => ControlStatus::MaxIterations,
                        ExitStatus::NotConvergedOutOfTime => ControlStatus::OutOfTime,
                    },
                    iterations: status.iterations(),
                    objective: status.cost_value(),
                    residual: status.norm_fpr(),
                }
            }
            Err(_) => PanocResult {
                status: ControlStatus::NumericalFailure,
                iterations: 0,
                objective: f64::NAN,
                residual: f64::NAN,
            },
        }
    }
}
