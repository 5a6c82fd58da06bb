//! What a controller builder gets from the scenario, and what it returns.

use crate::control::Controller;
use crate::estimate::Estimator;
use crate::figure::Annotation;
use crate::model::DiscreteModel;
use crate::problem::{Bounds, ControlProblem};

/// The parts of a scenario a controller is built from.
#[derive(Debug, Clone, Copy)]
pub struct BuildContext<'a> {
    /// Scenario file name, for messages.
    pub file: &'a str,
    /// The controller's prediction model (clone it with `clone_box`).
    pub model: &'a dyn DiscreteModel,
    /// The problem's bounds.
    pub bounds: &'a Bounds,
    /// The control problem of `[problem]` and `[bounds]`, when the file has a `[problem]`.
    pub problem: Option<&'a ControlProblem>,
    /// The estimator of `[estimator]`, when the file has one (clone it with `clone_box`);
    /// otherwise each controller kind uses its default.
    pub estimator: Option<&'a dyn Estimator>,
    /// `x(0)` as the scenario states it (the start of a model run in parallel).
    pub initial_state: &'a [f64],
    /// `u(−1)`.
    pub initial_input: &'a [f64],
    /// References at t = 0 (NaN: none).
    pub initial_reference: &'a [f64],
}

/// A built controller and the lines it wants drawn on the plots (goal bands, setpoints).
pub struct BuiltController {
    /// The controller.
    pub controller: Box<dyn Controller>,
    /// Annotations for the figure of a run.
    pub annotations: Vec<Annotation>,
}

impl std::fmt::Debug for BuiltController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BuiltController")
            .field("controller", &self.controller.name())
            .field("annotations", &self.annotations)
            .finish()
    }
}
