//! `[estimator]`: what the controller predicts from (see [`crate::estimate`]).
//!
//! ```toml
//! [estimator]
//! kind = "one_step_compensation"   # default of lmga / psmga: e(k) = y(k) − ŷ(k|k−1)
//! # state = "outputs"              #   x̂ from the measured outputs, or "plant_state"
//! # kind = "output_disturbance"    # default of epsac: the model in parallel, n = y − x
//! # filter = 0.0                   #   c of C = 1 − c·q⁻¹ (0: integrating)
//! # kind = "outputs_as_states"     # x̂ = y, no offset
//! # kind = "state_feedback"        # x̂ = the plant's true state, no offset
//! ```

use serde::Deserialize;

use super::ScenarioError;
use crate::error::ControlError;
use crate::estimate::{
    DisturbanceFilter, Estimator, OneStepCompensation, OutputDisturbance, OutputsAsStates,
    StateFeedback, StateSource,
};
use crate::model::DiscreteModel;

/// Every accepted estimator kind.
pub const ESTIMATOR_KINDS: &str =
    "one_step_compensation, output_disturbance, outputs_as_states, state_feedback";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EstimatorSection {
    kind: String,
    state: Option<String>,
    filter: Option<f64>,
}

/// The parsed `[estimator]`, built once the controller's model is known.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum EstimatorSpec {
    OneStep(StateSource),
    OutputDisturbance(DisturbanceFilter),
    OutputsAsStates,
    StateFeedback,
}

fn only(kind: &str, key: &str, given: bool, applies: &str) -> Result<(), ScenarioError> {
    if given {
        Err(ScenarioError::invalid(
            format!("estimator.{key}"),
            format!("has no effect with kind = \"{kind}\""),
            format!("{key} with kind = \"{applies}\""),
        ))
    } else {
        Ok(())
    }
}

/// Parses `[estimator]`.
pub(crate) fn parse(table: &toml::Table) -> Result<EstimatorSpec, ScenarioError> {
    let section: EstimatorSection = super::controllers::parse_table(
        table,
        "estimator",
        "kind (one of: one_step_compensation, output_disturbance, outputs_as_states, \
         state_feedback), state, filter (see docs/problem.md)",
    )?;
    let kind = section.kind.as_str();
    let spec = match kind {
        "one_step_compensation" => {
            only(
                kind,
                "filter",
                section.filter.is_some(),
                "output_disturbance",
            )?;
            EstimatorSpec::OneStep(match section.state.as_deref() {
                None | Some("outputs") => StateSource::Outputs,
                Some("plant_state") => StateSource::PlantState,
                Some(other) => {
                    return Err(ScenarioError::invalid(
                        "estimator.state",
                        format!("`{other}` is not accepted"),
                        "outputs, plant_state",
                    ));
                }
            })
        }
        "output_disturbance" => {
            only(
                kind,
                "state",
                section.state.is_some(),
                "one_step_compensation",
            )?;
            EstimatorSpec::OutputDisturbance(match section.filter {
                None => DisturbanceFilter::Integrating,
                Some(c) if c.to_bits() == 0.0f64.to_bits() => DisturbanceFilter::Integrating,
                Some(c) => DisturbanceFilter::Filtered { c },
            })
        }
        "outputs_as_states" | "state_feedback" => {
            only(
                kind,
                "state",
                section.state.is_some(),
                "one_step_compensation",
            )?;
            only(
                kind,
                "filter",
                section.filter.is_some(),
                "output_disturbance",
            )?;
            if kind == "state_feedback" {
                EstimatorSpec::StateFeedback
            } else {
                EstimatorSpec::OutputsAsStates
            }
        }
        other => {
            return Err(ScenarioError::invalid(
                "estimator.kind",
                format!("unknown estimator `{other}`"),
                ESTIMATOR_KINDS,
            ));
        }
    };
    if let EstimatorSpec::OutputDisturbance(filter) = &spec {
        filter
            .validate()
            .map_err(|e| estimator_error(e, "estimator.filter"))?;
    }
    Ok(spec)
}

fn estimator_error(error: ControlError, field: &str) -> ScenarioError {
    match error {
        ControlError::InvalidSetting {
            value, accepted, ..
        } => ScenarioError::invalid(field, format!("{value} is not accepted"), accepted),
        other => ScenarioError::invalid(field, other.to_string(), ESTIMATOR_KINDS),
    }
}

impl EstimatorSpec {
    /// The estimator on (a copy of) the controller's model, the model in parallel started at
    /// `initial_state`.
    pub fn build(
        &self,
        model: &dyn DiscreteModel,
        initial_state: &[f64],
    ) -> Result<Box<dyn Estimator>, ScenarioError> {
        let info = model.info();
        let built: Result<Box<dyn Estimator>, ControlError> = match self {
            Self::OneStep(source) => OneStepCompensation::new(model.clone_box(), *source)
                .map(|e| Box::new(e) as Box<dyn Estimator>),
            Self::OutputDisturbance(filter) => {
                OutputDisturbance::new(model.clone_box(), *filter, initial_state.to_vec())
                    .map(|e| Box::new(e) as Box<dyn Estimator>)
            }
            Self::OutputsAsStates => {
                OutputsAsStates::new(info).map(|e| Box::new(e) as Box<dyn Estimator>)
            }
            Self::StateFeedback => Ok(Box::new(StateFeedback::new(info))),
        };
        built.map_err(|e| estimator_error(e, "estimator.kind"))
    }
}
