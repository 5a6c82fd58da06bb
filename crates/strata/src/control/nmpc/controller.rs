//! The NMPC controller: single shooting with an SQP solver (SPEC B.2).

use std::time::Instant;

use super::bfgs::Bfgs;
use super::merit::{MeritTerms, merit};
use super::panoc::{PanocLimits, PanocSettings, PanocWorkspace};
use super::settings::{HessianApproximation, NlpSolver, NmpcSettings};
use crate::control::controller::check_observation;
use crate::control::tracking_setup::{
    TrackingSetup, default_estimator, tracking_qp_solver, tracking_setup,
};
use crate::control::{ControlOutput, ControlStatus, Controller, Observation};
use crate::error::ControlError;
use crate::estimate::{EstimateStatus, Estimator, MeasuredDisturbances};
use crate::predict::{
    GradientBuffers, GradientMethod, MovePlan, PredictionDims, RecedingPlan, SensitivityBuffers,
    SensitivityMethod, StepJacobians, TrackingTerms, output_sensitivities,
    output_sensitivities_from_jacobians, rollout, tracking_gradient_from_jacobians,
    tracking_gradient_from_sensitivities,
};
use crate::problem::{ControlProblem, OutputLimit, Tracking};
use crate::solve::qp::{QpSolver, QpStatus};
use crate::solve::{QpInputs, TrackingQp};

/// Standard NMPC: per sample, from the previous optimal plan shifted by one sample,
/// sequential quadratic programming on the single-shooting problem — every iterate is a
/// simulation of the model, so the model equations hold throughout:
/// 1. the rollout of the plan from the estimator's state, and the output sensitivities `G`
///    (exact, through the integrator);
/// 2. the exact gradient by a discrete adjoint (or forward sensitivities), from the same step
///    Jacobians as `G` (one pass through the integrator per iterate);
/// 3. the QP of the tracking objective with a Gauss–Newton or damped BFGS Hessian and the
///    `u`, `Δu` and linearised `y` bounds (hard rows or softened by slacks);
/// 4. an Armijo backtracking line search on the merit function (objective + soft-bound cost
///    + ℓ1 penalty on hard-bound violations beyond the QP's feasibility tolerance);
///
/// until the largest scaled step is below the tolerance, the iteration cap or the time budget.
///
/// Statuses: `solved`, `max_iterations` / `out_of_time` (the best iterate so far is
/// applied), `not_converged` (the line search could not decrease the merit function although
/// the QP predicts a decrease above `tol²·(1 + |merit|)`: the current iterate is applied), `infeasible` / `numerical_failure` (the QP failed or the model
/// gave non-finite values at the start: the shifted previous plan projected onto the bounds).
#[derive(Debug, Clone)]
pub struct NmpcController {
    problem: ControlProblem,
    tracking: Tracking,
    limits: Vec<OutputLimit>,
    move_plan: MovePlan,
    settings: NmpcSettings,
    dims: PredictionDims,
    receding: RecedingPlan,
    trial: Vec<f64>,
    states: Vec<f64>,
    outputs: Vec<f64>,
    trial_states: Vec<f64>,
    trial_outputs: Vec<f64>,
    shifted: Vec<f64>,
    g: Vec<f64>,
    sensitivities: SensitivityBuffers,
    jacobians: StepJacobians,
    gradient_buffers: GradientBuffers,
    gradient: Vec<f64>,
    previous_gradient: Vec<f64>,
    step: Vec<f64>,
    gradient_change: Vec<f64>,
    bfgs: Bfgs,
    tracking_qp: TrackingQp,
    estimator: Box<dyn Estimator>,
    measured: MeasuredDisturbances,
    qp: QpSolver,
    penalty: f64,
    panoc: Option<PanocWorkspace>,
    name: String,
}

/// How one SQP solve ended.
struct SqpResult {
    status: ControlStatus,
    iterations: usize,
    qp_iterations: usize,
    qp_status: f64,
    step_norm: f64,
    step_length: f64,
    objective: f64,
    merit: f64,
    active: usize,
    /// The objective decrease the last QP predicted.
    decrease: f64,
    /// Whether the plan holds an iterate to apply.
    usable: bool,
}

impl NmpcController {
    /// An NMPC controller for `problem` (a tracking objective, a control-horizon plan with or
    /// without move blocking); the model in parallel of the default estimator
    /// ([`OutputDisturbance`](crate::estimate::OutputDisturbance), integrating) starts at `initial_state`.
    pub fn new(
        problem: ControlProblem,
        settings: NmpcSettings,
        initial_state: Vec<f64>,
    ) -> Result<Self, ControlError> {
        settings.validate(problem.model.info())?;
        let TrackingSetup {
            tracking,
            move_plan,
            dims: d,
            limits,
        } = tracking_setup(&problem, "NMPC")?;
        let scales = settings.input_scales(&problem.bounds);
        let tracking_qp = TrackingQp::new(&move_plan, d, scales, &problem.bounds);
        let qp = tracking_qp_solver(
            settings.tracking.qp,
            settings.tracking.qp_backend,
            settings.tracking.max_duration,
            d,
        )?;
        let estimator = default_estimator(&problem, initial_state)?;
        let cols = d.cols();
        let panoc = match settings.nlp_solver {
            NlpSolver::Sqp => None,
            NlpSolver::Panoc => Some(PanocWorkspace::new(
                d,
                PanocSettings {
                    tolerance: settings.tolerance,
                    constraint_tolerance: settings.panoc_constraint_tolerance,
                    max_outer_iterations: settings.panoc_max_outer_iterations,
                },
                &problem.bounds,
                &limits,
                tracking_qp.scales(),
            )),
        };
        let name = match (settings.nlp_solver, settings.hessian) {
            (NlpSolver::Panoc, _) => "nmpc_panoc".to_string(),
            (_, HessianApproximation::GaussNewton) => "nmpc_sqp".to_string(),
            (_, HessianApproximation::Bfgs) => "nmpc_sqp_bfgs".to_string(),
        };
        Ok(Self {
            tracking,
            limits,
            move_plan,
            dims: d,
            receding: RecedingPlan::new(d.n2, d.m),
            trial: vec![0.0; d.n2 * d.m],
            states: vec![0.0; (d.n2 + 1) * d.n],
            outputs: vec![0.0; d.n2 * d.p],
            trial_states: vec![0.0; (d.n2 + 1) * d.n],
            trial_outputs: vec![0.0; d.n2 * d.p],
            shifted: vec![0.0; d.n2 * d.p],
            g: vec![0.0; d.rows() * cols],
            sensitivities: SensitivityBuffers::new(d),
            jacobians: StepJacobians::new(d),
            gradient_buffers: GradientBuffers::new(d),
            gradient: vec![0.0; cols],
            previous_gradient: vec![0.0; cols],
            step: vec![0.0; cols],
            gradient_change: vec![0.0; cols],
            bfgs: Bfgs::new(cols),
            tracking_qp,
            estimator,
            measured: MeasuredDisturbances::default(),
            qp,
            penalty: 1.0,
            panoc,
            problem,
            settings,
            name,
        })
    }

    /// Replaces the estimator (default: [`OutputDisturbance`](crate::estimate::OutputDisturbance), integrating).
    pub fn with_estimator(mut self, estimator: Box<dyn Estimator>) -> Self {
        self.estimator = estimator;
        self
    }

    /// Settings in use.
    pub fn settings(&self) -> &NmpcSettings {
        &self.settings
    }

    /// The problem.
    pub fn problem(&self) -> &ControlProblem {
        &self.problem
    }

    /// The current plan (`m` values per sample, `N2` samples).
    pub fn plan(&self) -> &[f64] {
        &self.receding.plan
    }

    /// One PANOC solve of the problem (the cross-check backend).
    fn solve_panoc(&mut self, obs: &Observation<'_>, deadline: Option<Instant>) -> SqpResult {
        let terms = TrackingTerms {
            tracking: &self.tracking,
            reference: obs.reference,
            offset: self.estimator.output_offset(),
            previous: obs.previous_input,
        };
        let Some(panoc) = self.panoc.as_mut() else {
            return SqpResult {
                status: ControlStatus::NumericalFailure,
                iterations: 0,
                qp_iterations: 0,
                qp_status: f64::NAN,
                step_norm: f64::NAN,
                step_length: f64::NAN,
                objective: f64::NAN,
                merit: f64::NAN,
                active: 0,
                decrease: f64::NAN,
                usable: false,
            };
        };
        let r = panoc.solve(
            self.problem.model.as_ref(),
            &self.move_plan,
            &self.tracking,
            &terms,
            self.estimator.state(),
            self.tracking_qp.scales(),
            &mut self.receding.plan,
            PanocLimits {
                max_iterations: self.settings.panoc_max_iterations,
                deadline,
            },
        );
        SqpResult {
            usable: r.status != ControlStatus::NumericalFailure
                && self.receding.plan.iter().all(|v| v.is_finite()),
            status: r.status,
            iterations: r.iterations,
            qp_iterations: 0,
            qp_status: f64::NAN,
            step_norm: r.residual,
            step_length: f64::NAN,
            objective: r.objective,
            merit: r.objective,
            active: 0,
            decrease: f64::NAN,
        }
    }

    fn solve(&mut self, obs: &Observation<'_>, deadline: Option<Instant>) -> SqpResult {
        let d = self.dims;
        let cols = d.cols();
        let mut result = SqpResult {
            status: ControlStatus::MaxIterations,
            iterations: 0,
            qp_iterations: 0,
            qp_status: f64::NAN,
            step_norm: f64::NAN,
            step_length: f64::NAN,
            objective: f64::NAN,
            merit: f64::NAN,
            active: 0,
            decrease: f64::NAN,
            usable: false,
        };
        let model = self.problem.model.as_ref();
        let x0 = self.estimator.state();
        let offset = self.estimator.output_offset();
        let terms = MeritTerms {
            tracking: &self.tracking,
            horizon: &self.problem.horizon,
            bounds: &self.problem.bounds,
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
        if !rollout(
            model,
            x0,
            &self.receding.plan,
            &mut self.states,
            &mut self.outputs,
        ) {
            result.status = ControlStatus::NumericalFailure;
            return result;
        }
        let mut objective = merit(
            &terms,
            &self.outputs,
            &self.receding.plan,
            &mut self.shifted,
            self.penalty,
        )
        .0;
        let mut current;
        result.usable = true;
        for iteration in 1..=self.settings.max_iterations {
            if iteration > 1 && deadline.is_some_and(|t| Instant::now() >= t) {
                result.status = ControlStatus::OutOfTime;
                return result;
            }
            result.iterations = iteration;
            let plan = &self.receding.plan;
            // One pass through the integrator per iterate gives both G and the gradient: the
            // forward gradient is Gᵀ·∂J/∂Y of the G just computed; the adjoint sweep reuses the
            // step Jacobians G was formed from.
            let (sensitivities_ok, gradient_ok) = match self.settings.gradient {
                GradientMethod::Forward => {
                    let ok = output_sensitivities(
                        model,
                        &self.move_plan,
                        SensitivityMethod::Ltv,
                        &self.states,
                        plan,
                        &self.outputs,
                        &[],
                        &mut self.sensitivities,
                        &mut self.g,
                    );
                    let gradient_ok = ok
                        && tracking_gradient_from_sensitivities(
                            model,
                            &self.move_plan,
                            &gradient_terms,
                            plan,
                            &self.outputs,
                            &self.g,
                            &mut self.gradient_buffers,
                            &mut self.gradient,
                        );
                    (ok, gradient_ok)
                }
                GradientMethod::Adjoint => {
                    let ok = self.jacobians.compute(model, &self.states, plan)
                        && output_sensitivities_from_jacobians(
                            &self.move_plan,
                            &self.jacobians,
                            &mut self.sensitivities,
                            &mut self.g,
                        );
                    let gradient_ok = ok
                        && tracking_gradient_from_jacobians(
                            &self.move_plan,
                            &gradient_terms,
                            plan,
                            &self.outputs,
                            &self.jacobians,
                            &mut self.gradient_buffers,
                            &mut self.gradient,
                        );
                    (ok, gradient_ok)
                }
            };
            if !(sensitivities_ok && gradient_ok) {
                result.status = ControlStatus::NumericalFailure;
                result.usable = iteration > 1;
                return result;
            }
            self.tracking_qp.assemble(&QpInputs {
                tracking: &self.tracking,
                bounds: &self.problem.bounds,
                limits: &self.limits,
                reference: obs.reference,
                disturbance: offset,
                previous_input: obs.previous_input,
                regularisation: self.settings.tracking.hessian_regularisation,
                plan,
                outputs: &self.outputs,
                g: &self.g,
            });
            // The exact gradient in the scaled moves, ∂J/∂Ũ = s·∂J/∂δ.
            let scales = self.tracking_qp.scales();
            for c in 0..cols {
                self.gradient[c] *= scales[c % d.m];
            }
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
            let solution = match self.qp.solve_until(qp, deadline) {
                Ok(solution) => solution,
                Err(_) => {
                    result.status = ControlStatus::NumericalFailure;
                    result.usable = iteration > 1;
                    return result;
                }
            };
            result.qp_iterations += solution.iterations;
            result.qp_status = solution.status.code();
            match solution.status {
                QpStatus::Solved => {}
                QpStatus::Infeasible => {
                    result.status = ControlStatus::Infeasible;
                    result.usable = iteration > 1;
                    return result;
                }
                QpStatus::MaxTime => {
                    result.status = ControlStatus::OutOfTime;
                    return result;
                }
                _ => {
                    result.status = ControlStatus::NumericalFailure;
                    result.usable = iteration > 1;
                    return result;
                }
            }
            let largest_multiplier = solution
                .multipliers
                .iter()
                .fold(0.0f64, |a, v| a.max(v.abs()));
            self.penalty = self.penalty.max(1.5 * largest_multiplier + 1.0);
            result.active = solution.multipliers.iter().filter(|v| **v != 0.0).count();
            let scaled = &solution.point[..cols];
            let predicted = solution.objective.min(0.0);
            result.decrease = -predicted;
            let step_norm = scaled.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            result.step_norm = step_norm;
            // The merit at the current iterate with the (possibly raised) penalty.
            current = merit(
                &terms,
                &self.outputs,
                &self.receding.plan,
                &mut self.shifted,
                self.penalty,
            )
            .1;
            let mut alpha = 1.0;
            let mut accepted = false;
            while alpha >= self.settings.min_step {
                self.trial.copy_from_slice(&self.receding.plan);
                RecedingPlan::step_plan(
                    &mut self.trial,
                    &self.move_plan,
                    &self.problem.bounds,
                    obs.previous_input,
                    scaled,
                    self.tracking_qp.scales(),
                    alpha,
                );
                let finite = rollout(
                    model,
                    x0,
                    &self.trial,
                    &mut self.trial_states,
                    &mut self.trial_outputs,
                );
                if finite {
                    let (j, phi) = merit(
                        &terms,
                        &self.trial_outputs,
                        &self.trial,
                        &mut self.shifted,
                        self.penalty,
                    );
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
                // rounding alone keeps the merit from accepting).
                let tol = self.settings.tolerance;
                let stationary = step_norm < tol || -predicted <= tol * tol * (1.0 + current.abs());
                result.status = if stationary {
                    ControlStatus::Solved
                } else {
                    ControlStatus::NotConverged
                };
                result.objective = objective;
                result.merit = current;
                return result;
            }
            for (s, v) in self.step.iter_mut().zip(scaled) {
                *s = alpha * v;
            }
            std::mem::swap(&mut self.receding.plan, &mut self.trial);
            std::mem::swap(&mut self.states, &mut self.trial_states);
            std::mem::swap(&mut self.outputs, &mut self.trial_outputs);
            result.step_length = alpha;
            let change = (result.objective - objective).abs();
            result.objective = objective;
            result.merit = current;
            // Converged: the step vanishes, or a full step no longer changes the objective (the
            // optima form a manifold when λ = 0 leaves more inputs than tracked outputs, and
            // the Gauss-Newton step need not vanish along it).
            let tol = self.settings.tolerance;
            let flat = alpha >= 1.0 && change <= tol * tol * (1.0 + objective.abs());
            if alpha * step_norm < tol || flat {
                result.status = ControlStatus::Solved;
                return result;
            }
        }
        result
    }
}

impl Controller for NmpcController {
    fn name(&self) -> &str {
        &self.name
    }

    fn compute_into(
        &mut self,
        obs: &Observation<'_>,
        output: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        let started = Instant::now();
        let d = self.dims;
        check_observation(obs, d.p, d.m)?;
        let estimate = self.estimator.estimate(obs)?;
        self.measured.apply_with_estimate(
            self.problem.model.as_mut(),
            obs.measured_disturbances,
            self.estimator.as_ref(),
        );
        self.receding
            .shift(&self.move_plan, &self.problem.bounds, obs.previous_input);
        if estimate == EstimateStatus::NonFiniteMeasurement {
            self.receding
                .apply_held(&self.problem.bounds, obs.previous_input);
            output.set(
                &self.receding.input,
                ControlStatus::NumericalFailure,
                0,
                &[
                    ("non_finite_measurement", 1.0),
                    ("estimate_status", estimate.code()),
                ],
            );
            output
                .diagnostics
                .extend_from_slice(self.estimator.diagnostics());
            return Ok(());
        }
        let deadline = self.settings.tracking.max_duration.map(|t| started + t);
        let sqp = if estimate == EstimateStatus::NonFiniteModel {
            None
        } else if self.panoc.is_some() {
            Some(self.solve_panoc(obs, deadline))
        } else {
            Some(self.solve(obs, deadline))
        };
        let (status, usable) = match &sqp {
            Some(r) => (r.status, r.usable),
            None => (ControlStatus::NumericalFailure, false),
        };
        if usable {
            self.receding.apply_first();
        } else {
            self.qp.reset();
            self.receding
                .apply_fallback(&self.problem.bounds, obs.previous_input);
        }
        let status = match status {
            ControlStatus::Solved if estimate.is_degraded() => ControlStatus::DegradedEstimate,
            other => other,
        };
        let r = sqp.as_ref();
        let get = |f: fn(&SqpResult) -> f64| r.map_or(f64::NAN, f);
        output.set(
            &self.receding.input,
            status,
            r.map_or(0, |r| r.iterations),
            &[
                ("kkt", get(|r| r.step_norm)),
                ("step_length", get(|r| r.step_length)),
                ("qp_iterations", get(|r| r.qp_iterations as f64)),
                ("qp_status", get(|r| r.qp_status)),
                ("active_constraints", get(|r| r.active as f64)),
                ("predicted_decrease", get(|r| r.decrease)),
                ("objective", get(|r| r.objective)),
                ("merit", get(|r| r.merit)),
                ("estimate_status", estimate.code()),
            ],
        );
        output
            .diagnostics
            .extend_from_slice(self.estimator.diagnostics());
        Ok(())
    }
}
