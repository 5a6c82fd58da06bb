//! One sample of standard NMPC (SPEC B.2): sequential quadratic programming on the
//! single-shooting problem, as a [`StepSolver`].

use std::time::Duration;

#[path = "hierarchical.rs"]
mod hierarchical;
#[path = "rti.rs"]
mod rti;

use super::bfgs::Bfgs;
use super::info::NmpcInfo;
use super::merit::{MeritTerms, merit};
use super::proximal::Proximal;
use super::settings::{HessianApproximation, NlpSolver, NmpcSettings, StepTest};
use crate::control::ControlStatus;
use crate::control::levels::PriorityLevels;
use crate::control::preparation::Preparation;
use crate::control::step_solver::{PrepareContext, StepContext, StepOutcome, StepSolver};
use crate::model::DiscreteModel;
use crate::predict::{
    GradientBuffers, GradientMethod, MovePlan, PredictionDims, RecedingPlan, SensitivityBuffers,
    SensitivityMethod, StepJacobians, TrackingTerms, output_sensitivities,
    output_sensitivities_from_jacobians, rollout, tracking_gradient_from_jacobians,
    tracking_gradient_from_sensitivities,
};
use crate::problem::{OutputLimit, Tracking};
use crate::solve::qp::{QpRescue, QpSolver, QpStatus};
use crate::solve::{QpInputs, TrackingQp};

/// The SQP of standard NMPC: per sample, from the plan the shell shifted — every iterate a
/// simulation of the model, so the model equations hold throughout:
/// 1. the rollout of the plan from the estimate, and the output sensitivities `G` (exact,
///    through the integrator);
/// 2. the exact gradient by a discrete adjoint (or forward sensitivities), from the same step
///    Jacobians as `G` (one pass through the integrator per iterate);
/// 3. the QP of the tracking objective with a Gauss–Newton Hessian (BFGS from it while
///    Gauss–Newton is slow, [`HessianApproximation::Hybrid`]) or a damped BFGS one, plus the
///    proximal term around the sample's starting plan ([`NmpcSettings::proximal_weight`]),
///    and the `u`, `Δu` and linearised `y` bounds (hard rows or softened by slacks), with the
///    QP rescue (more regularisation, then the interior-point backend) when the dense solve
///    breaks down;
/// 4. an Armijo backtracking line search on the merit function (objective + proximal term +
///    soft-bound cost + ℓ1 penalty on hard-bound violations beyond the QP's feasibility
///    tolerance);
///
/// until the largest scaled step is below the tolerance, the KKT residual is
/// ([`NmpcSettings::kkt_tolerance`]; before the iterate's QP where the last QP's multipliers
/// certify the iterate), the iteration cap or the time budget. With the adjoint gradient the
/// sample's first rollout and each full-step trial of the line search also take the step
/// Jacobians along their trajectory ([`StepJacobians::rollout_and_compute`]), so that an
/// accepted full step's iterate needs no second pass through the integrator.
#[derive(Debug, Clone)]
pub struct SqpSolver {
    tracking: Tracking,
    limits: Vec<OutputLimit>,
    move_plan: MovePlan,
    settings: NmpcSettings,
    dims: PredictionDims,
    trial: Vec<f64>,
    states: Vec<f64>,
    outputs: Vec<f64>,
    trial_states: Vec<f64>,
    trial_outputs: Vec<f64>,
    shifted: Vec<f64>,
    g: Vec<f64>,
    sensitivities: SensitivityBuffers,
    jacobians: StepJacobians,
    /// The step Jacobians along the line search's full-step trial.
    trial_jacobians: StepJacobians,
    gradient_buffers: GradientBuffers,
    gradient: Vec<f64>,
    previous_gradient: Vec<f64>,
    step: Vec<f64>,
    gradient_change: Vec<f64>,
    /// The Lagrangian's gradient at the iterate with the last QP's multipliers (the KKT
    /// test before the QP), and those multipliers.
    residual: Vec<f64>,
    multipliers: Vec<f64>,
    bfgs: Bfgs,
    tracking_qp: TrackingQp,
    qp: QpSolver,
    /// The ℓ1 penalty `μ` of the merit function, raised to 1.5·max|multiplier| + 1 and kept.
    penalty: f64,
    info: NmpcInfo,
    name: String,
    /// The prioritised goals, when the problem has levels (then the tracking objective is
    /// unused and each iteration is a hierarchical Gauss–Newton step).
    levels: Option<Box<PriorityLevels>>,
    /// The lexicographic merit of the iterate and of the trial (what must hold, then per
    /// level).
    costs: Vec<f64>,
    trial_costs: Vec<f64>,
    /// The hierarchical Gauss–Newton step in the scaled decisions.
    direction: Vec<f64>,
    /// The real-time iteration's preparation (`nlp_solver = "rti"`).
    preparation: Preparation,
    /// The proximal term around the sample's starting plan.
    proximal: Proximal,
    /// Its weight relative to the first QP's largest move diagonal (`proximal_weight`).
    proximal_weight: f64,
}

impl SqpSolver {
    /// The SQP's buffers for a problem of these parts, sized once.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        tracking: Tracking,
        limits: Vec<OutputLimit>,
        move_plan: MovePlan,
        settings: NmpcSettings,
        dims: PredictionDims,
        tracking_qp: TrackingQp,
        qp: QpSolver,
        levels: Option<Box<PriorityLevels>>,
    ) -> Self {
        let d = dims;
        let cols = d.cols();
        let merit_entries = levels.as_ref().map_or(0, |l| l.levels() + 1);
        let name = match (settings.nlp_solver, settings.hessian) {
            (NlpSolver::Rti, _) => "nmpc_rti",
            (_, HessianApproximation::Hybrid) => "nmpc_sqp",
            (_, HessianApproximation::GaussNewton) => "nmpc_sqp_gn",
            (_, HessianApproximation::Bfgs) => "nmpc_sqp_bfgs",
        }
        .to_string();
        let proximal = Proximal::new(&move_plan, d.n2, d.m);
        let proximal_weight = settings.proximal_weight_for(&tracking.move_weights);
        let preparation = if settings.nlp_solver == NlpSolver::Rti {
            Preparation::new(d.n, d.n2 * d.m, d.p, d.m)
        } else {
            Preparation::default()
        };
        Self {
            tracking,
            limits,
            move_plan,
            settings,
            dims,
            trial: vec![0.0; d.n2 * d.m],
            states: vec![0.0; (d.n2 + 1) * d.n],
            outputs: vec![0.0; d.n2 * d.p],
            trial_states: vec![0.0; (d.n2 + 1) * d.n],
            trial_outputs: vec![0.0; d.n2 * d.p],
            shifted: vec![0.0; d.n2 * d.p],
            g: vec![0.0; d.rows() * cols],
            sensitivities: SensitivityBuffers::new(d),
            jacobians: StepJacobians::new(d),
            trial_jacobians: StepJacobians::new(d),
            gradient_buffers: GradientBuffers::new(d),
            gradient: vec![0.0; cols],
            previous_gradient: vec![0.0; cols],
            step: vec![0.0; cols],
            gradient_change: vec![0.0; cols],
            residual: vec![0.0; cols],
            multipliers: Vec::with_capacity(TrackingQp::largest(d).1),
            bfgs: Bfgs::new(cols),
            tracking_qp,
            qp,
            penalty: 1.0,
            info: NmpcInfo::not_solved(),
            name,
            levels,
            costs: vec![0.0; merit_entries],
            trial_costs: vec![0.0; merit_entries],
            direction: vec![0.0; if merit_entries > 0 { cols } else { 0 }],
            preparation,
            proximal,
            proximal_weight,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &NmpcSettings {
        &self.settings
    }

    /// The info of the last sample.
    pub fn info(&self) -> &NmpcInfo {
        &self.info
    }

    /// The prioritised goals and their account of the last sample (none: a tracking
    /// objective).
    pub fn levels(&self) -> Option<&PriorityLevels> {
        self.levels.as_deref()
    }

    /// A failure at `iteration`: the plan holds an accepted iterate from the second on.
    fn failed(status: ControlStatus, iteration: usize) -> StepOutcome {
        StepOutcome {
            status,
            iterations: iteration,
            usable: iteration > 1,
        }
    }
}

impl StepSolver for SqpSolver {
    fn name(&self) -> &str {
        &self.name
    }

    fn time_budget(&self) -> Option<Duration> {
        self.settings.tracking.max_duration
    }

    fn skip(&mut self) {
        self.info = NmpcInfo::not_solved();
        // A preparation is for the sample after the one it followed: a skipped sample
        // outdates it.
        self.preparation.discard();
        if let Some(levels) = &mut self.levels {
            levels.outcomes.clear();
        }
    }

    fn reset(&mut self) {
        self.qp.reset();
        self.preparation.discard();
    }

    fn prepare(&mut self, context: &PrepareContext<'_>) -> bool {
        self.settings.nlp_solver == NlpSolver::Rti && self.prepare_rti(context)
    }

    fn write_info(&self, diagnostics: &mut Vec<(&'static str, f64)>) {
        self.info.write(diagnostics);
        if let Some(levels) = &self.levels {
            levels.write(diagnostics);
        }
    }

    fn solve(&mut self, context: &StepContext<'_>, receding: &mut RecedingPlan) -> StepOutcome {
        if self.levels.is_some() {
            return self.solve_prioritised(context, receding);
        }
        if self.settings.nlp_solver == NlpSolver::Rti {
            return self.solve_rti(context, receding);
        }
        let d = self.dims;
        let cols = d.cols();
        self.info = NmpcInfo::started();
        let problem = context.problem;
        let obs = context.observation;
        let model = problem.model.as_ref();
        let x0 = context.state;
        let offset = context.offset;
        let termination =
            context.termination(self.settings.tolerance, self.settings.max_iterations);
        let terms = MeritTerms {
            tracking: &self.tracking,
            horizon: &problem.horizon,
            bounds: &problem.bounds,
            limits: &self.limits,
            reference: obs.reference,
            offset,
            previous: obs.previous_input,
            hard_tolerance: self.settings.tracking.qp.feasibility_tolerance,
        };
        let gradient_terms = TrackingTerms {
            tracking: &self.tracking,
            reference: obs.reference,
            offset,
            previous: obs.previous_input,
        };
        // With the adjoint gradient every rollout at a full step also takes the step Jacobians
        // along it (one pass through the integrator: the states are the tangent pass's
        // values), since a full step is usually accepted and its iterate then needs them;
        // `jacobians_ok` says they are those of the iterate (and whether finite).
        let fused = self.settings.gradient == GradientMethod::Adjoint;
        let (finite, mut jacobians_ok) = rollout_with(
            model,
            x0,
            &receding.plan,
            &mut self.states,
            &mut self.outputs,
            fused.then_some(&mut self.jacobians),
        );
        if !finite {
            return StepOutcome::failed(ControlStatus::NumericalFailure, 0);
        }
        self.proximal.start(&receding.plan);
        let hybrid = self.settings.hessian == HessianApproximation::Hybrid;
        // Fletcher and Xu's switch: BFGS after a step that lowered the merit little, from the
        // Gauss-Newton Hessian of the iterate where it starts.
        let mut use_bfgs = false;
        let mut bfgs_started = false;
        let mut previous_step = f64::INFINITY;
        let mut previous_full_step = f64::INFINITY;
        let mut objective = merit(
            &terms,
            &self.outputs,
            &receding.plan,
            &mut self.shifted,
            self.penalty,
        )
        .0;
        let mut current;
        let mut iterations = 0;
        // The last QP's multipliers certify the iterate its full step reached (the KKT test
        // before the QP).
        let mut certified = false;
        for iteration in termination.iterations() {
            if termination.out_of_time(iteration) {
                return StepOutcome {
                    status: ControlStatus::OutOfTime,
                    iterations,
                    usable: true,
                };
            }
            iterations = iteration;
            let plan = &receding.plan;
            // One pass through the integrator per iterate gives both G and the gradient: the
            // forward gradient is Gᵀ·∂J/∂Y of the G just computed; the adjoint sweep reuses the
            // step Jacobians G is formed from (after the KKT test below, which needs no G).
            let gradient_ok = match self.settings.gradient {
                GradientMethod::Forward => {
                    output_sensitivities(
                        model,
                        &self.move_plan,
                        SensitivityMethod::Ltv,
                        &self.states,
                        plan,
                        &self.outputs,
                        &[],
                        &mut self.sensitivities,
                        &mut self.g,
                    ) && tracking_gradient_from_sensitivities(
                        model,
                        &self.move_plan,
                        &gradient_terms,
                        plan,
                        &self.outputs,
                        &self.g,
                        &mut self.gradient_buffers,
                        &mut self.gradient,
                    )
                }
                GradientMethod::Adjoint => {
                    let jacobians = match jacobians_ok.take() {
                        Some(ok) => ok,
                        None => self.jacobians.compute(model, &self.states, plan),
                    };
                    jacobians
                        && tracking_gradient_from_jacobians(
                            &self.move_plan,
                            &gradient_terms,
                            plan,
                            &self.outputs,
                            &self.jacobians,
                            &mut self.gradient_buffers,
                            &mut self.gradient,
                        )
                }
            };
            if !gradient_ok {
                return Self::failed(ControlStatus::NumericalFailure, iteration);
            }
            // The exact gradient in the scaled moves, ∂J/∂Ũ = s·∂J/∂δ.
            let scales = self.tracking_qp.scales();
            for c in 0..cols {
                self.gradient[c] *= scales[c % d.m];
            }
            // The KKT test before the QP (`kkt_tolerance`): after a full step of a QP whose rows
            // are all of the moves alone, the new iterate is feasible and complementary with that
            // QP's multipliers, so the Lagrangian's gradient with them is its KKT residual.
            if certified && let Some(tolerance) = self.settings.kkt_tolerance {
                self.residual.copy_from_slice(&self.gradient);
                self.proximal
                    .add_gradient(plan, self.tracking_qp.scales(), &mut self.residual);
                if let Some(residual) = self
                    .tracking_qp
                    .stationarity_with(&self.residual, &self.multipliers)
                {
                    self.info.stationarity = residual;
                    if residual <= tolerance {
                        return StepOutcome {
                            status: ControlStatus::Solved,
                            iterations: iteration - 1,
                            usable: true,
                        };
                    }
                }
            }
            if self.settings.gradient == GradientMethod::Adjoint
                && !output_sensitivities_from_jacobians(
                    &self.move_plan,
                    &self.jacobians,
                    &mut self.sensitivities,
                    &mut self.g,
                )
            {
                return Self::failed(ControlStatus::NumericalFailure, iteration);
            }
            self.tracking_qp.assemble(&QpInputs {
                tracking: &self.tracking,
                bounds: &problem.bounds,
                limits: &self.limits,
                reference: obs.reference,
                disturbance: offset,
                previous_input: obs.previous_input,
                regularisation: self.settings.tracking.hessian_regularisation,
                plan,
                outputs: &self.outputs,
                g: &self.g,
            });
            let qp = &mut self.tracking_qp.qp;
            qp.linear[..cols].copy_from_slice(&self.gradient);
            let nv = qp.variables;
            if self.settings.hessian == HessianApproximation::Bfgs {
                if iteration == 1 {
                    self.bfgs.start(&qp.hessian, nv);
                } else {
                    for c in 0..cols {
                        self.gradient_change[c] = self.gradient[c] - self.previous_gradient[c];
                    }
                    self.bfgs.update(&self.step, &self.gradient_change);
                }
                for a in 0..cols {
                    qp.hessian[a * nv..a * nv + cols]
                        .copy_from_slice(&self.bfgs.matrix[a * cols..(a + 1) * cols]);
                }
                self.previous_gradient.copy_from_slice(&self.gradient);
            }
            if iteration == 1 && self.proximal_weight > 0.0 {
                self.proximal
                    .set_weight(self.proximal_weight, &qp.hessian, nv, cols);
            }
            self.proximal.add_to_qp(
                &receding.plan,
                &self.tracking_qp.scales,
                &mut qp.hessian,
                &mut qp.linear,
                nv,
            );
            if hybrid {
                // The secant pair of the last accepted step is of the sample's objective with
                // its proximal term (the Hessian BFGS starts from has it): the gradient change
                // gains the proximal term's `ρ·s`.
                if iteration > 1 && use_bfgs {
                    for c in 0..cols {
                        self.gradient_change[c] = self.gradient[c] - self.previous_gradient[c]
                            + self.proximal.weight * self.step[c];
                    }
                    if !bfgs_started {
                        self.bfgs.start(&qp.hessian, nv);
                        bfgs_started = true;
                    }
                    self.bfgs.update(&self.step, &self.gradient_change);
                    for a in 0..cols {
                        qp.hessian[a * nv..a * nv + cols]
                            .copy_from_slice(&self.bfgs.matrix[a * cols..(a + 1) * cols]);
                    }
                    self.info.bfgs_iterations += 1.0;
                } else {
                    bfgs_started = false;
                }
                self.previous_gradient.copy_from_slice(&self.gradient);
            }
            let (solution, rescue) = match self.qp.solve_with_rescue(qp, context.deadline) {
                Ok(solved) => solved,
                Err(_) => return Self::failed(ControlStatus::NumericalFailure, iteration),
            };
            self.info.qp_rescue = self.info.qp_rescue.max(rescue.code() as f64);
            self.info.qp_iterations += solution.iterations as f64;
            self.info.qp_status = solution.status.code();
            if rescue == QpRescue::Failed {
                return Self::failed(ControlStatus::NumericalFailure, iteration);
            }
            match solution.status {
                QpStatus::Solved => {}
                QpStatus::Infeasible => {
                    return Self::failed(ControlStatus::Infeasible, iteration);
                }
                QpStatus::MaxTime => {
                    return StepOutcome {
                        status: ControlStatus::OutOfTime,
                        iterations: iteration,
                        usable: true,
                    };
                }
                _ => return Self::failed(ControlStatus::NumericalFailure, iteration),
            }
            self.multipliers.clear();
            self.multipliers.extend_from_slice(&solution.multipliers);
            let largest_multiplier = solution
                .multipliers
                .iter()
                .fold(0.0f64, |a, v| a.max(v.abs()));
            self.penalty = self.penalty.max(1.5 * largest_multiplier + 1.0);
            self.info.active_constraints =
                solution.multipliers.iter().filter(|v| **v != 0.0).count() as f64;
            let scaled = &solution.point[..cols];
            let predicted = self
                .tracking_qp
                .objective_with_nonnegative_slacks(&solution.point, solution.objective)
                .min(0.0);
            self.info.predicted_decrease = -predicted;
            let step_norm = scaled.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            self.info.largest_scaled_step = step_norm;
            let stationarity = stationarity(&self.tracking_qp.qp, scaled);
            self.info.stationarity = stationarity;
            // The merit at the current iterate with the (possibly raised) penalty.
            current = merit(
                &terms,
                &self.outputs,
                &receding.plan,
                &mut self.shifted,
                self.penalty,
            )
            .1 + self
                .proximal
                .cost(&receding.plan, self.tracking_qp.scales());
            let before = current;
            let mut alpha = 1.0;
            let mut accepted = false;
            // The merit's change at the last (shortest) trial: where the step is that short,
            // what remains is the merit's evaluation noise (a soft bound's slack cost at the
            // rounding level of an output near it, say).
            let mut shortest_change = f64::NAN;
            let mut trial_jacobians_ok = None;
            while alpha >= self.settings.min_step {
                self.trial.copy_from_slice(&receding.plan);
                RecedingPlan::step_plan(
                    &mut self.trial,
                    &self.move_plan,
                    &problem.bounds,
                    obs.previous_input,
                    scaled,
                    self.tracking_qp.scales(),
                    alpha,
                );
                let (finite, trial_ok) = rollout_with(
                    model,
                    x0,
                    &self.trial,
                    &mut self.trial_states,
                    &mut self.trial_outputs,
                    (fused && alpha >= 1.0).then_some(&mut self.trial_jacobians),
                );
                trial_jacobians_ok = trial_ok;
                if finite {
                    let (j, phi) = merit(
                        &terms,
                        &self.trial_outputs,
                        &self.trial,
                        &mut self.shifted,
                        self.penalty,
                    );
                    let phi = phi + self.proximal.cost(&self.trial, self.tracking_qp.scales());
                    shortest_change = phi - current;
                    if phi <= current + self.settings.armijo * alpha * predicted {
                        objective = j;
                        current = phi;
                        accepted = true;
                        break;
                    }
                }
                alpha *= 0.5;
            }
            if !accepted {
                // Stationary if the step vanishes, or if the QP itself predicts no decrease
                // beyond the flatness scale below (a step along a manifold of optima, which
                // rounding alone keeps the merit from accepting), or below the merit's noise:
                // a trial `min_step` of the step away changed the merit by more than the whole
                // step is predicted to gain (along a direction of real ascent that change
                // would be about `min_step` times the prediction, far below it).
                let tol = termination.tolerance;
                let stationary = termination.converged(step_norm)
                    || -predicted <= tol * tol * (1.0 + current.abs())
                    || -predicted <= shortest_change.abs();
                self.info.objective = objective;
                self.info.merit = current;
                return StepOutcome {
                    status: if stationary {
                        ControlStatus::Solved
                    } else {
                        ControlStatus::NotConverged
                    },
                    iterations: iteration,
                    usable: true,
                };
            }
            for (s, v) in self.step.iter_mut().zip(scaled) {
                *s = alpha * v;
            }
            certified = alpha >= 1.0;
            if let Some(ok) = trial_jacobians_ok {
                std::mem::swap(&mut self.jacobians, &mut self.trial_jacobians);
                jacobians_ok = Some(ok);
            }
            std::mem::swap(&mut receding.plan, &mut self.trial);
            std::mem::swap(&mut self.states, &mut self.trial_states);
            std::mem::swap(&mut self.outputs, &mut self.trial_outputs);
            self.info.step_length = alpha;
            // Slow: the step lowered the merit by less than `hybrid_switch` of it and was not
            // much shorter than the one before (Gauss-Newton converging fast keeps its steps).
            // A BFGS step the line search had to shorten: its model is off, so Gauss-Newton
            // again (BFGS restarts from it at the next slow step).
            let taken = alpha * step_norm;
            use_bfgs = !(bfgs_started && alpha < 1.0)
                && current > before - self.settings.hybrid_switch * before.abs()
                && taken > self.settings.hybrid_rate * previous_step;
            // The distance of the new iterate to the solution, estimated from the contraction
            // of two successive full steps (`StepTest::Contraction`).
            let full = alpha >= 1.0;
            let contraction = taken / previous_full_step;
            let remaining = if self.settings.step_test == StepTest::Contraction
                && full
                && previous_full_step.is_finite()
                && contraction < 1.0
            {
                contraction / (1.0 - contraction) * taken
            } else {
                f64::INFINITY
            };
            previous_full_step = if full { taken } else { f64::INFINITY };
            previous_step = taken;
            let change = (self.info.objective - objective).abs();
            self.info.objective = objective;
            self.info.merit = current;
            // Converged: the step vanishes, or a full step no longer changes the objective (the
            // optima form a manifold when λ = 0 leaves more inputs than tracked outputs, and
            // the Gauss-Newton step need not vanish along it).
            let tol = termination.tolerance;
            let flat = alpha >= 1.0 && change <= tol * tol * (1.0 + objective.abs());
            // First-order optimal at the iterate the step started from (see
            // `NmpcSettings::kkt_tolerance`); the accepted step only lowers the merit.
            let stationary = self
                .settings
                .kkt_tolerance
                .is_some_and(|t| stationarity <= t);
            if termination.converged(taken)
                || termination.converged(remaining)
                || flat
                || stationary
            {
                return StepOutcome {
                    status: ControlStatus::Solved,
                    iterations: iteration,
                    usable: true,
                };
            }
        }
        StepOutcome {
            status: ControlStatus::MaxIterations,
            iterations,
            usable: true,
        }
    }
}

/// The rollout of `plan` from `x0` into `states` and `outputs`, taking the step Jacobians along
/// it in the same pass when `jacobians` is given: whether the trajectory is finite, and (with
/// the Jacobians) whether they are.
fn rollout_with(
    model: &dyn DiscreteModel,
    x0: &[f64],
    plan: &[f64],
    states: &mut [f64],
    outputs: &mut [f64],
    jacobians: Option<&mut StepJacobians>,
) -> (bool, Option<bool>) {
    match jacobians {
        Some(jacobians) => {
            let (trajectory, finite) =
                jacobians.rollout_and_compute(model, x0, plan, states, outputs);
            (trajectory, Some(finite))
        }
        None => (rollout(model, x0, plan, states, outputs), None),
    }
}

/// `‖H·Ũ‖∞` over the moves of the QP's solution `Ũ` (the slacks' block of `H` is apart from
/// the moves'): the Lagrangian's gradient at `Ũ = 0` with the QP's multipliers.
fn stationarity(qp: &crate::solve::qp::QpProblem, scaled: &[f64]) -> f64 {
    let nv = qp.variables;
    let mut largest = 0.0f64;
    for row in qp.hessian.chunks_exact(nv).take(scaled.len()) {
        let r: f64 = row[..scaled.len()]
            .iter()
            .zip(scaled)
            .map(|(h, v)| h * v)
            .sum();
        largest = largest.max(r.abs());
    }
    largest
}
