//! PANOC's workspace and its solve: plain PANOC on the input box, or Optimization Engine's
//! augmented Lagrangian around it when there are rate or output bounds.

use std::cell::RefCell;

use optimization_engine::Problem;
use optimization_engine::alm::{AlmCache, AlmFactory, AlmProblem, NO_JACOBIAN_MAPPING, NO_MAPPING};
use optimization_engine::constraints::{NoConstraints, Rectangle};
use optimization_engine::core::ExitStatus;
use optimization_engine::panoc::{PANOCCache, PANOCOptimizer};

use super::evaluation::{Evaluation, Scratch};
use super::rows::Rows;
use crate::control::ControlStatus;
use crate::model::DiscreteModel;
use crate::predict::{GradientBuffers, MovePlan, PredictionDims, StepJacobians, TrackingTerms};
use crate::problem::{Bounds, OutputLimit, Tracking};
use crate::solve::Termination;

/// L-BFGS memory of PANOC.
const LBFGS_MEMORY: usize = 10;

/// Initial ALM penalty of every solve (Optimization Engine's default is 10).
const INITIAL_PENALTY: f64 = 10.0;

/// PANOC's cache, or the ALM's (which holds one) when there are rate or output bounds.
#[derive(Debug)]
enum Cache {
    Plain(PANOCCache),
    Alm(AlmCache),
}

impl Cache {
    /// For `n` decisions and `n1` constraint rows.
    fn new(n: usize, tolerance: f64, n1: usize) -> Self {
        let panoc = PANOCCache::new(n.max(1), tolerance, LBFGS_MEMORY);
        if n1 > 0 {
            Self::Alm(AlmCache::new(panoc, n1, 0))
        } else {
            Self::Plain(panoc)
        }
    }
}

/// Buffers of the PANOC solve, allocated once.
#[derive(Debug)]
pub(crate) struct PanocWorkspace {
    cache: Cache,
    tolerance: f64,
    constraint_tolerance: f64,
    max_outer_iterations: usize,
    /// The levels (`cols`) then the slacks.
    z: Vec<f64>,
    low: Vec<f64>,
    high: Vec<f64>,
    rows: Rows,
    scratch: RefCell<Scratch>,
}

impl Clone for PanocWorkspace {
    fn clone(&self) -> Self {
        let n = self.z.len();
        let n1 = self.rows.rows.len();
        Self {
            cache: Cache::new(n, self.tolerance, n1),
            tolerance: self.tolerance,
            constraint_tolerance: self.constraint_tolerance,
            max_outer_iterations: self.max_outer_iterations,
            z: self.z.clone(),
            low: self.low.clone(),
            high: self.high.clone(),
            rows: self.rows.clone(),
            scratch: RefCell::new(self.scratch.borrow().clone()),
        }
    }
}

/// The outcome of one PANOC solve.
pub(crate) struct PanocResult {
    pub status: ControlStatus,
    pub iterations: usize,
    pub objective: f64,
    pub residual: f64,
}

/// The settings of the workspace.
pub(crate) struct PanocSettings {
    pub tolerance: f64,
    pub constraint_tolerance: f64,
    pub max_outer_iterations: usize,
}

impl PanocWorkspace {
    /// The workspace of a problem with these bounds; the input box is given scaled.
    pub fn new(
        d: PredictionDims,
        settings: PanocSettings,
        bounds: &Bounds,
        limits: &[OutputLimit],
        scales: &[f64],
    ) -> Self {
        let cols = d.cols();
        let rows = Rows::new(d, bounds, limits, scales);
        let n = cols + rows.slacks.len();
        let mut low = vec![0.0; n];
        let mut high = vec![f64::INFINITY; n];
        for c in 0..cols {
            let (l, s) = (c % d.m, scales[c % d.m]);
            low[c] = bounds.input[l].low / s;
            high[c] = bounds.input[l].high / s;
        }
        let n1 = rows.rows.len();
        Self {
            cache: Cache::new(n, settings.tolerance, n1),
            tolerance: settings.tolerance,
            constraint_tolerance: settings.constraint_tolerance,
            max_outer_iterations: settings.max_outer_iterations,
            z: vec![0.0; n],
            low,
            high,
            scratch: RefCell::new(Scratch {
                at: vec![f64::NAN; cols],
                finite: false,
                jacobians_ready: false,
                plan: vec![0.0; d.n2 * d.m],
                states: vec![0.0; (d.n2 + 1) * d.n],
                outputs: vec![0.0; d.n2 * d.p],
                shifted: vec![0.0; d.n2 * d.p],
                cotangents: vec![0.0; d.n2 * d.p],
                row_gradient: vec![0.0; cols],
                jacobians: StepJacobians::new(d),
                gradient: GradientBuffers::new(d),
            }),
            rows,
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
        termination: &Termination,
    ) -> PanocResult {
        let m = scales.len();
        let samples = plan.len() / m;
        let moves = move_plan.moves_per_input();
        let cols = moves * m;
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
        // The slacks start at zero.
        self.z[cols..].fill(0.0);
        let evaluation = Evaluation {
            model,
            move_plan,
            tracking,
            terms,
            x0,
            scales,
            rows: &self.rows,
            scratch: &self.scratch,
            cols,
        };
        // The starting plan (inside the box) must give a finite prediction.
        if !evaluation.finite_at(&self.z) {
            return PanocResult::failed(ControlStatus::NumericalFailure);
        }
        let cost = |z: &[f64], c: &mut f64| evaluation.cost(z, c);
        let gradient = |z: &[f64], g: &mut [f64]| evaluation.gradient(z, g);
        let time_left = match termination.time_left() {
            Some(left) if left.is_zero() => return PanocResult::failed(ControlStatus::OutOfTime),
            left => left,
        };
        let bounds = Rectangle::new(Some(&self.low), Some(&self.high));
        let solved = match &mut self.cache {
            Cache::Plain(cache) => {
                let problem = Problem::new(&bounds, gradient, cost);
                let mut optimizer =
                    PANOCOptimizer::new(problem, cache).with_max_iter(termination.max_iterations);
                if let Some(left) = time_left {
                    optimizer = optimizer.with_max_duration(left);
                }
                optimizer.solve(&mut self.z).map(|status| PanocResult {
                    status: control_status(status.exit_status()),
                    iterations: status.iterations(),
                    objective: status.cost_value(),
                    residual: status.norm_fpr(),
                })
            }
            Cache::Alm(alm) => {
                let rows = &self.rows;
                let f1 = |z: &[f64], out: &mut [f64]| evaluation.f1(z, out);
                let jf1_transpose = |z: &[f64], dual: &[f64], out: &mut [f64]| {
                    evaluation.jf1_transpose(z, dual, out)
                };
                let factory = AlmFactory::new(
                    cost,
                    gradient,
                    Some(f1),
                    Some(jf1_transpose),
                    NO_MAPPING,
                    NO_JACOBIAN_MAPPING,
                    Some(Rectangle::new(Some(&rows.low), Some(&rows.high))),
                    0,
                );
                let problem = AlmProblem::new(
                    bounds,
                    Some(Rectangle::new(Some(&rows.low), Some(&rows.high))),
                    Some(NoConstraints::new()),
                    |z: &[f64], xi: &[f64], c: &mut f64| factory.psi(z, xi, c),
                    |z: &[f64], xi: &[f64], g: &mut [f64]| factory.d_psi(z, xi, g),
                    Some(f1),
                    NO_MAPPING,
                    rows.rows.len(),
                    0,
                );
                let mut optimizer = optimization_engine::alm::AlmOptimizer::new(alm, problem)
                    .with_max_outer_iterations(self.max_outer_iterations)
                    .with_max_inner_iterations(termination.max_iterations)
                    .with_epsilon_tolerance(self.tolerance)
                    .with_delta_tolerance(self.constraint_tolerance)
                    .with_initial_penalty(INITIAL_PENALTY)
                    .with_initial_lagrange_multipliers(&rows.zeros);
                if let Some(left) = time_left {
                    optimizer = optimizer.with_max_duration(left);
                }
                optimizer.solve(&mut self.z).map(|status| PanocResult {
                    status: control_status(status.exit_status()),
                    iterations: status.num_inner_iterations(),
                    objective: status.cost(),
                    residual: status.last_problem_norm_fpr(),
                })
            }
        };
        // A solution is inside the box; its prediction must be finite too.
        match solved {
            Ok(result) if evaluation.finite_at(&self.z) => {
                evaluation.write_plan(&self.z, plan);
                result
            }
            _ => PanocResult::failed(ControlStatus::NumericalFailure),
        }
    }
}

impl PanocResult {
    fn failed(status: ControlStatus) -> Self {
        Self {
            status,
            iterations: 0,
            objective: f64::NAN,
            residual: f64::NAN,
        }
    }
}

fn control_status(status: ExitStatus) -> ControlStatus {
    match status {
        ExitStatus::Converged => ControlStatus::Solved,
        ExitStatus::NotConvergedIterations => ControlStatus::MaxIterations,
        ExitStatus::NotConvergedOutOfTime => ControlStatus::OutOfTime,
    }
}
