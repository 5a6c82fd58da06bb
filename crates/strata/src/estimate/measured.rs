//! Measured disturbances written into a model's parameters.

use super::Estimator;
use crate::model::DiscreteModel;

/// The measured disturbances (for example the CSTR's feed temperature `theta0`) already
/// written into a model: a parameter is set when its measured value changes. Names the model
/// does not have are ignored (another model of the loop may have them). A name seen for the
/// first time is stored (one allocation per name over a run).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeasuredDisturbances {
    applied: Vec<(String, f64)>,
}

impl MeasuredDisturbances {
    /// Writes the values of `measured` that changed into `model`; returns whether any did.
    pub fn apply<M: DiscreteModel + ?Sized>(
        &mut self,
        model: &mut M,
        measured: &[(String, f64)],
    ) -> bool {
        let mut changed = false;
        for (name, value) in measured {
            match self.applied.iter_mut().find(|(n, _)| n == name) {
                Some(entry) if entry.1.to_bits() == value.to_bits() => {}
                Some(entry) => {
                    entry.1 = *value;
                    changed |= model.set_parameter(name, *value).is_ok();
                }
                None => {
                    self.applied.push((name.clone(), *value));
                    changed |= model.set_parameter(name, *value).is_ok();
                }
            }
        }
        changed
    }

    /// Writes this sample's measured disturbances and the parameters `estimator` estimates
    /// alongside the state (the EKF's augmented states) into `model`, the controller's
    /// prediction model; returns whether the model changed.
    pub fn apply_with_estimate<M: DiscreteModel + ?Sized>(
        &mut self,
        model: &mut M,
        measured: &[(String, f64)],
        estimator: &dyn Estimator,
    ) -> bool {
        let measured = self.apply(model, measured);
        let estimated = self.apply(model, estimator.estimated_parameters());
        measured || estimated
    }
}
