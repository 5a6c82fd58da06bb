//! A controller that holds a constant input.

use super::{ControlOutput, ControlStatus, Controller, Observation};
use crate::error::ControlError;

/// Applies the same input at every sample.
#[derive(Debug, Clone)]
pub struct HoldController {
    input: Vec<f64>,
}

impl HoldController {
    /// Holds `input`; every entry must be finite.
    pub fn new(input: Vec<f64>) -> Result<Self, ControlError> {
        if let Some(v) = input.iter().find(|v| !v.is_finite()) {
            return Err(ControlError::InvalidSetting {
                field: "input".into(),
                value: v.to_string(),
                accepted: "finite numbers".into(),
            });
        }
        Ok(Self { input })
    }
}

impl Controller for HoldController {
    fn name(&self) -> &str {
        "hold"
    }

    fn compute_into(
        &mut self,
        observation: &Observation<'_>,
        output: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        if self.input.len() != observation.previous_input.len() {
            return Err(ControlError::DimensionMismatch {
                what: "hold input".into(),
                expected: observation.previous_input.len(),
                found: self.input.len(),
            });
        }
        output.set(&self.input, ControlStatus::Open, 0, &[]);
        Ok(())
    }
}
