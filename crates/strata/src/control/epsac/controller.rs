//! The nonlinear EPSAC controller (De Keyser 1998; SPEC B.3).

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use super::settings::EpsacSettings;
use super::workspace::EpsacWorkspace;
use crate::control::controller::check_observation;
use crate::control::lmga::estimate_code;
use crate::control::{ControlOutput, ControlStatus, Controller, Observation};
use crate::error::ControlError;
use crate::estimate::{
    DisturbanceFilter, EstimateStatus, Estimator, MeasuredDisturbances, OutputDisturbance,
};
use crate::parametrize::Parametrization;
use crate::predict::{MovePlan, PredictionDims, output_sensitivities, perturbation_steps, rollout};
use crate::problem::{ControlProblem, Objective, OutputLimit, Tracking};
use crate::solve::qp::{QpRescue, QpSolver, QpStatus};
use crate::solve::{QpInputs, TrackingQp};

/// Nonlinear EPSAC: per sample, starting from the previous optimal plan shifted by one
/// sample, repeat
/// 1. base response `y_base` of the nonlinear model driven by `u_base` from the estimator's
///    state, plus its output offset (by default the disturbance prediction `n(t+k|t)` of the
///    model in parallel with the plant, [`OutputDisturbance`]);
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

/// The `qp_status` diagnostic of a QP status (documented in `docs/epsac.md`).
fn qp_code(status: QpStatus) -> f64 {
    match status {
        QpStatus::Solved => 0.0,
        QpStatus::AlmostSolved => 1.0,
        QpStatus::MaxIterations => 2.0,
        QpStatus::MaxTime => 3.0,
        QpStatus::InsufficientProgress => 4.0,
        QpStatus::Infeasible => 5.0,
        QpStatus::Unbounded => 6.0,
        QpStatus::NotConvex => 7.0,
        _ => 8.0,
    }
}

fn invalid(field: &str, value: impl ToString, accepted: &str) -> ControlError {
    ControlError::InvalidSetting {
        field: field.into(),
        value: value.to_string(),
        accepted: accepted.into(),
    }
}

impl EpsacController {
    /// An EPSAC controller for `problem`; the model in parallel of the default estimator
    /// ([`OutputDisturbance`], integrating) starts at `initial_state` (the plant's initial
    /// state as known to the controller).
    pub fn new(
        problem: ControlProblem,
        settings: EpsacSettings,
        initial_state: Vec<f64>,
    ) -> Result<Self, ControlError> {
        problem.validate()?;
        let info = problem.model.info().clone();
        settings.validate(&info)?;
        let tracking = match &problem.objective {
            Objective::Tracking(t) => t.clone(),
            Objective::Prioritised(_) => {
                return Err(invalid(
                    "objective",
                    "prioritised goals",
                    "a tracking objective (EPSAC solves tracking objectives; use lmga or psmga \
                     for priority levels)",
                ));
            }
        };
        if let Parametrization::StairLike(_) = problem.parametrization {
            return Err(invalid(
                "parametrization",
                "stair_like",
                "control_horizon (with or without move blocking); the stair-like plan is the \
                 GA's (lmga, psmga)",
            ));
        }
        let move_plan = problem.move_plan();
        let dims = PredictionDims::new(problem.model.as_ref(), &move_plan);
        let scales = settings.input_scales(&problem.bounds);
        let workspace = EpsacWorkspace::new(&move_plan, dims, scales, &problem.bounds);
        let mut qp_settings = settings.qp;
        if let Some(budget) = settings.max_duration {
            qp_settings.time_limit = Some(budget.as_secs_f64());
        }
        let mut qp = QpSolver::new(qp_settings, settings.qp_backend)
            .map_err(|e| invalid("qp", e, "valid QP settings"))?;
        let (variables, rows) = TrackingQp::largest(dims);
        qp.reserve(variables, rows);
        let estimator = Box::new(OutputDisturbance::new(
            problem.model.clone_box(),
            DisturbanceFilter::Integrating,
            initial_state,
        )?);
        let limits = (0..info.output_dim())
            .map(|i| problem.output_limit(i))
            .collect();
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

    /// Replaces the estimator (default: [`OutputDisturbance`], integrating).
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
                regularisation: self.settings.hessian_regularisation,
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
                result.qp_status = qp_code(solution.status);
                return result;
            }
            result.qp_iterations += solution.iterations;
            result.qp_status = qp_code(solution.status);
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
        self.measured
            .apply(self.problem.model.as_mut(), obs.measured_disturbances);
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
                    ("estimate_status", estimate_code(estimate)),
                ],
            );
            return Ok(());
        }
        let deadline = self.settings.max_duration.map(|d| started + d);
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
            ControlStatus::Solved if estimate == EstimateStatus::OffsetDisabled => {
                ControlStatus::DegradedEstimate
            }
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
                ("estimate_status", estimate_code(estimate)),
            ],
        );
        Ok(())
    }
}
