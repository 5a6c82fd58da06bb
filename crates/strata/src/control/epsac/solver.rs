//! One sample of nonlinear EPSAC (De Keyser 1998; SPEC B.3): the iterated on-line
//! linearisation with a QP, as a [`StepSolver`].

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use std::time::Duration;

use super::info::EpsacInfo;
use super::settings::EpsacSettings;
use super::workspace::EpsacWorkspace;
use crate::control::ControlStatus;
use crate::control::levels::{PriorityLevels, step_plan};
use crate::control::preparation::{Preparation, Prepared, QpParts};
use crate::control::step_solver::{PrepareContext, StepContext, StepOutcome, StepSolver};
use crate::model::DiscreteModel;
use crate::predict::{
    MovePlan, RecedingPlan, SensitivityMethod, output_sensitivities, perturbation_steps, rollout,
};
use crate::problem::{OutputLimit, Tracking};
use crate::solve::qp::{QpRescue, QpSolver, QpStatus};
use crate::solve::{LexicographicStatus, QpInputs};

/// Nonlinear EPSAC's algorithm: per sample, from the plan the shell shifted, repeat
/// 1. the base response `y_base` of the nonlinear model driven by `u_base` from the
///    estimate, plus the estimator's output offset;
/// 2. `G` of `Y = Ȳ + G·U` (LTI, LTV or by perturbation, [`SensitivityMethod`]);
/// 3. the QP in `U = [δu(t|t) … δu(t+Nu−1|t)]` of the tracking objective with the `u`, `Δu`
///    and `y` bounds (hard rows, or softened by slacks), with the QP rescue;
///    `u_base ← u_base + δu*`;
///
/// until `Σ(δu/s)² < ε`, the iteration cap or the time budget.
///
/// With `max_iterations = 1` on a tracking objective the sample splits around the
/// measurement as NMPC's real-time iteration does
/// ([`Controller::prepare`](crate::control::Controller::prepare)): steps 1 and 2 and the QP's
/// Hessian and rows (and its factor, dense backend) about the predicted state and the shifted
/// plan before the measurement, the QP's linear term and output rows and the QP itself after
/// it — the same iterate, bit for bit, as without the preparation.
#[derive(Debug, Clone)]
pub struct EpsacSolver {
    pub(crate) tracking: Tracking,
    pub(crate) limits: Vec<OutputLimit>,
    pub(crate) move_plan: MovePlan,
    pub(crate) settings: EpsacSettings,
    pub(crate) workspace: EpsacWorkspace,
    pub(crate) qp: QpSolver,
    pub(crate) name: String,
    pub(crate) info: EpsacInfo,
    /// The prioritised objective (none: the tracking objective).
    pub(crate) levels: Option<Box<PriorityLevels>>,
    /// The preparation of the next sample (one iteration per sample, tracking objective).
    pub(crate) preparation: Preparation,
}

impl EpsacSolver {
    /// The settings.
    pub fn settings(&self) -> &EpsacSettings {
        &self.settings
    }

    /// The workspace.
    pub fn workspace(&self) -> &EpsacWorkspace {
        &self.workspace
    }

    /// The info of the last sample.
    pub fn info(&self) -> &EpsacInfo {
        &self.info
    }

    /// The prioritised objective and its last account (none for a tracking problem).
    pub fn levels(&self) -> Option<&PriorityLevels> {
        self.levels.as_deref()
    }
}

impl StepSolver for EpsacSolver {
    fn name(&self) -> &str {
        &self.name
    }

    fn time_budget(&self) -> Option<Duration> {
        self.settings.tracking.max_duration
    }

    fn skip(&mut self) {
        self.info = EpsacInfo::not_solved();
        // A preparation is for the sample after the one it followed.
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
        if !self.splits() {
            return false;
        }
        let problem = context.problem;
        let mut preparation = std::mem::take(&mut self.preparation);
        let ws = &mut self.workspace;
        let finite = preparation.begin(context, &self.move_plan)
            && linearise(
                problem.model.as_ref(),
                &preparation.state,
                &preparation.plan,
                &self.settings,
                &self.move_plan,
                ws,
                1,
            );
        if finite {
            let parts = QpParts {
                tracking: &self.tracking,
                limits: &self.limits,
                regularisation: self.settings.tracking.hessian_regularisation,
                outputs: &ws.outputs,
                g: &ws.g,
            };
            preparation.finish(context, parts, &mut ws.tracking, &mut self.qp);
        }
        self.preparation = preparation;
        finite
    }

    fn write_info(&self, diagnostics: &mut Vec<(&'static str, f64)>) {
        self.info.write(diagnostics);
        if let Some(levels) = &self.levels {
            levels.write(diagnostics);
        }
    }

    fn solve(&mut self, context: &StepContext<'_>, receding: &mut RecedingPlan) -> StepOutcome {
        self.info = EpsacInfo::not_solved();
        let problem = context.problem;
        let obs = context.observation;
        if let Some(levels) = self.levels.as_deref_mut() {
            levels.begin_sample(problem, &self.move_plan, obs, &mut receding.plan);
        }
        let termination =
            context.termination(self.settings.tolerance, self.settings.max_iterations);
        let mut status = ControlStatus::MaxIterations;
        // A preparation holds only for the first (and only) iteration.
        let mut prepared = if self.splits() {
            self.preparation.take(context, receding)
        } else {
            Prepared::No
        };
        for iteration in termination.iterations() {
            if termination.out_of_time(iteration) {
                status = ControlStatus::OutOfTime;
                break;
            }
            self.info.iterations = iteration;
            let ws = &mut self.workspace;
            let model = problem.model.as_ref();
            let finite = match prepared {
                Prepared::No => linearise(
                    model,
                    context.state,
                    &receding.plan,
                    &self.settings,
                    &self.move_plan,
                    ws,
                    iteration,
                ),
                Prepared::AtTheEstimate => true,
                // The base response from the estimate, `G` the prediction's.
                Prepared::OtherState => rollout(
                    model,
                    context.state,
                    &receding.plan,
                    &mut ws.states,
                    &mut ws.outputs,
                ),
            };
            if !finite {
                status = ControlStatus::NumericalFailure;
                break;
            }
            let step = if self.levels.is_some() {
                self.prioritised_step(context, receding)
            } else {
                self.tracking_step(context, receding, prepared != Prepared::No)
            };
            prepared = Prepared::No;
            match step {
                Ok(du2) => {
                    self.info.final_du2 = du2;
                    if termination.converged(du2) {
                        self.info.converged = true;
                        status = ControlStatus::Solved;
                        break;
                    }
                }
                Err(failed) => {
                    status = failed;
                    break;
                }
            }
        }
        // The last iterate is applied when the iteration ended normally, at the cap or out of
        // time, after at least one finite step.
        let usable = matches!(
            status,
            ControlStatus::Solved | ControlStatus::MaxIterations | ControlStatus::OutOfTime
        ) && self.info.iterations > 0
            && self.info.final_du2.is_finite();
        StepOutcome {
            status,
            iterations: self.info.iterations,
            usable,
        }
    }
}

impl EpsacSolver {
    /// Whether a sample splits around the measurement: one iteration on a tracking objective.
    fn splits(&self) -> bool {
        self.settings.max_iterations == 1 && self.levels.is_none()
    }

    /// Step 3 of an iteration on the tracking objective: the tracking QP about the base
    /// response (from the preparation's QP when `prepared`, refilling only what the
    /// measurement changes), its step applied to the plan; `Σ(δu/s)²`, or the status that
    /// ends the sample.
    fn tracking_step(
        &mut self,
        context: &StepContext<'_>,
        receding: &mut RecedingPlan,
        prepared: bool,
    ) -> Result<f64, ControlStatus> {
        let cols = self.workspace.dims.cols();
        let problem = context.problem;
        let obs = context.observation;
        let ws = &mut self.workspace;
        let inputs = QpInputs {
            tracking: &self.tracking,
            bounds: &problem.bounds,
            limits: &self.limits,
            reference: obs.reference,
            disturbance: context.offset,
            previous_input: obs.previous_input,
            regularisation: self.settings.tracking.hessian_regularisation,
            plan: &receding.plan,
            outputs: &ws.outputs,
            g: &ws.g,
        };
        if !(prepared && ws.tracking.update_outputs(&inputs)) {
            ws.tracking.assemble(&inputs);
        }
        let (solution, rescue) = self
            .qp
            .solve_with_rescue(&ws.tracking.qp, context.deadline)
            .map_err(|_| ControlStatus::NumericalFailure)?;
        self.info.qp_rescue = self.info.qp_rescue.max(rescue.code());
        if rescue == QpRescue::Failed {
            self.info.qp_status = solution.status.code();
            return Err(ControlStatus::NumericalFailure);
        }
        self.info.qp_iterations += solution.iterations;
        self.info.qp_status = solution.status.code();
        match solution.status {
            QpStatus::Solved => {}
            QpStatus::Infeasible => return Err(ControlStatus::Infeasible),
            QpStatus::MaxTime => return Err(ControlStatus::OutOfTime),
            _ => return Err(ControlStatus::NumericalFailure),
        }
        let scaled = &solution.point[..cols];
        self.info.output_slack = solution.point[cols..].iter().copied().fold(0.0, f64::max);
        let du2: f64 = scaled.iter().map(|v| v * v).sum();
        receding.step(
            &self.move_plan,
            &problem.bounds,
            obs.previous_input,
            scaled,
            &ws.tracking.scales,
            1.0,
        );
        Ok(du2)
    }

    /// Step 3 of an iteration on prioritised goals: the lexicographic QP of the goals'
    /// residuals linearised about the base response in place of the tracking QP, its step
    /// applied to the plan in level form; `Σ(δu/s)²`, or the status that ends the sample.
    fn prioritised_step(
        &mut self,
        context: &StepContext<'_>,
        receding: &mut RecedingPlan,
    ) -> Result<f64, ControlStatus> {
        let Some(levels) = self.levels.as_deref_mut() else {
            return Err(ControlStatus::NumericalFailure);
        };
        let problem = context.problem;
        let obs = context.observation;
        let ws = &mut self.workspace;
        levels.assemble(
            &self.move_plan,
            ws.dims,
            &problem.bounds,
            &ws.tracking.scales,
            &receding.plan,
            &ws.outputs,
            context.offset,
            &ws.g,
            obs.previous_input,
        );
        let solution = levels
            .solver
            .solve(&levels.problem, &mut self.qp, context.deadline);
        self.info.qp_rescue = self.info.qp_rescue.max(solution.qp_rescue);
        self.info.qp_iterations += solution.qp_iterations;
        self.info.qp_status = solution.qp_status;
        levels.outcomes.clear();
        levels.outcomes.extend_from_slice(&solution.levels);
        match solution.status {
            LexicographicStatus::Solved => {}
            LexicographicStatus::Infeasible => return Err(ControlStatus::Infeasible),
            LexicographicStatus::MaxTime => return Err(ControlStatus::OutOfTime),
            LexicographicStatus::Failed(_) => return Err(ControlStatus::NumericalFailure),
        }
        let du2: f64 = solution.point.iter().map(|v| v * v).sum();
        step_plan(
            &mut receding.plan,
            &self.move_plan,
            &problem.bounds,
            obs.previous_input,
            &solution.point,
            &ws.tracking.scales,
        );
        Ok(du2)
    }
}

/// Steps 1 and 2 of an iteration, shared by the tracking and the prioritised objective: the
/// base response of `plan` from `x0` (into the workspace's states and outputs), then `G` —
/// at every iteration, or once per sample at the first for the LTI sensitivities. False on a
/// numerical failure of either.
fn linearise(
    model: &dyn DiscreteModel,
    x0: &[f64],
    plan: &[f64],
    settings: &EpsacSettings,
    move_plan: &MovePlan,
    ws: &mut EpsacWorkspace,
    iteration: usize,
) -> bool {
    if !rollout(model, x0, plan, &mut ws.states, &mut ws.outputs) {
        return false;
    }
    if settings.sensitivity == SensitivityMethod::Lti && iteration > 1 {
        return true;
    }
    if settings.sensitivity.uses_differences() {
        perturbation_steps(
            settings.perturbation_step,
            &ws.tracking.scales,
            &plan[..ws.dims.m],
            &mut ws.steps,
        );
    }
    output_sensitivities(
        model,
        move_plan,
        settings.sensitivity,
        &ws.states,
        plan,
        &ws.outputs,
        &ws.steps,
        &mut ws.buffers,
        &mut ws.g,
    )
}
