//! The nonlinear EPSAC controller (De Keyser 1998; SPEC B.3).

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use super::settings::EpsacSettings;
use super::workspace::EpsacWorkspace;
use crate::control::controller::check_observation;
use crate::control::tracking_setup::{
    TrackingSetup, default_estimator, tracking_qp_solver, tracking_setup,
};
use crate::control::{ControlOutput, ControlStatus, Controller, Observation};
use crate::error::ControlError;
use crate::estimate::{EstimateStatus, Estimator, MeasuredDisturbances};
use crate::predict::{MovePlan, output_sensitivities, perturbation_steps, rollout};
use crate::problem::{ControlProblem, OutputLimit, Tracking};
use crate::solve::QpInputs;
use crate::solve::qp::{QpRescue, QpSolver, QpStatus};

/// Nonlinear EPSAC: per sample, starting from the previous optimal plan shifted by one
/// sample, repeat
/// 1. base response `y_base` of the nonlinear model driven by `u_base` from the estimator's
///    state, plus its output offset (by default the disturbance prediction `n(t+k|t)` of the
///    model in parallel with the plant, [`OutputDisturbance`](crate::estimate::OutputDisturbance));
/// 2. `G` of `Y = Ȳ + G·U` (LTI, LTV or by perturbation, see
///    [`SensitivityMethod`](crate::predict::SensitivityMethod));
/// 3. the QP in `U = [δu(t|t) … δu(t+Nu−1|t)]` of the tracking objective with the `u`, `Δu`
///    and `y` bounds (hard rows, or softened by slacks); `u_base ← u_base + δu*`;
///
/// until `Σ(δu/s)² < ε`, the iteration cap or the time budget.
///
/// Statuses: `Solved` (converged), `MaxIterations` / `OutOfTime` (the last iterate is
/// applied), `Infeasible` / `NumericalFailure` when a QP fails or the model gives non-finite
/// values during the base response: the shifted previous plan projected onto the bounds is
/// applied. A non-finite measurement gives `NumericalFailure` with the previous input held
/// (projected onto the bounds). Wrong dimensions and a non-finite previous input are errors.
///
/// The problem must have a tracking objective and a control-horizon parametrisation (with or
/// without move blocking).
#[derive(Debug, Clone)]
pub struct EpsacController {
    problem: ControlProblem,
    tracking: Tracking,
    limits: Vec<OutputLimit>,
    move_plan: MovePlan,
    settings: EpsacSettings,
    workspace: EpsacWorkspace,
    estimator: Box<dyn Estimator>,
    measured: MeasuredDisturbances,
    qp: QpSolver,
    name: String,
}

/// Result of one EPSAC step before it is turned into a [`ControlOutput`].
struct StepResult {
    status: ControlStatus,
    iterations: usize,
    converged: bool,
    final_du2: f64,
    qp_iterations: usize,
    qp_status: f64,
    /// The largest [`QpRescue::code`] of the step's QPs.
    qp_rescue: usize,
    slack: f64,
}

impl StepResult {
    fn failed(status: ControlStatus) -> Self {
        Self {
            status,
            iterations: 0,
            converged: false,
            final_du2: f64::NAN,
            qp_iterations: 0,
            qp_status: f64::NAN,
            qp_rescue: 0,
            slack: 0.0,
        }
    }
}

impl EpsacController {
    /// An EPSAC controller for `problem`; the model in parallel of the default estimator
    /// ([`OutputDisturbance`](crate::estimate::OutputDisturbance), integrating) starts at `initial_state` (the plant's initial
    /// state as known to the controller).
    pub fn new(
        problem: ControlProblem,
        settings: EpsacSettings,
        initial_state: Vec<f64>,
    ) -> Result<Self, ControlError> {
        settings.validate(problem.model.info())?;
        let TrackingSetup {
            tracking,
            move_plan,
            dims,
            limits,
        } = tracking_setup(&problem, "EPSAC")?;
        let scales = settings.input_scales(&problem.bounds);
        let workspace = EpsacWorkspace::new(&move_plan, dims, scales, &problem.bounds);
        let qp = tracking_qp_solver(
            settings.tracking.qp,
            settings.tracking.qp_backend,
            settings.tracking.max_duration,
            dims,
        )?;
        let estimator = default_estimator(&problem, initial_state)?;
        let name = format!("epsac_{}", settings.sensitivity.as_str());
        Ok(Self {
            tracking,
            limits,
            move_plan,
            workspace,
            qp,
            estimator,
            measured: MeasuredDisturbances::default(),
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
    pub fn settings(&self) -> &EpsacSettings {
        &self.settings
    }

    /// The problem.
    pub fn problem(&self) -> &ControlProblem {
        &self.problem
    }

    /// The workspace (current base plan).
    pub fn workspace(&self) -> &EpsacWorkspace {
        &self.workspace
    }

    fn iterate(&mut self, obs: &Observation<'_>, deadline: Option<Instant>) -> StepResult {
        let d = self.workspace.dims;
        let cols = d.cols();
        let mut result = StepResult {
            status: ControlStatus::MaxIterations,
            qp_status: f64::NAN,
            ..StepResult::failed(ControlStatus::MaxIterations)
        };
        let model = self.problem.model.as_ref();
        let x0 = self.estimator.state();
        let offset = self.estimator.output_offset();
        for iteration in 1..=self.settings.max_iterations {
            if iteration > 1 && deadline.is_some_and(|t| Instant::now() >= t) {
                result.status = ControlStatus::OutOfTime;
                return result;
            }
            result.iterations = iteration;
            let ws = &mut self.workspace;
            if !rollout(
                model,
                x0,
                &ws.receding.plan,
                &mut ws.states,
                &mut ws.outputs,
            ) {
                result.status = ControlStatus::NumericalFailure;
                return result;
            }
            // LTI: linearised once per sample, at the first iteration.
            let relinearise = !(self.settings.sensitivity
                == crate::predict::SensitivityMethod::Lti
                && iteration > 1);
            if relinearise {
                if self.settings.sensitivity.uses_differences() {
                    perturbation_steps(
                        self.settings.perturbation_step,
                        &ws.tracking.scales,
                        &ws.receding.plan[..d.m],
                        &mut ws.steps,
                    );
                }
                let ok = output_sensitivities(
                    model,
                    &self.move_plan,
                    self.settings.sensitivity,
                    &ws.states,
                    &ws.receding.plan,
                    &ws.outputs,
                    &ws.steps,
                    &mut ws.buffers,
                    &mut ws.g,
                );
                if !ok {
                    result.status = ControlStatus::NumericalFailure;
                    return result;
                }
            }
            ws.tracking.assemble(&QpInputs {
                tracking: &self.tracking,
                bounds: &self.problem.bounds,
                limits: &self.limits,
                reference: obs.reference,
                disturbance: offset,
                previous_input: obs.previous_input,
                regularisation: self.settings.tracking.hessian_regularisation,
                plan: &ws.receding.plan,
                outputs: &ws.outputs,
                g: &ws.g,
            });
            let (solution, rescue) = match self.qp.solve_with_rescue(&ws.tracking.qp, deadline) {
                Ok(solved) => solved,
                Err(_) => {
                    result.status = ControlStatus::NumericalFailure;
                    return result;
                }
            };
            result.qp_rescue = result.qp_rescue.max(rescue.code());
            if rescue == QpRescue::Failed {
                result.status = ControlStatus::NumericalFailure;
                result.qp_status = solution.status.code();
                return result;
            }
            result.qp_iterations += solution.iterations;
            result.qp_status = solution.status.code();
            match solution.status {
                QpStatus::Solved => {}
                QpStatus::Infeasible => {
                    result.status = ControlStatus::Infeasible;
                    return result;
                }
                QpStatus::MaxTime => {
                    result.status = ControlStatus::OutOfTime;
                    return result;
                }
                _ => {
                    result.status = ControlStatus::NumericalFailure;
                    return result;
                }
            }
            let scaled = &solution.point[..cols];
            result.slack = solution.point[cols..].iter().copied().fold(0.0, f64::max);
            let du2: f64 = scaled.iter().map(|v| v * v).sum();
            ws.receding.step(
                &self.move_plan,
                &self.problem.bounds,
                obs.previous_input,
                scaled,
                &ws.tracking.scales,
                1.0,
            );
            result.final_du2 = du2;
            if du2 < self.settings.tolerance {
                result.converged = true;
                result.status = ControlStatus::Solved;
                return result;
            }
        }
        result
    }
}

impl Controller for EpsacController {
    fn name(&self) -> &str {
        &self.name
    }

    fn compute_into(
        &mut self,
        obs: &Observation<'_>,
        output: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        let started = Instant::now();
        let d = self.workspace.dims;
        check_observation(obs, d.p, d.m)?;
        let estimate = self.estimator.estimate(obs)?;
        self.measured.apply_with_estimate(
            self.problem.model.as_mut(),
            obs.measured_disturbances,
            self.estimator.as_ref(),
        );
        self.workspace
            .receding
            .shift(&self.move_plan, &self.problem.bounds, obs.previous_input);
        if estimate == EstimateStatus::NonFiniteMeasurement {
            self.workspace
                .receding
                .apply_held(&self.problem.bounds, obs.previous_input);
            output.set(
                &self.workspace.receding.input,
                ControlStatus::NumericalFailure,
                0,
                &[
                    ("converged", 0.0),
                    ("non_finite_measurement", 1.0),
                    ("estimate_status", estimate.code()),
                ],
            );
            output
                .diagnostics
                .extend_from_slice(self.estimator.diagnostics());
            return Ok(());
        }
        let deadline = self.settings.tracking.max_duration.map(|d| started + d);
        let step = if estimate == EstimateStatus::NonFiniteModel {
            StepResult::failed(ControlStatus::NumericalFailure)
        } else {
            self.iterate(obs, deadline)
        };
        match step.status {
            ControlStatus::Solved | ControlStatus::MaxIterations | ControlStatus::OutOfTime
                if step.iterations > 0 && step.final_du2.is_finite() =>
            {
                self.workspace.receding.apply_first();
            }
            _ => {
                self.qp.reset();
                self.workspace
                    .receding
                    .apply_fallback(&self.problem.bounds, obs.previous_input);
            }
        }
        let status = match step.status {
            ControlStatus::Solved if estimate.is_degraded() => ControlStatus::DegradedEstimate,
            other => other,
        };
        output.set(
            &self.workspace.receding.input,
            status,
            step.iterations,
            &[
                ("converged", f64::from(u8::from(step.converged))),
                ("final_du2", step.final_du2),
                ("qp_iterations", step.qp_iterations as f64),
                ("output_slack", step.slack),
                ("qp_status", step.qp_status),
                ("qp_rescue", step.qp_rescue as f64),
                ("estimate_status", estimate.code()),
            ],
        );
        output
            .diagnostics
            .extend_from_slice(self.estimator.diagnostics());
        Ok(())
    }
}
