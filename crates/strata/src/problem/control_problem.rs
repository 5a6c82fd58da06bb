//! One description of a control problem for every controller (acados' `AcadosOcp`): the
//! model, the horizons, the input parametrisation, the bounds and their softness, and the
//! objective. Each controller's settings hold only its algorithm's knobs.

use super::{Bounds, Horizon, Objective, OutputLimit};
use crate::error::ControlError;
use crate::model::DiscreteModel;
use crate::parametrize::Parametrization;

/// A predictive-control problem: minimise the [`Objective`] over the planned inputs of the
/// [`Parametrization`] on the prediction `model`, subject to the bounds on `u`, `Δu` and `y`
/// (each output bound [`OutputLimit::Hard`] or soft).
///
/// Generic over the model so that a concrete model is called without dynamic dispatch in a
/// controller's inner loop; `ControlProblem` (= `ControlProblem<dyn DiscreteModel>`) takes any
/// boxed model.
#[derive(Debug)]
pub struct ControlProblem<M: DiscreteModel + ?Sized = dyn DiscreteModel> {
    /// The controller's prediction model (may differ from the simulated plant).
    pub model: Box<M>,
    /// `N1`, `N2`, `Nu`.
    pub horizon: Horizon,
    /// How the decisions become the planned inputs.
    pub parametrization: Parametrization,
    /// Bounds on `u`, `Δu`, `y`.
    pub bounds: Bounds,
    /// Hard or soft, per output (empty: every output bound soft with the default weights).
    pub output_limits: Vec<OutputLimit>,
    /// What the controller optimises.
    pub objective: Objective,
}

impl Clone for ControlProblem {
    fn clone(&self) -> Self {
        Self {
            model: self.model.clone(),
            horizon: self.horizon,
            parametrization: self.parametrization.clone(),
            bounds: self.bounds.clone(),
            output_limits: self.output_limits.clone(),
            objective: self.objective.clone(),
        }
    }
}

impl<M: DiscreteModel + ?Sized> ControlProblem<M> {
    /// A problem on `model` with `objective`, unbounded, the default horizon (`N1 = 1`,
    /// `N2 = 10`, `Nu = 1`) and the plain control horizon; set the other fields directly.
    pub fn new(model: Box<M>, objective: Objective) -> Self {
        let bounds = Bounds::unbounded(model.info());
        Self {
            model,
            horizon: Horizon::default(),
            parametrization: Parametrization::default(),
            bounds,
            output_limits: Vec::new(),
            objective,
        }
    }

    /// The hard/soft setting of output `i`.
    pub fn output_limit(&self, i: usize) -> OutputLimit {
        self.output_limits.get(i).copied().unwrap_or_default()
    }

    /// Whether any output has a hard bound that is not infinite on both sides.
    pub fn has_hard_output_bounds(&self) -> bool {
        self.bounds
            .output
            .iter()
            .enumerate()
            .any(|(i, b)| !b.is_unbounded() && self.output_limit(i).is_hard())
    }

    /// Checks every part against the model, once; errors name the field.
    pub fn validate(&self) -> Result<(), ControlError> {
        let info = self.model.info();
        self.horizon.validate()?;
        self.parametrization.validate(
            info.input_dim(),
            self.horizon.control,
            self.horizon.prediction,
        )?;
        self.bounds.validate(info)?;
        if !self.output_limits.is_empty() && self.output_limits.len() != info.output_dim() {
            return Err(ControlError::DimensionMismatch {
                what: "output_limits".into(),
                expected: info.output_dim(),
                found: self.output_limits.len(),
            });
        }
        for (limit, output) in self.output_limits.iter().zip(&info.outputs) {
            limit.validate(&format!("bounds.output.{}", output.name))?;
        }
        match &self.objective {
            Objective::Tracking(tracking) => tracking.validate(info),
            Objective::Prioritised(priorities) => {
                priorities.resolve(info, &self.bounds).map(|_| ())
            }
        }
    }
}
