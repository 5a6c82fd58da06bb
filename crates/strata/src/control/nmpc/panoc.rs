//! The second NLP solver of the NMPC controller: PANOC from Optimization Engine (pure Rust,
//! MIT/Apache) on the same single-shooting problem and the same exact gradient, for
//! cross-checks. Decisions are the scaled input levels of the plan's moves, `z = v/s`, inside
//! the input box. Without rate or output bounds that is the whole problem and PANOC solves it
//! directly. With them, Optimization Engine's augmented Lagrangian (ALM) wraps PANOC: the
//! constraints become `F1(z, σ) ∈ C`, row by row and scaled,
//! - `Δu_l` at the first sample of each move, `(v_q − v_{q−1})/s_l ∈ [Δu_min, Δu_max]/s_l`
//!   (`v_{−1} = u(t−1)`);
//! - a hard output bound, `(y_i(k) + d_i)/w_i ∈ [y_min, y_max]/w_i` at every sample of the cost;
//! - a soft output bound, with one slack `σ_i ≥ 0` per output as in the SQP's QP,
//!   `(y_i(k) + d_i − σ_i)/w_i ≤ y_max/w_i` and `(y_i(k) + d_i + σ_i)/w_i ≥ y_min/w_i`, and
//!   the slack cost `ρ·σ_i² + ρ₁·σ_i` added to the objective; the decision is `√ρ·σ_i`, whose
//!   cost has curvature 2 (PANOC stops on `γ·‖fixed-point residual‖`, and a step `γ` as small
//!   as `1/ρ` would stop it before the levels have moved);
//!
//! with `w_i` the output's scale (the width of its bounds, else the larger finite bound, at
//! least 1). PANOC also evaluates the cost at points outside the input box (only its half steps
//! are projected: the L-BFGS step is not), where a model driven by inputs far beyond their
//! bounds may leave the finite range; there the cost is [`OUTSIDE`] with a zero gradient, so
//! that the line search backs off towards the projected step (Optimization Engine would
//! otherwise abandon the solve). Inside the box, and so at every solution, the cost is the
//! model's. `JF1ᵀ·d` of the output rows is one adjoint sweep over the step Jacobians
//! ([`output_gradient_from_jacobians`]); a rollout and the Jacobians are kept for the last
//! point, since Optimization Engine asks for the cost, the gradient, `F1` and `JF1ᵀ·d` at the
//! same point in turn. Every solve starts from zero multipliers (a row's multiplier of the
//! previous sample belongs to another instant).

use std::cell::RefCell;
use crate::solve::Termination;

use optimization_engine::alm::{AlmCache, AlmFactory, AlmProblem, NO_JACOBIAN_MAPPING, NO_MAPPING};
use optimization_engine::constraints::{NoConstraints, Rectangle};
use optimization_engine::core::ExitStatus;
use optimization_engine::panoc::{PANOCCache, PANOCOptimizer};
use optimization_engine::{Problem, SolverError};

use crate::control::ControlStatus;
use crate::model::DiscreteModel;
use crate::predict::{
    GradientBuffers, MovePlan, PredictionDims, StepJacobians, TrackingTerms,
    output_gradient_from_jacobians, rollout, tracking_gradient_from_jacobians,
};
use crate::problem::{Bounds, OutputLimit, Tracking};

/// L-BFGS memory of PANOC.
const LBFGS_MEMORY: usize = 10;

/// Initial ALM penalty of every solve (Optimization Engine's default is 10).
const INITIAL_PENALTY: f64 = 10.0;

/// The cost where the model is not finite (far outside the input box): large, with room
/// for the ALM's penalty terms.
const OUTSIDE: f64 = 1e150;

/// One row of `F1`.
#[derive(Debug, Clone, Copy)]
enum Row {
    /// `z_{q,l} − z_{q−1,l}` (`z_{−1,l} = u_l(t−1)/s_l`).
    Rate { q: usize, l: usize },
    /// `(y_i(k) + d_i + sign·σ)/w_i` with `√ρ·σ` the decision `slack` (none for a hard bound).
    Output {
        k: usize,
        i: usize,
        slack: Option<(usize, f64)>,
    },
}

/// The constraint rows of `F1` and the set `C`.
#[derive(Debug, Clone)]
struct Rows {
    rows: Vec<Row>,
    low: Vec<f64>,
    high: Vec<f64>,
    /// `w_i` per output.
    output_scales: Vec<f64>,
    /// `(ρ₁/√ρ, 1/√ρ)` per slack decision `√ρ·σ`, after the `cols` level decisions.
    slacks: Vec<(f64, f64)>,
    /// The multipliers every solve starts from (a row's multiplier of the previous sample
    /// belongs to another instant).
    zeros: Vec<f64>,
}

impl Rows {
    fn new(d: PredictionDims, bounds: &Bounds, limits: &[OutputLimit], scales: &[f64]) -> Self {
        let mut out = Self {
            rows: Vec::new(),
            low: Vec::new(),
            high: Vec::new(),
            output_scales: bounds
                .output
                .iter()
                .map(|b| {
                    let width = b.high - b.low;
                    let scale = if width.is_finite() {
                        width
                    } else {
                        [b.low, b.high]
                            .into_iter()
                            .filter(|v| v.is_finite())
                            .fold(0.0f64, |a, v| a.max(v.abs()))
                    };
                    scale.max(1.0)
                })
                .collect(),
            slacks: Vec::new(),
            zeros: Vec::new(),
        };
        for q in 0..d.moves {
            for (l, rate) in bounds.input_rate.iter().enumerate() {
                if !rate.is_unbounded() {
                    out.push(
                        Row::Rate { q, l },
                        rate.low / scales[l],
                        rate.high / scales[l],
                    );
                }
            }
        }
        for (i, b) in bounds.output.iter().enumerate() {
            if b.is_unbounded() {
                continue;
            }
            let w = out.output_scales[i];
            let slack = match limits.get(i).copied().unwrap_or_default() {
                OutputLimit::Hard => None,
                OutputLimit::Soft { quadratic, linear } => {
                    let root = quadratic.sqrt();
                    out.slacks.push((linear / root, 1.0 / root));
                    Some(d.cols() + out.slacks.len() - 1)
                }
            };
            for k in d.n1..=d.n2 {
                match slack {
                    None => out.push(Row::Output { k, i, slack: None }, b.low / w, b.high / w),
                    Some(s) => {
                        if b.high.is_finite() {
                            let row = Row::Output {
                                k,
                                i,
                                slack: Some((s, -1.0)),
                            };
                            out.push(row, f64::NEG_INFINITY, b.high / w);
                        }
                        if b.low.is_finite() {
                            let row = Row::Output {
                                k,
                                i,
                                slack: Some((s, 1.0)),
                            };
                            out.push(row, b.low / w, f64::INFINITY);
                        }
                    }
                }
            }
        }
        out.zeros = vec![0.0; out.rows.len()];
        out
    }

    fn push(&mut self, row: Row, low: f64, high: f64) {
        self.rows.push(row);
        self.low.push(low);
        self.high.push(high);
    }
}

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
pub(super) struct PanocWorkspace {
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

/// The rollout and the step Jacobians at the last point asked for.
#[derive(Debug, Clone)]
struct Scratch {
    /// The levels the rollout is of (NaN: none yet).
    at: Vec<f64>,
    finite: bool,
    jacobians_ready: bool,
    plan: Vec<f64>,
    states: Vec<f64>,
    outputs: Vec<f64>,
    shifted: Vec<f64>,
    cotangents: Vec<f64>,
    row_gradient: Vec<f64>,
    jacobians: StepJacobians,
    gradient: GradientBuffers,
}

/// The outcome of one PANOC solve.
pub(super) struct PanocResult {
    pub status: ControlStatus,
    pub iterations: usize,
    pub objective: f64,
    pub residual: f64,
}

/// The settings of the workspace.
pub(super) struct PanocSettings {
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
        let write_plan = |z: &[f64], out: &mut [f64]| {
            for k in 0..samples {
                let q = move_plan.move_at(k);
                for l in 0..m {
                    out[k * m + l] = z[q * m + l] * scales[l];
                }
            }
        };
        let horizon = move_plan.horizon();
        let rows = &self.rows;
        let scratch = &self.scratch;

        let not_finite = || SolverError::NotFiniteComputation("the model left the finite range");
        // The rollout at `z`, reused while `z` does not change.
        let roll = |s: &mut Scratch, z: &[f64]| -> bool {
            let same =
                s.at.iter()
                    .zip(&z[..cols])
                    .all(|(a, b)| a.to_bits() == b.to_bits());
            if !same {
                s.at.copy_from_slice(&z[..cols]);
                write_plan(z, &mut s.plan);
                s.finite = rollout(model, x0, &s.plan, &mut s.states, &mut s.outputs);
                s.jacobians_ready = false;
                for (y, (o, v)) in s
                    .shifted
                    .iter_mut()
                    .zip(s.outputs.iter().zip(terms.offset.iter().cycle()))
                {
                    *y = o + v;
                }
            }
            s.finite
        };
        let linearise = |s: &mut Scratch, z: &[f64]| -> bool {
            if !roll(s, z) {
                return false;
            }
            if !s.jacobians_ready {
                let Scratch {
                    jacobians,
                    states,
                    plan,
                    ..
                } = s;
                s.jacobians_ready = jacobians.compute(model, states, plan);
            }
            s.jacobians_ready
        };
        let cost = |z: &[f64], c: &mut f64| -> Result<(), SolverError> {
            let mut s = scratch.borrow_mut();
            if !roll(&mut s, z) {
                *c = OUTSIDE;
                return Ok(());
            }
            *c = tracking.cost(
                horizon,
                &s.shifted,
                &s.plan,
                terms.reference,
                terms.previous,
            );
            // ρ·σ² + ρ₁·σ with the decision √ρ·σ.
            for (j, &(linear, _)) in rows.slacks.iter().enumerate() {
                let v = z[cols + j];
                *c += v * v + linear * v;
            }
            Ok(())
        };
        let gradient = |z: &[f64], g: &mut [f64]| -> Result<(), SolverError> {
            let mut s = scratch.borrow_mut();
            if !roll(&mut s, z) {
                g.fill(0.0);
                return Ok(());
            }
            if !linearise(&mut s, z) {
                return Err(not_finite());
            }
            let Scratch {
                plan,
                outputs,
                jacobians,
                gradient,
                ..
            } = &mut *s;
            if !tracking_gradient_from_jacobians(
                move_plan,
                terms,
                plan,
                outputs,
                jacobians,
                gradient,
                &mut g[..cols],
            ) {
                return Err(not_finite());
            }
            for (c, v) in g[..cols].iter_mut().enumerate() {
                *v *= scales[c % m];
            }
            for (j, &(linear, _)) in rows.slacks.iter().enumerate() {
                g[cols + j] = 2.0 * z[cols + j] + linear;
            }
            Ok(())
        };
        // The starting plan (inside the box) must give a finite prediction.
        if !roll(&mut scratch.borrow_mut(), &self.z) {
            return PanocResult::failed(ControlStatus::NumericalFailure);
        }
        // A solution is inside the box; its prediction must be finite too.
        let finite_at = |z: &[f64]| roll(&mut scratch.borrow_mut(), z);
        let alm = match &mut self.cache {
            Cache::Alm(alm) => alm,
            Cache::Plain(cache) => {
                let bounds = Rectangle::new(Some(&self.low), Some(&self.high));
                let problem = Problem::new(&bounds, gradient, cost);
                let mut optimizer = PANOCOptimizer::new(problem, cache)
                    .with_max_iter(termination.max_iterations);
                match termination.time_left() {
                    Some(left) if !left.is_zero() => optimizer = optimizer.with_max_duration(left),
                    Some(_) => return PanocResult::failed(ControlStatus::OutOfTime),
                    None => {}
                }
                return match optimizer.solve(&mut self.z) {
                    Ok(status) if finite_at(&self.z) => {
                        write_plan(&self.z, plan);
                        PanocResult {
                            status: control_status(status.exit_status()),
                            iterations: status.iterations(),
                            objective: status.cost_value(),
                            residual: status.norm_fpr(),
                        }
                    }
                    _ => PanocResult::failed(ControlStatus::NumericalFailure),
                };
            }
        };
        let f1 = |z: &[f64], out: &mut [f64]| -> Result<(), SolverError> {
            let mut s = scratch.borrow_mut();
            let finite = roll(&mut s, z);
            let p = terms.offset.len();
            for (v, row) in out.iter_mut().zip(&rows.rows) {
                *v = match *row {
                    Row::Rate { q, l } => {
                        let before = if q == 0 {
                            terms.previous[l] / scales[l]
                        } else {
                            z[(q - 1) * m + l]
                        };
                        z[q * m + l] - before
                    }
                    // No output where the model is not finite: the cost says OUTSIDE.
                    Row::Output { .. } if !finite => 0.0,
                    Row::Output { k, i, slack } => {
                        let sigma =
                            slack.map_or(0.0, |(c, sign)| sign * z[c] * rows.slacks[c - cols].1);
                        (s.shifted[(k - 1) * p + i] + sigma) / rows.output_scales[i]
                    }
                };
            }
            Ok(())
        };
        let jf1_transpose = |z: &[f64], dual: &[f64], out: &mut [f64]| -> Result<(), SolverError> {
            let mut s = scratch.borrow_mut();
            let finite = roll(&mut s, z);
            if finite && !linearise(&mut s, z) {
                return Err(not_finite());
            }
            let p = terms.offset.len();
            out.fill(0.0);
            let Scratch {
                cotangents,
                row_gradient,
                jacobians,
                gradient,
                ..
            } = &mut *s;
            cotangents.fill(0.0);
            let mut outputs = false;
            for (&dv, row) in dual.iter().zip(&rows.rows) {
                match *row {
                    Row::Rate { q, l } => {
                        out[q * m + l] += dv;
                        if q > 0 {
                            out[(q - 1) * m + l] -= dv;
                        }
                    }
                    Row::Output { k, i, slack } => {
                        cotangents[(k - 1) * p + i] += dv / rows.output_scales[i];
                        outputs = true;
                        if let Some((c, sign)) = slack {
                            out[c] += sign * dv * rows.slacks[c - cols].1 / rows.output_scales[i];
                        }
                    }
                }
            }
            if outputs && finite {
                if !output_gradient_from_jacobians(
                    move_plan,
                    jacobians,
                    cotangents,
                    gradient,
                    row_gradient,
                ) {
                    return Err(not_finite());
                }
                for (c, v) in row_gradient.iter().enumerate() {
                    out[c] += v * scales[c % m];
                }
            }
            Ok(())
        };
        let set_c = Rectangle::new(Some(&rows.low), Some(&rows.high));
        let n1 = rows.rows.len();
        let factory = AlmFactory::new(
            cost,
            gradient,
            Some(f1),
            Some(jf1_transpose),
            NO_MAPPING,
            NO_JACOBIAN_MAPPING,
            Some(set_c),
            0,
        );
        let bounds = Rectangle::new(Some(&self.low), Some(&self.high));
        let problem = AlmProblem::new(
            bounds,
            Some(Rectangle::new(Some(&rows.low), Some(&rows.high))),
            Some(NoConstraints::new()),
            |z: &[f64], xi: &[f64], c: &mut f64| factory.psi(z, xi, c),
            |z: &[f64], xi: &[f64], g: &mut [f64]| factory.d_psi(z, xi, g),
            Some(f1),
            NO_MAPPING,
            n1,
            0,
        );
        let mut optimizer = optimization_engine::alm::AlmOptimizer::new(alm, problem)
            .with_max_outer_iterations(self.max_outer_iterations)
            .with_max_inner_iterations(termination.max_iterations)
            .with_epsilon_tolerance(self.tolerance)
            .with_delta_tolerance(self.constraint_tolerance)
            .with_initial_penalty(INITIAL_PENALTY)
            .with_initial_lagrange_multipliers(&rows.zeros);
        match termination.time_left() {
            Some(left) if !left.is_zero() => optimizer = optimizer.with_max_duration(left),
            Some(_) => return PanocResult::failed(ControlStatus::OutOfTime),
            None => {}
        }
        match optimizer.solve(&mut self.z) {
            Ok(status) if finite_at(&self.z) => {
                write_plan(&self.z, plan);
                PanocResult {
                    status: control_status(status.exit_status()),
                    iterations: status.num_inner_iterations(),
                    objective: status.cost(),
                    residual: status.last_problem_norm_fpr(),
                }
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
