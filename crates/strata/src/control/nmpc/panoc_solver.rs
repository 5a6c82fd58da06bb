//! PANOC (Optimization Engine) on the single-shooting NMPC problem, as a [`StepSolver`]: the
//! cross-check of the SQP (plain PANOC on the input box; with rate or output bounds, its
//! augmented Lagrangian).

use std::time::Duration;

use super::info::NmpcInfo;
use super::panoc::{PanocSettings, PanocWorkspace};
use super::settings::NmpcSettings;
use crate::control::ControlStatus;
use crate::control::step_solver::{StepContext, StepOutcome, StepSolver};
use crate::predict::{MovePlan, PredictionDims, RecedingPlan, TrackingTerms};
use crate::problem::{Bounds, OutputLimit, Tracking};

/// PANOC on the NMPC problem, from the plan the shell shifted.
#[derive(Debug, Clone)]
pub struct PanocSolver {
    tracking: Tracking,
    move_plan: MovePlan,
    settings: NmpcSettings,
    scales: Vec<f64>,
    workspace: PanocWorkspace,
    info: NmpcInfo,
}

impl PanocSolver {
    /// The solver of a problem with these parts; the input scales `s_l` are the QP's.
    pub(crate) fn new(
        tracking: Tracking,
        limits: &[OutputLimit],
        move_plan: MovePlan,
        settings: NmpcSettings,
        dims: PredictionDims,
        bounds: &Bounds,
        scales: Vec<f64>,
    ) -> Self {
        let workspace = PanocWorkspace::new(
            dims,
            PanocSettings {
                tolerance: settings.tolerance,
                constraint_tolerance: settings.panoc_constraint_tolerance,
                max_outer_iterations: settings.panoc_max_outer_iterations,
            },
            bounds,
            limits,
            &scales,
        );
        Self {
            tracking,
            move_plan,
            settings,
            scales,
            workspace,
            info: NmpcInfo::not_solved(),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &NmpcSettings {
        &self.settings
    }

    /// The info of the last sample.
    pub fn info(&self) -> &NmpcInfo {
        &self.info
    }
}

impl StepSolver for PanocSolver {
    fn name(&self) -> &str {
        "nmpc_panoc"
    }

    fn time_budget(&self) -> Option<Duration> {
        self.settings.tracking.max_duration
    }

    fn skip(&mut self) {
        self.info = NmpcInfo::not_solved();
    }

    fn write_info(&self, diagnostics: &mut Vec<(&'static str, f64)>) {
        self.info.write(diagnostics);
    }

    fn solve(&mut self, context: &StepContext<'_>, receding: &mut RecedingPlan) -> StepOutcome {
        let obs = context.observation;
        let terms = TrackingTerms {
            tracking: &self.tracking,
            reference: obs.reference,
            offset: context.offset,
            previous: obs.previous_input,
        };
        let termination =
            context.termination(self.settings.tolerance, self.settings.panoc_max_iterations);
        let r = self.workspace.solve(
            context.problem.model.as_ref(),
            &self.move_plan,
            &self.tracking,
            &terms,
            context.state,
            &self.scales,
            &mut receding.plan,
            &termination,
        );
        self.info = NmpcInfo {
            largest_scaled_step: r.residual,
            qp_iterations: 0.0,
            active_constraints: 0.0,
            objective: r.objective,
            merit: r.objective,
            ..NmpcInfo::not_solved()
        };
        StepOutcome {
            status: r.status,
            iterations: r.iterations,
            usable: r.status != ControlStatus::NumericalFailure
                && receding.plan.iter().all(|v| v.is_finite()),
        }
    }
}
