//! The horizons of a predictive-control problem (SPEC B.1 notation).

use crate::error::ControlError;

/// `N1`, `N2` and `Nu` of the problem: the cost looks at the predicted samples `t+N1 … t+N2`,
/// and the input plan has `Nu` free moves per input (held afterwards). One definition for every
/// controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Horizon {
    /// First predicted sample in the cost, `N1 ≥ 1` (`y(t)` cannot be changed by `u(t)`).
    pub first_sample: usize,
    /// Prediction horizon `N2 ≥ N1`, in samples (the chapter's `p`).
    pub prediction: usize,
    /// Control horizon `Nu`, `1 ≤ Nu ≤ N2`: free moves per input. Unused by the stair-like
    /// parametrisation, which has one decision per input whatever `Nu` is.
    pub control: usize,
}

impl Default for Horizon {
    /// `N1 = 1`, `N2 = 10`, `Nu = 1`.
    fn default() -> Self {
        Self {
            first_sample: 1,
            prediction: 10,
            control: 1,
        }
    }
}

impl Horizon {
    /// `N1 = 1`, `N2 = prediction`, `Nu = control`.
    pub fn new(prediction: usize, control: usize) -> Self {
        Self {
            first_sample: 1,
            prediction,
            control,
        }
    }

    /// Checks `1 ≤ N1 ≤ N2` and `1 ≤ Nu ≤ N2`.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.first_sample < 1 {
            return Err(ControlError::invalid(
                "first_sample",
                self.first_sample,
                "an integer N1 ≥ 1 (y(t) cannot be changed by u(t))",
            ));
        }
        if self.prediction < self.first_sample {
            return Err(ControlError::invalid(
                "prediction_horizon",
                self.prediction,
                format!("an integer N2 ≥ N1 = {}", self.first_sample),
            ));
        }
        if self.control < 1 || self.control > self.prediction {
            return Err(ControlError::invalid(
                "control_horizon",
                self.control,
                format!("an integer Nu with 1 ≤ Nu ≤ N2 = {}", self.prediction),
            ));
        }
        Ok(())
    }

    /// Number of predicted samples in the cost, `N2 − N1 + 1`.
    pub fn cost_samples(&self) -> usize {
        self.prediction + 1 - self.first_sample
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_horizons_name_the_field() {
        assert!(Horizon::default().validate().is_ok());
        let cases = [
            (
                Horizon {
                    first_sample: 0,
                    ..Horizon::default()
                },
                "first_sample",
            ),
            (
                Horizon {
                    control: 11,
                    ..Horizon::default()
                },
                "control_horizon",
            ),
            (
                Horizon {
                    control: 0,
                    ..Horizon::default()
                },
                "control_horizon",
            ),
            (
                Horizon {
                    first_sample: 5,
                    prediction: 4,
                    control: 1,
                },
                "prediction_horizon",
            ),
        ];
        for (horizon, name) in cases {
            match horizon.validate() {
                Err(ControlError::InvalidSetting { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: expected an invalid-setting error, got {other:?}"),
            }
        }
    }
}
