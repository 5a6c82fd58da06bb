//! The nonlinear EPSAC controller (De Keyser 1998; SPEC B.3): the predictive-controller shell
//! around [`EpsacSolver`].

use super::info::EpsacInfo;
use super::settings::EpsacSettings;
use super::solver::EpsacSolver;
use super::workspace::EpsacWorkspace;
use crate::control::PredictiveController;
use crate::control::levels::PriorityLevels;
use crate::control::preparation::Preparation;
use crate::control::tracking_setup::{
    TrackingSetup, default_estimator, tracking_qp_solver, tracking_setup,
};
use crate::error::ControlError;
use crate::problem::ControlProblem;

/// Nonlinear EPSAC: the [`PredictiveController`] shell around [`EpsacSolver`] — per sample,
/// from the previous optimal plan shifted by one sample, the iterated linearisation with a QP
/// until `Σ(δu/s)² < ε`, the iteration cap or the time budget.
///
/// Statuses: `Solved` (converged), `MaxIterations` / `OutOfTime` (the last iterate is
/// applied), `Infeasible` / `NumericalFailure` when a QP fails or the model gives non-finite
/// values during the base response: the shifted previous plan projected onto the bounds is
/// applied. A non-finite measurement gives `NumericalFailure` with the previous input held
/// (projected onto the bounds). Wrong dimensions and a non-finite previous input are errors.
///
/// The problem has a tracking objective with a control-horizon parametrisation (with or
/// without move blocking), or prioritised goals (`[[problem.levels]]`) with a control horizon
/// or the stair-like plan: then each iteration solves the goals' lexicographic QP
/// ([`LexicographicSolver`](crate::solve::LexicographicSolver)) instead of the tracking QP,
/// and the account of each level is written as `diag.level.N.violation` / `.met`. The default estimator is
/// [`OutputDisturbance`](crate::estimate::OutputDisturbance) (integrating).
pub type EpsacController = PredictiveController<EpsacSolver>;

impl PredictiveController<EpsacSolver> {
    /// An EPSAC controller for `problem`; the model in parallel of the default estimator
    /// starts at `initial_state` (the plant's initial state as known to the controller).
    pub fn new(
        problem: ControlProblem,
        settings: EpsacSettings,
        initial_state: Vec<f64>,
    ) -> Result<Self, ControlError> {
        settings.validate(problem.model.info())?;
        let TrackingSetup {
            tracking,
            priorities,
            move_plan,
            dims,
            limits,
        } = tracking_setup(&problem, "EPSAC")?;
        let scales = settings.input_scales(&problem.bounds);
        let workspace = EpsacWorkspace::new(&move_plan, dims, scales, &problem.bounds);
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
        let estimator = default_estimator(&problem, initial_state)?;
        let name = format!("epsac_{}", settings.sensitivity.as_str());
        let preparation = if settings.max_iterations == 1 {
            Preparation::new(dims.n, dims.n2 * dims.m, dims.p, dims.m)
        } else {
            Preparation::default()
        };
        let solver = EpsacSolver {
            tracking,
            limits,
            move_plan,
            settings,
            workspace,
            qp,
            name,
            info: EpsacInfo::not_solved(),
            levels,
            preparation,
        };
        Ok(Self::from_parts(problem, solver, estimator))
    }

    /// Settings in use.
    pub fn settings(&self) -> &EpsacSettings {
        self.solver().settings()
    }

    /// The workspace (the base response and `G` of the last iteration).
    pub fn workspace(&self) -> &EpsacWorkspace {
        self.solver().workspace()
    }
}
