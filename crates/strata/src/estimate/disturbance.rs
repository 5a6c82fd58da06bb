//! The disturbance model of EPSAC (De Keyser): `y(t) = x(t) + n(t)`, with `x` the output of
//! the model run in parallel with the plant (independent-model form, driven by the applied
//! inputs only) and `n = C(q⁻¹)/D(q⁻¹)·e` the lumped disturbance and model error.

use crate::error::ControlError;
use crate::model::DiscreteModel;

/// The noise model `C/D` of the disturbance `n`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum DisturbanceFilter {
    /// `C/D = 1/(1 − q⁻¹)`: `n(t+k|t) = y(t) − x(t)` for every `k` (offset-free, as in DMC).
    #[default]
    Integrating,
    /// `C/D = (1 − c·q⁻¹)/(1 − q⁻¹)`, `0 ≤ c < 1`: `n(t+k|t) = n(t) − c·e(t)`, which is the
    /// first-order filter `n̂(t) = (1 − c)·n(t) + c·n̂(t−1)` of the measured disturbance;
    /// larger `c` is slower and more robust to noise.
    Filtered {
        /// Filter coefficient `c` of `C(q⁻¹) = 1 − c·q⁻¹`.
        c: f64,
    },
}

impl DisturbanceFilter {
    /// Checks `0 ≤ c < 1`.
    pub fn validate(&self) -> Result<(), ControlError> {
        if let Self::Filtered { c } = *self
            && !(c.is_finite() && (0.0..1.0).contains(&c))
        {
            return Err(ControlError::InvalidSetting {
                field: "disturbance_filter".into(),
                value: c.to_string(),
                accepted: "a filter coefficient c with 0 ≤ c < 1".into(),
            });
        }
        Ok(())
    }

    fn coefficient(&self) -> f64 {
        match *self {
            Self::Integrating => 0.0,
            Self::Filtered { c } => c,
        }
    }
}

/// The model state in parallel with the plant and the disturbance prediction `n(t+k|t)`
/// (the same for every `k ≥ 1` with either filter).
#[derive(Debug, Clone, PartialEq)]
pub struct ParallelModelDisturbance {
    filter: DisturbanceFilter,
    state: Vec<f64>,
    next: Vec<f64>,
    model_output: Vec<f64>,
    prediction: Vec<f64>,
    started: bool,
    estimated: bool,
}

impl ParallelModelDisturbance {
    /// A model in parallel of `state_dim` states and `output_dim` outputs, not started yet.
    pub fn new(filter: DisturbanceFilter, state_dim: usize, output_dim: usize) -> Self {
        Self {
            filter,
            state: vec![0.0; state_dim],
            next: vec![0.0; state_dim],
            model_output: vec![0.0; output_dim],
            prediction: vec![0.0; output_dim],
            started: false,
            estimated: false,
        }
    }

    /// Whether [`start`](Self::start) was called.
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Sets the model state `x(t)` (at the first sample).
    pub fn start(&mut self, state: &[f64]) {
        self.state.copy_from_slice(state);
        self.started = true;
    }

    /// Advances the model in parallel by one sample with the input applied to the plant.
    pub fn advance(&mut self, model: &dyn DiscreteModel, applied_input: &[f64]) {
        model.step(&self.state, applied_input, &mut self.next);
        std::mem::swap(&mut self.state, &mut self.next);
    }

    /// Updates `n̂` from the measurement `y(t)`; returns false (and keeps the previous `n̂`)
    /// when the measurement or the model output is not finite.
    pub fn update(&mut self, model: &dyn DiscreteModel, measured: &[f64]) -> bool {
        model.output(&self.state, &mut self.model_output);
        let finite = measured
            .iter()
            .chain(&self.model_output)
            .all(|v| v.is_finite());
        if !finite {
            return false;
        }
        let c = self.filter.coefficient();
        let first = !self.estimated;
        self.estimated = true;
        for ((n_hat, y), x) in self
            .prediction
            .iter_mut()
            .zip(measured)
            .zip(&self.model_output)
        {
            let n = y - x;
            *n_hat = if first { n } else { (1.0 - c) * n + c * *n_hat };
        }
        true
    }

    /// The model state `x(t)` in parallel.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// The disturbance prediction `n(t+k|t)`, one value per output.
    pub fn prediction(&self) -> &[f64] {
        &self.prediction
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plants::{PlantKind, PlantSpec};

    #[test]
    fn integrating_model_predicts_the_current_offset() {
        let model = PlantSpec::new(PlantKind::Robot)
            .build()
            .expect("robot builds");
        let mut d = ParallelModelDisturbance::new(DisturbanceFilter::Integrating, 4, 2);
        d.start(&[0.0, 0.5, 0.0, 0.0]);
        assert!(d.update(model.as_ref(), &[0.1, 0.6]));
        assert!((d.prediction()[0] - 0.1).abs() < 1e-15);
        assert!((d.prediction()[1] - 0.1).abs() < 1e-15);
        assert!(!d.update(model.as_ref(), &[f64::NAN, 0.6]));
        assert!((d.prediction()[0] - 0.1).abs() < 1e-15);
    }

    #[test]
    fn filtered_model_is_a_first_order_filter_of_the_offset() {
        let model = PlantSpec::new(PlantKind::Robot)
            .build()
            .expect("robot builds");
        let c = 0.5;
        let mut d = ParallelModelDisturbance::new(DisturbanceFilter::Filtered { c }, 4, 2);
        d.start(&[0.0, 0.5, 0.0, 0.0]);
        assert!(d.update(model.as_ref(), &[0.2, 0.5]));
        assert!((d.prediction()[0] - 0.2).abs() < 1e-15);
        assert!(d.update(model.as_ref(), &[0.4, 0.5]));
        assert!((d.prediction()[0] - 0.3).abs() < 1e-15);
        assert!(DisturbanceFilter::Filtered { c: 1.0 }.validate().is_err());
    }
}
