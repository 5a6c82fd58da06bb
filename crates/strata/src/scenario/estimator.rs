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
//! # kind = "ekf"                    # extended Kalman filter (SPEC B.6)
//! # measured = ["theta", "theta_K"] #   outputs it measures (default: all)
//! # augment = ["c_a0"]              #   parameters estimated as random walks
//! # process_noise = { c_A = 1e-6, c_B = 1e-6, theta = 1e-3, theta_K = 1e-3, c_a0 = 1e-3 }
//! # measurement_noise = { theta = 0.01, theta_K = 0.01 }
//! # initial_covariance = { … }      #   default: process_noise
//! ```
//! The EKF's covariances are the diagonals by name (every state, then every augmented
//! parameter; every measured output) or full matrices as arrays of rows in that order.

use nalgebra::DMatrix;
use serde::Deserialize;

use super::{ScenarioError, names};
use crate::error::ControlError;
use crate::estimate::{
    DisturbanceFilter, EkfSettings, Estimator, ExtendedKalmanFilter, OneStepCompensation,
    OutputDisturbance, OutputsAsStates, StateFeedback, StateSource,
};
use crate::model::DiscreteModel;

/// Every accepted estimator kind.
pub const ESTIMATOR_KINDS: &str =
    "ekf, one_step_compensation, output_disturbance, outputs_as_states, state_feedback";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EstimatorSection {
    kind: String,
    state: Option<String>,
    filter: Option<f64>,
    measured: Option<Vec<String>>,
    augment: Option<Vec<String>>,
    process_noise: Option<toml::Value>,
    measurement_noise: Option<toml::Value>,
    initial_covariance: Option<toml::Value>,
}

/// `[estimator] kind = "ekf"` before the model is known: names and covariance values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct EkfSpec {
    measured: Option<Vec<String>>,
    augment: Vec<String>,
    process_noise: toml::Value,
    measurement_noise: toml::Value,
    initial_covariance: Option<toml::Value>,
}

/// The parsed `[estimator]`, built once the controller's model is known.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum EstimatorSpec {
    OneStep(StateSource),
    OutputDisturbance(DisturbanceFilter),
    OutputsAsStates,
    StateFeedback,
    Ekf(EkfSpec),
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
        "kind (one of: ekf, one_step_compensation, output_disturbance, outputs_as_states, \
         state_feedback), state, filter, measured, augment, process_noise, measurement_noise, \
         initial_covariance (see docs/problem.md)",
    )?;
    let kind = section.kind.as_str();
    if kind != "ekf" {
        for (key, given) in [
            ("measured", section.measured.is_some()),
            ("augment", section.augment.is_some()),
            ("process_noise", section.process_noise.is_some()),
            ("measurement_noise", section.measurement_noise.is_some()),
            ("initial_covariance", section.initial_covariance.is_some()),
        ] {
            only(kind, key, given, "ekf")?;
        }
    }
    let spec = match kind {
        "ekf" => {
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
            let required = |value: Option<toml::Value>, key: &str| {
                value.ok_or_else(|| {
                    ScenarioError::invalid(
                        format!("estimator.{key}"),
                        "missing",
                        "a covariance: { name = variance } for the diagonal, or an array of rows",
                    )
                })
            };
            EstimatorSpec::Ekf(EkfSpec {
                measured: section.measured,
                augment: section.augment.unwrap_or_default(),
                process_noise: required(section.process_noise, "process_noise")?,
                measurement_noise: required(section.measurement_noise, "measurement_noise")?,
                initial_covariance: section.initial_covariance,
            })
        }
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
            Self::Ekf(spec) => {
                let settings = spec.settings(model)?;
                ExtendedKalmanFilter::new(model.clone_box(), settings, initial_state.to_vec())
                    .map(|e| Box::new(e) as Box<dyn Estimator>)
            }
        };
        built.map_err(|e| match (self, e) {
            // The filter's errors name their own field (estimator.measured, …).
            (
                Self::Ekf(_),
                ControlError::InvalidSetting {
                    field,
                    value,
                    accepted,
                },
            ) => ScenarioError::invalid(field, value, accepted),
            (_, e) => estimator_error(e, "estimator.kind"),
        })
    }
}

/// A covariance from `{ name = variance }` (the diagonal, every name given) or an array of
/// rows, over the signals `names`.
fn covariance(
    value: &toml::Value,
    names: &[String],
    field: &str,
) -> Result<DMatrix<f64>, ScenarioError> {
    let dim = names.len();
    let number = |v: &toml::Value, at: &str| -> Result<f64, ScenarioError> {
        let x = match v {
            toml::Value::Float(x) => *x,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(ScenarioError::invalid(
                    at,
                    format!("`{other}` is not a number"),
                    "a finite number",
                ));
            }
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(ScenarioError::invalid(
                at,
                format!("{x} is not finite"),
                "a finite number",
            ))
        }
    };
    match value {
        toml::Value::Table(table) => {
            let mut m = DMatrix::zeros(dim, dim);
            for (key, v) in table {
                let Some(i) = names.iter().position(|n| n == key) else {
                    return Err(ScenarioError::invalid(
                        format!("{field}.{key}"),
                        format!("`{key}` is not estimated or measured here"),
                        names.join(", "),
                    ));
                };
                m[(i, i)] = number(v, &format!("{field}.{key}"))?;
            }
            if let Some(missing) = names.iter().find(|n| !table.contains_key(n.as_str())) {
                return Err(ScenarioError::invalid(
                    format!("{field}.{missing}"),
                    "missing",
                    format!("a variance for every one of: {}", names.join(", ")),
                ));
            }
            Ok(m)
        }
        toml::Value::Array(rows) => {
            let shape = format!(
                "{dim} rows of {dim} numbers, in the order {}",
                names.join(", ")
            );
            if rows.len() != dim {
                return Err(ScenarioError::invalid(
                    field,
                    format!("{} rows", rows.len()),
                    shape,
                ));
            }
            let mut m = DMatrix::zeros(dim, dim);
            for (i, row) in rows.iter().enumerate() {
                let Some(row) = row.as_array().filter(|r| r.len() == dim) else {
                    return Err(ScenarioError::invalid(
                        format!("{field}[{i}]"),
                        format!("`{row}`"),
                        shape,
                    ));
                };
                for (j, v) in row.iter().enumerate() {
                    m[(i, j)] = number(v, &format!("{field}[{i}][{j}]"))?;
                }
            }
            Ok(m)
        }
        other => Err(ScenarioError::invalid(
            field,
            format!("`{other}`"),
            "{ name = variance } for the diagonal, or an array of rows",
        )),
    }
}

impl EkfSpec {
    /// The filter's settings for `model`: names resolved, covariances built.
    fn settings(&self, model: &dyn DiscreteModel) -> Result<EkfSettings, ScenarioError> {
        let info = model.info();
        let measured: Vec<usize> = match &self.measured {
            None => (0..info.output_dim()).collect(),
            Some(list) => list
                .iter()
                .map(|name| names::index(&info.outputs, name, "estimator.measured"))
                .collect::<Result<_, _>>()?,
        };
        let known = model.parameters();
        if let Some(unknown) = self
            .augment
            .iter()
            .find(|name| !known.iter().any(|q| &q.name == *name))
        {
            return Err(ScenarioError::invalid(
                "estimator.augment",
                format!("`{unknown}` is not a parameter of the model"),
                known
                    .iter()
                    .map(|q| q.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            ));
        }
        let mut estimated: Vec<String> = info.states.iter().map(|s| s.name.clone()).collect();
        estimated.extend(self.augment.iter().cloned());
        let measured_names: Vec<String> = measured
            .iter()
            .map(|&i| info.outputs[i].name.clone())
            .collect();
        let process_noise = covariance(&self.process_noise, &estimated, "estimator.process_noise")?;
        let measurement_noise = covariance(
            &self.measurement_noise,
            &measured_names,
            "estimator.measurement_noise",
        )?;
        let initial_covariance = match &self.initial_covariance {
            Some(value) => covariance(value, &estimated, "estimator.initial_covariance")?,
            None => process_noise.clone(),
        };
        Ok(EkfSettings {
            measured,
            augmented: self.augment.clone(),
            process_noise,
            measurement_noise,
            initial_covariance,
        })
    }
}
