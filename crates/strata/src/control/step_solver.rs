//! The seam between the [`PredictiveController`](super::PredictiveController) shell and the
//! algorithms that solve one sample's problem (EPSAC's iteration, the SQP, PANOC, the GA).
//! A step solver holds only its algorithm and its workspace; the shell owns everything a
//! predictive controller does around it (the estimate, the runtime parameters, the receding
//! plan, the safe input, statuses, the time budget and the diagnostics' frame).

use std::time::{Duration, Instant};

use crate::control::ControlStatus;
use crate::model::DiscreteModel;
use crate::observation::Observation;
use crate::predict::RecedingPlan;
use crate::problem::ControlProblem;
use crate::solve::Termination;

/// What a step solver sees at one sample.
#[derive(Debug)]
pub struct StepContext<'a, M: DiscreteModel + ?Sized = dyn DiscreteModel> {
    /// The problem, its prediction model holding this sample's measured disturbances and
    /// estimated parameters.
    pub problem: &'a ControlProblem<M>,
    /// The estimate `x̂(k)` the prediction starts from.
    pub state: &'a [f64],
    /// The estimator's output offset, added to every predicted output.
    pub offset: &'a [f64],
    /// The observation of the sample (measured outputs, reference, `u(k−1)`).
    pub observation: &'a Observation<'a>,
    /// The end of the sample's time budget.
    pub deadline: Option<Instant>,
    /// Counts the changes of the prediction model's runtime parameters (measured
    /// disturbances, estimated parameters) since the controller was built: a solver that
    /// prepared a linearisation knows from it whether the model is still the one it used.
    pub revision: u64,
}

/// What a step solver sees when it prepares the next sample (real-time iteration), right
/// after this sample's input was applied and before the next measurement arrives.
#[derive(Debug)]
pub struct PrepareContext<'a, M: DiscreteModel + ?Sized = dyn DiscreteModel> {
    /// The problem, its model holding this sample's runtime parameters.
    pub problem: &'a ControlProblem<M>,
    /// This sample's estimate `x̂(k)`.
    pub state: &'a [f64],
    /// This sample's output offset.
    pub offset: &'a [f64],
    /// The input just applied, `u(k)`.
    pub applied: &'a [f64],
    /// The plan the applied input came from (not yet shifted:
    /// [`RecedingPlan::shifted_into`] gives the next sample's start).
    pub plan: &'a RecedingPlan,
    /// The model's [`revision`](StepContext::revision) now.
    pub revision: u64,
}

impl<M: DiscreteModel + ?Sized> StepContext<'_, M> {
    /// The stopping rule of an iterative solver with this tolerance and iteration cap, and
    /// the sample's deadline.
    pub fn termination(&self, tolerance: f64, max_iterations: usize) -> Termination {
        Termination {
            tolerance,
            max_iterations,
            deadline: self.deadline,
        }
    }
}

/// How one sample's solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepOutcome {
    /// The status reported (the shell turns `solved` into `degraded_estimate` on a degraded
    /// estimate).
    pub status: ControlStatus,
    /// Iterations (generations, SQP or EPSAC iterations) used.
    pub iterations: usize,
    /// Whether the plan holds an iterate to apply; otherwise the shell applies the solver's
    /// [`Fallback`].
    pub usable: bool,
}

impl StepOutcome {
    /// A solve that left nothing to apply.
    pub fn failed(status: ControlStatus, iterations: usize) -> Self {
        Self {
            status,
            iterations,
            usable: false,
        }
    }
}

/// The safe input when a solve leaves nothing to apply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fallback {
    /// The previous plan shifted by one sample, its first input projected onto the `u` and
    /// `Δu` bounds (the gradient controllers, which plan every sample).
    ShiftedPlan,
    /// `u(k−1)` held, projected onto the bounds (the GA, which plans only the first move).
    Hold,
}

/// One sample's algorithm of a predictive controller: from the estimate and the plan shifted
/// by the shell, improve the plan in place. Numerical trouble is a status in the
/// [`StepOutcome`], never a panic or an error.
pub trait StepSolver<M: DiscreteModel + ?Sized = dyn DiscreteModel>: Send {
    /// Short name for reports (`epsac_ltv`, `nmpc_sqp`, `lmga`, …).
    fn name(&self) -> &str;
    /// The time budget of one sample (none: unbounded).
    fn time_budget(&self) -> Option<Duration>;
    /// What the shell applies when the solve leaves nothing to apply.
    fn fallback(&self) -> Fallback {
        Fallback::ShiftedPlan
    }
    /// Solves the sample's problem, starting from `plan` (the previous plan shifted, clipped
    /// to the input bounds) and writing the improved plan into it. A solver that plans only
    /// the first input writes `plan[..m]`.
    fn solve(&mut self, context: &StepContext<'_, M>, plan: &mut RecedingPlan) -> StepOutcome;
    /// Prepares the next sample's solve (real-time iteration: shift, simulate, linearise and
    /// condense before the measurement arrives); the default prepares nothing. Returns
    /// whether something was prepared. The next [`solve`](Self::solve) checks that the
    /// preparation still holds (the same shifted plan, the same model) and prepares again
    /// otherwise, so that calling this is never required; where the estimate is the
    /// prepared prediction bit for bit, the answer is the same with or without it.
    fn prepare(&mut self, _context: &PrepareContext<'_, M>) -> bool {
        false
    }
    /// Marks the sample as not solved (the estimate could not be used): the info of
    /// [`write_info`](Self::write_info) says so.
    fn skip(&mut self);
    /// Forgets what a failed solve should not pass to the next sample (warm starts).
    fn reset(&mut self) {}
    /// Appends the typed info of the last solve as named diagnostics (`diag.NAME` columns).
    fn write_info(&self, diagnostics: &mut Vec<(&'static str, f64)>);
}
