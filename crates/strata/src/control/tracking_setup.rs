//! What every tracking controller (EPSAC, NMPC) takes from a [`ControlProblem`] before its
//! algorithm starts: the objective, the input plan, the dimensions, the output limits, a QP
//! solver sized for the largest QP, and the default estimator.

use crate::error::ControlError;
use crate::estimate::{DisturbanceFilter, Estimator, OutputDisturbance};
use crate::parametrize::Parametrization;
use crate::predict::{MovePlan, PredictionDims};
use crate::problem::{ControlProblem, Objective, OutputLimit, Priorities, Tracking};
use crate::solve::TrackingQp;
use crate::solve::qp::QpSolver;

use super::TrackingQpSettings;

/// The parts of a tracking problem a tracking controller works with.
pub(crate) struct TrackingSetup {
    pub tracking: Tracking,
    /// The prioritised goals, resolved against the bounds (a controller that accepts them;
    /// `tracking` is then the default and unused).
    pub priorities: Option<Priorities>,
    pub move_plan: MovePlan,
    pub dims: PredictionDims,
    pub limits: Vec<OutputLimit>,
}

/// Checks that `problem` is one a tracking controller (EPSAC, NMPC; `controller` names it in
/// messages) can solve — a tracking objective with a control-horizon plan, or prioritised
/// goals with a control horizon or the stair-like plan — and splits it.
pub(crate) fn tracking_setup(
    problem: &ControlProblem,
    controller: &str,
) -> Result<TrackingSetup, ControlError> {
    problem.validate()?;
    let (tracking, priorities) = match &problem.objective {
        Objective::Tracking(t) => (t.clone(), None),
        Objective::Prioritised(p) => (
            Tracking::default(),
            Some(p.resolve(problem.model.info(), &problem.bounds)?),
        ),
    };
    if let (Parametrization::StairLike(_), None) = (&problem.parametrization, &priorities) {
        return Err(ControlError::invalid(
            "parametrization",
            "stair_like",
            format!(
                "control_horizon (with or without move blocking) for {controller} on a \
                 tracking objective; the stair-like plan is for priority levels (epsac, nmpc, \
                 lmga, psmga)"
            ),
        ));
    }
    let move_plan = MovePlan::for_problem(problem);
    let dims = PredictionDims::new(problem.model.as_ref(), &move_plan);
    let limits = (0..problem.model.info().output_dim())
        .map(|i| problem.output_limit(i))
        .collect();
    Ok(TrackingSetup {
        tracking,
        priorities,
        move_plan,
        dims,
        limits,
    })
}

/// A QP solver for the tracking QP of `dims`, its buffers reserved for the largest one, with
/// the step's time budget as Clarabel's time limit.
pub(crate) fn tracking_qp_solver(
    tracking: &TrackingQpSettings,
    dims: PredictionDims,
) -> Result<QpSolver, ControlError> {
    let mut settings = tracking.qp;
    if let Some(budget) = tracking.max_duration {
        settings.time_limit = Some(budget.as_secs_f64());
    }
    let mut qp =
        QpSolver::new(settings, tracking.qp_backend).map_err(|e| ControlError::InvalidSetting {
            field: "qp".into(),
            value: e.to_string(),
            accepted: "valid QP settings".into(),
        })?;
    let (variables, rows) = TrackingQp::largest(dims);
    qp.reserve(variables, rows);
    Ok(qp)
}

/// The default estimator of the tracking controllers: the model in parallel with the plant,
/// integrating disturbance, started at `initial_state`.
pub(crate) fn default_estimator(
    problem: &ControlProblem,
    initial_state: Vec<f64>,
) -> Result<Box<dyn Estimator>, ControlError> {
    Ok(Box::new(OutputDisturbance::new(
        problem.model.clone_box(),
        DisturbanceFilter::Integrating,
        initial_state,
    )?))
}
