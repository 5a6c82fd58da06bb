//! The predictive-controller shell: one implementation of everything a predictive
//! controller does around its algorithm, for every [`StepSolver`].
//!
//! Per sample: check the observation; update the estimate; write the sample's runtime
//! parameters (measured disturbances, parameters the estimator estimates) into the
//! prediction model; shift the receding plan; run the step solver under the sample's time
//! budget; apply the plan's first input or the solver's [`Fallback`]; map a degraded estimate
//! onto the status; write the diagnostics (the solver's info, then `estimate_status`, then
//! the estimator's). A non-finite measurement holds `u(k−1)` (projected onto the bounds) with
//! status `numerical_failure`; a non-finite model gives the fallback with that status.

use std::time::Instant;

use super::controller::check_observation;
use super::step_solver::{Fallback, PrepareContext, StepContext, StepOutcome, StepSolver};
use super::{ControlOutput, ControlStatus, Controller};
use crate::error::ControlError;
use crate::estimate::{EstimateStatus, Estimator, MeasuredDisturbances};
use crate::model::DiscreteModel;
use crate::observation::Observation;
use crate::predict::{MovePlan, RecedingPlan};
use crate::problem::ControlProblem;

/// A predictive controller: a [`ControlProblem`], the [`Estimator`] beside it, the receding
/// plan, and the [`StepSolver`] that solves each sample's problem.
///
/// [`EpsacController`](super::EpsacController), [`NmpcController`](super::NmpcController)
/// and [`LmgaController`](super::LmgaController) are this shell around their solvers.
pub struct PredictiveController<S, M: DiscreteModel + ?Sized = dyn DiscreteModel> {
    /// The problem; its model is the controller's prediction model, into which the shell
    /// writes the runtime parameters of each sample.
    problem: ControlProblem<M>,
    move_plan: MovePlan,
    solver: S,
    estimator: Box<dyn Estimator>,
    /// The measured disturbances and estimated parameters already written into the model.
    runtime: MeasuredDisturbances,
    /// Counts the samples at which the runtime parameters changed the model.
    revision: u64,
    receding: RecedingPlan,
}

impl<S: Clone> Clone for PredictiveController<S>
where
    ControlProblem: Clone,
{
    fn clone(&self) -> Self {
        Self {
            problem: self.problem.clone(),
            move_plan: self.move_plan.clone(),
            solver: self.solver.clone(),
            estimator: self.estimator.clone(),
            runtime: self.runtime.clone(),
            revision: self.revision,
            receding: self.receding.clone(),
        }
    }
}

impl<S: StepSolver<M>, M: DiscreteModel + ?Sized> std::fmt::Debug for PredictiveController<S, M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PredictiveController")
            .field("solver", &self.solver.name())
            .field("estimator", &self.estimator.name())
            .finish_non_exhaustive()
    }
}

impl<S: StepSolver<M>, M: DiscreteModel + ?Sized> PredictiveController<S, M> {
    /// The shell around `solver` for `problem`, with `estimator`.
    pub fn from_parts(
        problem: ControlProblem<M>,
        solver: S,
        estimator: Box<dyn Estimator>,
    ) -> Self {
        let move_plan = MovePlan::new(
            &problem.parametrization,
            &problem.horizon,
            problem.model.info().input_dim(),
        );
        let receding =
            RecedingPlan::new(problem.horizon.prediction, problem.model.info().input_dim());
        Self {
            problem,
            move_plan,
            solver,
            estimator,
            runtime: MeasuredDisturbances::default(),
            revision: 0,
            receding,
        }
    }

    /// Replaces the estimator.
    pub fn with_estimator(mut self, estimator: Box<dyn Estimator>) -> Self {
        self.estimator = estimator;
        self
    }

    /// The problem (its model holds the runtime parameters of the last sample).
    pub fn problem(&self) -> &ControlProblem<M> {
        &self.problem
    }

    /// The step solver.
    pub fn solver(&self) -> &S {
        &self.solver
    }

    /// The estimator.
    pub fn estimator(&self) -> &dyn Estimator {
        self.estimator.as_ref()
    }

    /// The current plan (`m` values per sample, `N2` samples).
    pub fn plan(&self) -> &[f64] {
        &self.receding.plan
    }

    pub(crate) fn solver_mut(&mut self) -> &mut S {
        &mut self.solver
    }

    pub(crate) fn estimator_mut(&mut self) -> &mut Box<dyn Estimator> {
        &mut self.estimator
    }

    pub(crate) fn problem_and_solver_mut(&mut self) -> (&ControlProblem<M>, &mut S) {
        (&self.problem, &mut self.solver)
    }

    /// Checks the observation, updates the estimate and writes the runtime parameters into
    /// the model: the start of every sample.
    pub(crate) fn observe(
        &mut self,
        observation: &Observation<'_>,
    ) -> Result<EstimateStatus, ControlError> {
        let info = self.problem.model.info();
        check_observation(observation, info.output_dim(), info.input_dim())?;
        let estimate = self.estimator.estimate(observation)?;
        if self.runtime.apply_with_estimate(
            &mut *self.problem.model,
            observation.measured_disturbances,
            self.estimator.as_ref(),
        ) {
            self.revision += 1;
        }
        Ok(estimate)
    }

    /// The context of the solver at this sample.
    pub(crate) fn context<'a>(
        problem: &'a ControlProblem<M>,
        estimator: &'a dyn Estimator,
        observation: &'a Observation<'a>,
        deadline: Option<Instant>,
        revision: u64,
    ) -> StepContext<'a, M> {
        StepContext {
            problem,
            state: estimator.state(),
            offset: estimator.output_offset(),
            observation,
            deadline,
            revision,
        }
    }

    /// The count of runtime-parameter changes of the model (see [`StepContext::revision`]).
    pub(crate) fn revision(&self) -> u64 {
        self.revision
    }

    /// Prepares the next sample (see [`Controller::prepare`]): the solver's preparation from
    /// the estimate, the applied input and the plan it came from.
    pub fn prepare_next(&mut self) -> bool {
        if !self.receding.is_started() {
            return false;
        }
        let context = PrepareContext {
            problem: &self.problem,
            state: self.estimator.state(),
            offset: self.estimator.output_offset(),
            applied: &self.receding.input,
            plan: &self.receding,
            revision: self.revision,
        };
        self.solver.prepare(&context)
    }

    /// Runs the solver on the estimate of [`observe`](Self::observe); the plan is shifted
    /// here. Returns the outcome and whether the measurement was non-finite.
    fn run(
        &mut self,
        observation: &Observation<'_>,
        estimate: EstimateStatus,
        started: Instant,
    ) -> StepOutcome {
        let bounds = &self.problem.bounds;
        let previous = observation.previous_input;
        self.receding.shift(&self.move_plan, bounds, previous);
        if estimate == EstimateStatus::NonFiniteMeasurement {
            self.solver.skip();
            self.receding.apply_held(bounds, previous);
            return StepOutcome::failed(ControlStatus::NumericalFailure, 0);
        }
        let outcome = if estimate == EstimateStatus::NonFiniteModel {
            self.solver.skip();
            StepOutcome::failed(ControlStatus::NumericalFailure, 0)
        } else {
            let deadline = self.solver.time_budget().map(|d| started + d);
            let context = Self::context(
                &self.problem,
                self.estimator.as_ref(),
                observation,
                deadline,
                self.revision,
            );
            self.solver.solve(&context, &mut self.receding)
        };
        if outcome.usable {
            self.receding.apply_first();
        } else {
            self.solver.reset();
            match self.solver.fallback() {
                Fallback::ShiftedPlan => self.receding.apply_fallback(bounds, previous),
                Fallback::Hold => self.receding.apply_held(bounds, previous),
            }
        }
        outcome
    }
}

impl<S: StepSolver<M>, M: DiscreteModel + ?Sized> Controller for PredictiveController<S, M> {
    fn name(&self) -> &str {
        self.solver.name()
    }

    fn prepare(&mut self) -> Result<bool, ControlError> {
        Ok(self.prepare_next())
    }

    fn compute_into(
        &mut self,
        observation: &Observation<'_>,
        output: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        let started = Instant::now();
        let estimate = self.observe(observation)?;
        let outcome = self.run(observation, estimate, started);
        let status = match outcome.status {
            ControlStatus::Solved if estimate.is_degraded() => ControlStatus::DegradedEstimate,
            other => other,
        };
        output.set(&self.receding.input, status, outcome.iterations, &[]);
        self.solver.write_info(&mut output.diagnostics);
        if estimate == EstimateStatus::NonFiniteMeasurement {
            output.diagnostics.push(("non_finite_measurement", 1.0));
        }
        output
            .diagnostics
            .push(("estimate_status", estimate.code()));
        output
            .diagnostics
            .extend_from_slice(self.estimator.diagnostics());
        Ok(())
    }
}
