//! The real-time iteration of NMPC (Diehl, Bock and Schlöder's RTI; SPEC B.2's single-shooting
//! problem): one Gauss–Newton QP per sample, full step, the work split around the measurement.
//!
//! - **Preparation** ([`SqpSolver::prepare_rti`], after `u(k)` is applied): the state the
//!   model predicts for the next sample, `x̂(k+1|k) = f(x̂(k), u(k))`; the plan shifted as the
//!   next sample will shift it; the rollout, the step Jacobians and the exact output
//!   sensitivities `G` about that prediction; the QP's Hessian `2·G̃ᵀΓG̃ + …`, its rows and
//!   (with the dense backend) its factorisation — everything but what the measurement
//!   changes.
//! - **Feedback** ([`SqpSolver::solve_rti`], when the measurement has arrived): the
//!   estimate `x̂(k+1)`; when it differs from the prediction (an EKF's correction, a plant
//!   that is not the model), one rollout from it gives the base outputs (a zeroth-order
//!   correction; `G` stays the prediction's); the QP's linear term and output-bound rows from
//!   those outputs, the reference and the offset; the QP; the full step.
//!
//! The feedback checks that the preparation still holds — the plan it started from equals
//! the shifted plan bit for bit and the model's runtime parameters did not change — and
//! linearises at the estimate otherwise, so that a caller who never prepares gets the same
//! iteration, only later. With the model run in parallel (the default estimator) the
//! estimate is the prediction bit for bit, and the feedback is the QP alone.

use super::SqpSolver;
use crate::control::ControlStatus;
use crate::control::preparation::{Prepared, QpParts};
use crate::control::step_solver::{PrepareContext, StepContext, StepOutcome};
use crate::model::DiscreteModel;
use crate::predict::{RecedingPlan, output_sensitivities_from_jacobians, rollout};
use crate::solve::QpInputs;
use crate::solve::qp::{QpRescue, QpStatus};

impl SqpSolver {
    /// The rollout from `x0` along `plan` and `G` about it (the step Jacobians' forward
    /// sensitivities); `false` on a non-finite value.
    fn linearise(&mut self, model: &dyn DiscreteModel, x0: &[f64], plan: &[f64]) -> bool {
        rollout(model, x0, plan, &mut self.states, &mut self.outputs)
            && self.jacobians.compute(model, &self.states, plan)
            && output_sensitivities_from_jacobians(
                &self.move_plan,
                &self.jacobians,
                &mut self.sensitivities,
                &mut self.g,
            )
    }

    /// The preparation phase: linearise and assemble the next sample's QP about the
    /// predicted state and the shifted plan. Returns whether the preparation holds.
    pub(super) fn prepare_rti(&mut self, context: &PrepareContext<'_>) -> bool {
        let problem = context.problem;
        let model = problem.model.as_ref();
        let mut preparation = std::mem::take(&mut self.preparation);
        let finite = preparation.begin(context, &self.move_plan)
            && self.linearise(model, &preparation.state, &preparation.plan);
        if finite {
            let parts = QpParts {
                tracking: &self.tracking,
                limits: &self.limits,
                regularisation: self.settings.tracking.hessian_regularisation,
                outputs: &self.outputs,
                g: &self.g,
            };
            preparation.finish(context, parts, &mut self.tracking_qp, &mut self.qp);
        }
        self.preparation = preparation;
        finite
    }

    /// The feedback phase: the QP from the preparation (or a linearisation at the estimate
    /// when none holds), its solution and the full step.
    pub(super) fn solve_rti(
        &mut self,
        context: &StepContext<'_>,
        receding: &mut RecedingPlan,
    ) -> StepOutcome {
        self.info = super::NmpcInfo::started();
        let problem = context.problem;
        let obs = context.observation;
        let model = problem.model.as_ref();
        let x0 = context.state;
        let prepared = self.preparation.take(context, receding);
        let finite = match prepared {
            Prepared::No => self.linearise(model, x0, &receding.plan),
            Prepared::AtTheEstimate => true,
            Prepared::OtherState => rollout(
                model,
                x0,
                &receding.plan,
                &mut self.states,
                &mut self.outputs,
            ),
        };
        if !finite {
            return StepOutcome::failed(ControlStatus::NumericalFailure, 0);
        }
        let inputs = QpInputs {
            tracking: &self.tracking,
            bounds: &problem.bounds,
            limits: &self.limits,
            reference: obs.reference,
            disturbance: context.offset,
            previous_input: obs.previous_input,
            regularisation: self.settings.tracking.hessian_regularisation,
            plan: &receding.plan,
            outputs: &self.outputs,
            g: &self.g,
        };
        if !(prepared != Prepared::No && self.tracking_qp.update_outputs(&inputs)) {
            // Assembled here: the solve below factorises it (no separate preparation).
            self.tracking_qp.assemble(&inputs);
        }
        let qp = &self.tracking_qp.qp;
        let (solution, rescue) = match self.qp.solve_with_rescue(qp, context.deadline) {
            Ok(solved) => solved,
            Err(_) => return Self::failed(ControlStatus::NumericalFailure, 1),
        };
        self.info.qp_rescue = rescue.code() as f64;
        self.info.qp_iterations = solution.iterations as f64;
        self.info.qp_status = solution.status.code();
        if rescue == QpRescue::Failed {
            return Self::failed(ControlStatus::NumericalFailure, 1);
        }
        let status = match solution.status {
            QpStatus::Solved => ControlStatus::Solved,
            QpStatus::Infeasible => return Self::failed(ControlStatus::Infeasible, 1),
            QpStatus::MaxTime => return StepOutcome::failed(ControlStatus::OutOfTime, 1),
            _ => return Self::failed(ControlStatus::NumericalFailure, 1),
        };
        let cols = self.dims.cols();
        let scaled = &solution.point[..cols];
        self.info.active_constraints =
            solution.multipliers.iter().filter(|v| **v != 0.0).count() as f64;
        self.info.predicted_decrease = -solution.objective.min(0.0);
        self.info.largest_scaled_step = scaled.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.info.step_length = 1.0;
        RecedingPlan::step_plan(
            &mut receding.plan,
            &self.move_plan,
            &problem.bounds,
            obs.previous_input,
            scaled,
            self.tracking_qp.scales(),
            1.0,
        );
        StepOutcome {
            status,
            iterations: 1,
            usable: true,
        }
    }
}
