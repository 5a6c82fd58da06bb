//! An open-loop input schedule.

use super::{ControlOutput, ControlStatus, Controller, Observation};
use crate::error::ControlError;

/// Piecewise-constant open-loop inputs: from each listed time on, the listed input is applied.
#[derive(Debug, Clone)]
pub struct ScheduleController {
    /// `(time in s, input)`, sorted by time, the first at or before t = 0.
    points: Vec<(f64, Vec<f64>)>,
}

impl ScheduleController {
    /// Builds the schedule; times must be finite and strictly increasing, the first ≤ 0, inputs
    /// finite and all of one length.
    pub fn new(points: Vec<(f64, Vec<f64>)>) -> Result<Self, ControlError> {
        let invalid = |value: String, accepted: &str| ControlError::InvalidSetting {
            field: "schedule".into(),
            value,
            accepted: accepted.into(),
        };
        let Some(first) = points.first() else {
            return Err(invalid("[]".into(), "at least one (time, input) point"));
        };
        if first.0 > 0.0 {
            return Err(invalid(
                format!("first time {}", first.0),
                "a first point at t ≤ 0",
            ));
        }
        for w in points.windows(2) {
            if w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater) {
                return Err(invalid(
                    format!("times {} then {}", w[0].0, w[1].0),
                    "strictly increasing times",
                ));
            }
        }
        for (t, u) in &points {
            if !t.is_finite() || u.iter().any(|v| !v.is_finite()) {
                return Err(invalid(
                    format!("point at t = {t}"),
                    "finite times and inputs",
                ));
            }
            if u.len() != first.1.len() {
                return Err(ControlError::DimensionMismatch {
                    what: format!("schedule input at t = {t}"),
                    expected: first.1.len(),
                    found: u.len(),
                });
            }
        }
        Ok(Self { points })
    }
}

impl Controller for ScheduleController {
    fn name(&self) -> &str {
        "schedule"
    }

    fn compute_into(
        &mut self,
        observation: &Observation<'_>,
        output: &mut ControlOutput,
    ) -> Result<(), ControlError> {
        // Half a microsecond of slack so that a point at exactly k·Ts applies at sample k.
        let t = observation.time + 5e-7;
        let input = self
            .points
            .iter()
            .rev()
            .find(|(time, _)| *time <= t)
            .map_or(&self.points[0].1, |(_, u)| u);
        if input.len() != observation.previous_input.len() {
            return Err(ControlError::DimensionMismatch {
                what: "schedule input".into(),
                expected: observation.previous_input.len(),
                found: input.len(),
            });
        }
        output.set(input, ControlStatus::Open, 0, &[]);
        Ok(())
    }
}
