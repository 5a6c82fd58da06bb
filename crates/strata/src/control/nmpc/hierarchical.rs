//! NMPC on prioritised goals: the SQP of [`SqpSolver`] with hierarchical Gauss–Newton steps.
//!
//! Per iteration, from the rollout of the current plan:
//! 1. the exact output sensitivities `G` through the integrator (the LTV sensitivities, the
//!    forward form of the adjoint's Jacobians: the lexicographic QP needs `G` itself, not only
//!    a gradient);
//! 2. the goals' residuals linearised about the rollout and solved level by level by the
//!    [`LexicographicSolver`](crate::solve::LexicographicSolver), every higher level held at
//!    its optimum within `priority_tolerance` — the Gauss–Newton step of the hierarchy;
//! 3. a backtracking line search on the **lexicographic merit**: the vector of the plan's
//!    nonlinear costs, first what must hold (critical goals, hard output limits), then each
//!    level's `J`. A trial is accepted when the first entry that differs beyond
//!    [`cost_allowance`](crate::solve::PriorityTolerance::cost_allowance) is lower, or none
//!    differs; the step is halved otherwise.
//!
//! It stops when the largest scaled step is below the tolerance, when a full step changes no
//! level's cost by more than `tol²·(1 + J)`, at the iteration cap or at the time budget. The
//! higher levels' optima are fixed inside each Gauss–Newton step, not from a converged lower
//! problem: one solve of the hierarchy per iteration costs what one tracking QP per level
//! costs, and the line search keeps the nonlinear hierarchy from trading a higher level for a
//! lower one.

use super::SqpSolver;
use crate::control::ControlStatus;
use crate::control::levels::step_plan;
use crate::control::step_solver::{StepContext, StepOutcome};
use crate::predict::{RecedingPlan, SensitivityMethod, output_sensitivities, rollout};
use crate::solve::{LexicographicStatus, PriorityTolerance};

impl SqpSolver {
    /// One sample on prioritised goals (the problem has levels: checked by the caller).
    pub(super) fn solve_prioritised(
        &mut self,
        context: &StepContext<'_>,
        receding: &mut RecedingPlan,
    ) -> StepOutcome {
        let Some(levels) = self.levels.as_deref_mut() else {
            return Self::failed(ControlStatus::NumericalFailure, 0);
        };
        let d = self.dims;
        self.info = super::NmpcInfo::started();
        let problem = context.problem;
        let obs = context.observation;
        let model = problem.model.as_ref();
        let x0 = context.state;
        let offset = context.offset;
        let tolerance = levels.solver.tolerance();
        levels.begin_sample(problem, &self.move_plan, obs, &mut receding.plan);
        let termination =
            context.termination(self.settings.tolerance, self.settings.max_iterations);
        if !rollout(
            model,
            x0,
            &receding.plan,
            &mut self.states,
            &mut self.outputs,
        ) {
            return StepOutcome::failed(ControlStatus::NumericalFailure, 0);
        }
        levels.costs(
            d,
            &problem.bounds,
            &self.outputs,
            offset,
            &receding.plan,
            &mut self.costs,
        );
        let mut iterations = 0;
        for iteration in termination.iterations() {
            if termination.out_of_time(iteration) {
                return StepOutcome {
                    status: ControlStatus::OutOfTime,
                    iterations,
                    usable: true,
                };
            }
            iterations = iteration;
            if !output_sensitivities(
                model,
                &self.move_plan,
                SensitivityMethod::Ltv,
                &self.states,
                &receding.plan,
                &self.outputs,
                &[],
                &mut self.sensitivities,
                &mut self.g,
            ) {
                return Self::failed(ControlStatus::NumericalFailure, iteration);
            }
            let scales = self.tracking_qp.scales();
            levels.assemble(
                &self.move_plan,
                d,
                &problem.bounds,
                scales,
                &receding.plan,
                &self.outputs,
                offset,
                &self.g,
                obs.previous_input,
            );
            let solution = levels
                .solver
                .solve(&levels.problem, &mut self.qp, context.deadline);
            self.info.qp_rescue = self.info.qp_rescue.max(solution.qp_rescue as f64);
            self.info.qp_iterations += solution.qp_iterations as f64;
            self.info.qp_status = solution.qp_status;
            levels.outcomes.clear();
            levels.outcomes.extend_from_slice(&solution.levels);
            match solution.status {
                LexicographicStatus::Solved => {}
                LexicographicStatus::Infeasible => {
                    return Self::failed(ControlStatus::Infeasible, iteration);
                }
                LexicographicStatus::MaxTime => {
                    return StepOutcome {
                        status: ControlStatus::OutOfTime,
                        iterations: iteration,
                        usable: true,
                    };
                }
                LexicographicStatus::Failed(_) => {
                    return Self::failed(ControlStatus::NumericalFailure, iteration);
                }
            }
            self.direction.copy_from_slice(&solution.point);
            let x = &self.direction;
            let step_norm = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            self.info.largest_scaled_step = step_norm;
            let mut alpha = 1.0;
            let mut accepted = false;
            while alpha >= self.settings.min_step {
                for (s, v) in self.step.iter_mut().zip(x) {
                    *s = alpha * v;
                }
                self.trial.copy_from_slice(&receding.plan);
                step_plan(
                    &mut self.trial,
                    &self.move_plan,
                    &problem.bounds,
                    obs.previous_input,
                    &self.step,
                    scales,
                );
                if rollout(
                    model,
                    x0,
                    &self.trial,
                    &mut self.trial_states,
                    &mut self.trial_outputs,
                ) {
                    levels.costs(
                        d,
                        &problem.bounds,
                        &self.trial_outputs,
                        offset,
                        &self.trial,
                        &mut self.trial_costs,
                    );
                    if no_worse(&self.trial_costs, &self.costs, tolerance) {
                        accepted = true;
                        break;
                    }
                }
                alpha *= 0.5;
            }
            if !accepted {
                record_costs(&mut self.info, &self.costs);
                return StepOutcome {
                    status: if termination.converged(step_norm) {
                        ControlStatus::Solved
                    } else {
                        ControlStatus::NotConverged
                    },
                    iterations: iteration,
                    usable: true,
                };
            }
            let tol = termination.tolerance;
            let flat = alpha >= 1.0
                && self
                    .trial_costs
                    .iter()
                    .zip(&self.costs)
                    .all(|(a, b)| (a - b).abs() <= tol * tol * (1.0 + b.abs()));
            std::mem::swap(&mut receding.plan, &mut self.trial);
            std::mem::swap(&mut self.states, &mut self.trial_states);
            std::mem::swap(&mut self.outputs, &mut self.trial_outputs);
            std::mem::swap(&mut self.costs, &mut self.trial_costs);
            self.info.step_length = alpha;
            record_costs(&mut self.info, &self.costs);
            if termination.converged(alpha * step_norm) || flat {
                return StepOutcome {
                    status: ControlStatus::Solved,
                    iterations: iteration,
                    usable: true,
                };
            }
        }
        StepOutcome {
            status: ControlStatus::MaxIterations,
            iterations,
            usable: true,
        }
    }
}

/// The objective (the levels' costs summed) and the merit (with what must hold) of the
/// iterate with `costs`, into `info`.
fn record_costs(info: &mut super::NmpcInfo, costs: &[f64]) {
    let levels: f64 = costs[1..].iter().sum();
    info.objective = levels;
    info.merit = levels + costs[0];
}

/// Whether the plan with costs `trial` is lexicographically no worse than the one with
/// `current`: the first entry that differs beyond the tolerance's allowance decides, and no
/// such entry is no change.
fn no_worse(trial: &[f64], current: &[f64], tolerance: PriorityTolerance) -> bool {
    for (a, b) in trial.iter().zip(current) {
        let allowance = tolerance.cost_allowance(*b);
        if *a < *b - allowance {
            return true;
        }
        if *a > *b + allowance {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_higher_level_decides_before_a_lower_one() {
        let tolerance = PriorityTolerance::default();
        // Level 1 better, level 2 much worse: accepted.
        assert!(no_worse(&[0.0, 1.0, 9.0], &[0.0, 2.0, 0.0], tolerance));
        // Level 1 worse, level 2 much better: refused.
        assert!(!no_worse(&[0.0, 2.1, 0.0], &[0.0, 2.0, 9.0], tolerance));
        // What must hold decides first.
        assert!(!no_worse(&[1e-3, 0.0, 0.0], &[0.0, 5.0, 5.0], tolerance));
        // Level 1 equal within the allowance: level 2 decides.
        let b = 4.0;
        let within = b + 0.5 * tolerance.cost_allowance(b);
        assert!(no_worse(&[0.0, within, 1.0], &[0.0, b, 2.0], tolerance));
        assert!(!no_worse(&[0.0, within, 3.0], &[0.0, b, 2.0], tolerance));
        // Nothing differs: no change, accepted.
        assert!(no_worse(&[0.0, b, 2.0], &[0.0, b, 2.0], tolerance));
    }
}
