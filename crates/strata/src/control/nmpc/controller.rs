//! The NMPC controller: the predictive-controller shell around the SQP or PANOC
//! (SPEC B.2).

use std::time::Duration;

use super::info::NmpcInfo;
use super::panoc_solver::PanocSolver;
use super::settings::{HessianApproximation, NlpSolver, NmpcSettings};
use super::sqp::SqpSolver;
use crate::control::PredictiveController;
use crate::control::levels::PriorityLevels;
use crate::control::step_solver::{PrepareContext, StepContext, StepOutcome, StepSolver};
use crate::control::tracking_setup::{
    TrackingSetup, default_estimator, tracking_qp_solver, tracking_setup,
};
use crate::error::ControlError;
use crate::predict::RecedingPlan;
use crate::problem::ControlProblem;
use crate::solve::TrackingQp;

/// Standard NMPC: the [`PredictiveController`] shell around the [`NmpcSolver`] the settings
/// choose — the SQP on the single-shooting problem ([`SqpSolver`]) or PANOC
/// ([`PanocSolver`], the cross-check).
///
/// Statuses: `solved`, `max_iterations` / `out_of_time` (the best iterate so far is
/// applied), `not_converged` (the line search could not decrease the merit function although
/// the QP predicts a decrease above `tol²·(1 + |merit|)`: the current iterate is applied),
/// `infeasible` / `numerical_failure` (the QP failed, after its rescue, or the model gave
/// non-finite values at the start: the shifted previous plan projected onto the bounds).
/// The default estimator is [`OutputDisturbance`](crate::estimate::OutputDisturbance)
/// (integrating).
pub type NmpcController = PredictiveController<NmpcSolver>;

/// The step solver of [`NmpcController`]: the SQP or PANOC.
// One solver per controller, built once and held by value: the unused bytes of the smaller
// variant cost nothing per step, a box would cost a pointer chase in every call.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum NmpcSolver {
    /// Sequential quadratic programming (the default).
    Sqp(SqpSolver),
    /// PANOC, through Optimization Engine.
    Panoc(PanocSolver),
}

impl NmpcSolver {
    fn inner(&self) -> &dyn StepSolver {
        match self {
            Self::Sqp(s) => s,
            Self::Panoc(s) => s,
        }
    }

    fn inner_mut(&mut self) -> &mut dyn StepSolver {
        match self {
            Self::Sqp(s) => s,
            Self::Panoc(s) => s,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &NmpcSettings {
        match self {
            Self::Sqp(s) => s.settings(),
            Self::Panoc(s) => s.settings(),
        }
    }
}

impl StepSolver for NmpcSolver {
    fn name(&self) -> &str {
        self.inner().name()
    }
    fn time_budget(&self) -> Option<Duration> {
        self.inner().time_budget()
    }
    fn solve(&mut self, context: &StepContext<'_>, plan: &mut RecedingPlan) -> StepOutcome {
        self.inner_mut().solve(context, plan)
    }
    fn prepare(&mut self, context: &PrepareContext<'_>) -> bool {
        self.inner_mut().prepare(context)
    }
    fn skip(&mut self) {
        self.inner_mut().skip();
    }
    fn reset(&mut self) {
        self.inner_mut().reset();
    }
    fn write_info(&self, diagnostics: &mut Vec<(&'static str, f64)>) {
        self.inner().write_info(diagnostics);
    }
}

impl PredictiveController<NmpcSolver> {
    /// An NMPC controller for `problem` (a tracking objective with a control-horizon plan, with
    /// or without move blocking; or prioritised goals with a control horizon or the stair-like
    /// plan, solved by the SQP's hierarchical Gauss–Newton steps); the model in parallel of the
    /// default estimator starts at `initial_state`.
    pub fn new(
        problem: ControlProblem,
        settings: NmpcSettings,
        initial_state: Vec<f64>,
    ) -> Result<Self, ControlError> {
        settings.validate(problem.model.info())?;
        let TrackingSetup {
            tracking,
            priorities,
            move_plan,
            dims,
            limits,
        } = tracking_setup(&problem, "NMPC")?;
        // `hybrid` is Gauss-Newton for the real-time iteration (one iterate per sample) and
        // the hierarchical steps (one objective per level).
        if settings.nlp_solver == NlpSolver::Rti && settings.hessian == HessianApproximation::Bfgs {
            return Err(ControlError::invalid(
                "hessian",
                settings.hessian.as_str(),
                "gauss_newton or hybrid with nlp_solver = \"rti\" (the real-time \
                 iteration is one Gauss-Newton QP per sample)",
            ));
        }
        if priorities.is_some() {
            if settings.nlp_solver != NlpSolver::Sqp {
                return Err(ControlError::invalid(
                    "nlp_solver",
                    settings.nlp_solver.as_str(),
                    "sqp with priority levels (the SQP solves them exactly by hierarchical \
                     Gauss-Newton steps; PANOC and the real-time iteration have no lexicographic form)",
                ));
            }
            if settings.hessian == HessianApproximation::Bfgs {
                return Err(ControlError::invalid(
                    "hessian",
                    settings.hessian.as_str(),
                    "gauss_newton or hybrid with priority levels (each level's QP is the \
                     Gauss-Newton model of its residuals)",
                ));
            }
        }
        let scales = settings.input_scales(&problem.bounds);
        let estimator = default_estimator(&problem, initial_state)?;
        let solver = match settings.nlp_solver {
            NlpSolver::Sqp | NlpSolver::Rti => {
                let tracking_qp = TrackingQp::new(&move_plan, dims, scales, &problem.bounds);
                let mut qp = tracking_qp_solver(&settings.tracking, dims)?;
                let levels = PriorityLevels::boxed(
                    priorities.as_ref(),
                    &limits,
                    &problem.bounds,
                    dims,
                    settings.priority_tolerance,
                    settings.level_solver,
                    &mut qp,
                )?;
                NmpcSolver::Sqp(SqpSolver::new(
                    tracking,
                    limits,
                    move_plan,
                    settings,
                    dims,
                    tracking_qp,
                    qp,
                    levels,
                ))
            }
            NlpSolver::Panoc => NmpcSolver::Panoc(PanocSolver::new(
                tracking,
                &limits,
                move_plan,
                settings,
                dims,
                &problem.bounds,
                scales,
            )),
        };
        Ok(Self::from_parts(problem, solver, estimator))
    }

    /// Settings in use.
    pub fn settings(&self) -> &NmpcSettings {
        self.solver().settings()
    }

    /// The info of the last sample.
    pub fn info(&self) -> NmpcInfo {
        match self.solver() {
            NmpcSolver::Sqp(s) => *s.info(),
            NmpcSolver::Panoc(s) => *s.info(),
        }
    }
}
