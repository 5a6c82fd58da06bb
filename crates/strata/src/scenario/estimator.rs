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

use super::error::Problems;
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

/// The kinds of [`ESTIMATOR_KINDS`], one by one.
const KINDS: [&str; 5] = [
    "ekf",
    "one_step_compensation",
    "output_disturbance",
    "outputs_as_states",
    "state_feedback",
];

/// `[estimator]`: one variant per `kind`, each with its own keys (any other key refused).
#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum EstimatorKeys {
    OneStepCompensation {
        state: Option<String>,
    },
    OutputDisturbance {
        filter: Option<f64>,
    },
    OutputsAsStates {},
    StateFeedback {},
    Ekf {
        measured: Option<Vec<String>>,
        augment: Option<Vec<String>>,
        process_noise: Option<toml::Value>,
        measurement_noise: Option<toml::Value>,
        initial_covariance: Option<toml::Value>,
    },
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

/// `key = value` of `[estimator]` read alone for `kind`: the error when `kind` has no such
/// key or refuses the value.
fn key_alone(kind: &str, key: &str, value: &toml::Value) -> Result<(), toml::de::Error> {
    let mut table = toml::Table::new();
    table.insert("kind".into(), toml::Value::String(kind.into()));
    table.insert(key.into(), value.clone());
    table.try_into::<EstimatorKeys>().map(|_| ())
}

/// Whether `error` says the key is not one of the kind's.
fn is_unknown_key(error: &toml::de::Error) -> bool {
    error.to_string().contains("unknown field `")
}

/// The error of `key = value` under `kind`, if any: a key of another kind says which kinds
/// take it; a refused value says why.
fn key_error(kind: &str, key: &str, value: &toml::Value) -> Option<ScenarioError> {
    let error = key_alone(kind, key, value).err()?;
    let field = format!("estimator.{key}");
    if is_unknown_key(&error) {
        let takes: Vec<String> = KINDS
            .iter()
            .filter(|k| key_alone(k, key, value).map_or_else(|e| !is_unknown_key(&e), |_| true))
            .map(|k| format!("kind = \"{k}\""))
            .collect();
        let accepted = if takes.is_empty() {
            "the keys kind, state, filter, measured, augment, process_noise, measurement_noise, \
             initial_covariance (see docs/problem.md)"
                .to_string()
        } else {
            format!("{key} with {}", takes.join(" or "))
        };
        let problem = format!("has no effect with kind = \"{kind}\"");
        return Some(ScenarioError::invalid(field, problem, accepted));
    }
    let message = super::limits::plain(error.to_string().trim_end());
    let message = message
        .rsplit_once("\nin `")
        .map_or(message.as_str(), |(problem, _)| problem)
        .to_string();
    Some(ScenarioError::invalid(
        field,
        message,
        format!("a value of {key} for kind = \"{kind}\" (see docs/problem.md)"),
    ))
}

/// Parses `[estimator]`: the kind, then each key against it (every key's error reported).
pub(crate) fn parse(table: &toml::Table) -> Result<EstimatorSpec, ScenarioError> {
    let kind = match table.get("kind") {
        Some(toml::Value::String(kind)) => kind.as_str(),
        Some(other) => {
            return Err(ScenarioError::invalid(
                "estimator.kind",
                format!("{other} is not a string"),
                ESTIMATOR_KINDS,
            ));
        }
        None => {
            return Err(ScenarioError::invalid(
                "estimator.kind",
                "missing",
                ESTIMATOR_KINDS,
            ));
        }
    };
    if !KINDS.contains(&kind) {
        return Err(ScenarioError::invalid(
            "estimator.kind",
            format!("unknown estimator `{kind}`"),
            ESTIMATOR_KINDS,
        ));
    }
    let mut problems = Problems::default();
    for (key, value) in table.iter().filter(|(key, _)| *key != "kind") {
        if let Some(error) = key_error(kind, key, value) {
            problems.push(error);
        }
    }
    problems.into_result()?;
    let keys: EstimatorKeys = table.clone().try_into().map_err(|e: toml::de::Error| {
        ScenarioError::invalid(
            "estimator",
            super::limits::plain(e.to_string().trim_end()),
            ESTIMATOR_KINDS,
        )
    })?;
    let spec = match keys {
        EstimatorKeys::Ekf {
            measured,
            augment,
            process_noise,
            measurement_noise,
            initial_covariance,
        } => {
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
                measured,
                augment: augment.unwrap_or_default(),
                process_noise: required(process_noise, "process_noise")?,
                measurement_noise: required(measurement_noise, "measurement_noise")?,
                initial_covariance,
            })
        }
        EstimatorKeys::OneStepCompensation { state } => {
            EstimatorSpec::OneStep(match state.as_deref() {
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
        EstimatorKeys::OutputDisturbance { filter } => {
            let filter = match filter {
                None => DisturbanceFilter::Integrating,
                Some(c) if c.to_bits() == 0.0f64.to_bits() => DisturbanceFilter::Integrating,
                Some(c) => DisturbanceFilter::Filtered { c },
            };
            filter
                .validate()
                .map_err(|e| estimator_error(e, "estimator.filter"))?;
            EstimatorSpec::OutputDisturbance(filter)
        }
        EstimatorKeys::OutputsAsStates {} => EstimatorSpec::OutputsAsStates,
        EstimatorKeys::StateFeedback {} => EstimatorSpec::StateFeedback,
    };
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

#[cfg(test)]
mod tests {
    use super::*;

    fn errors(text: &str) -> Vec<(String, String)> {
        let table: toml::Table = toml::from_str(text).expect("toml");
        match parse(&table) {
            Ok(spec) => panic!("accepted: {spec:?}"),
            Err(e) => e
                .into_errors()
                .into_iter()
                .map(|e| match &e {
                    ScenarioError::Invalid { field, .. } => (field.clone(), e.to_string()),
                    other => panic!("{other:?}"),
                })
                .collect(),
        }
    }

    #[test]
    fn each_kind_takes_its_own_keys() {
        let table: toml::Table =
            toml::from_str("kind = \"output_disturbance\"\nfilter = 0.5").expect("toml");
        assert_eq!(
            parse(&table).expect("valid"),
            EstimatorSpec::OutputDisturbance(DisturbanceFilter::Filtered { c: 0.5 })
        );
        let found = errors("kind = \"ekf\"\nfilter = 0.5\nstate = \"outputs\"\nspeed = 1");
        let fields: Vec<&str> = found.iter().map(|(f, _)| f.as_str()).collect();
        assert_eq!(
            fields,
            ["estimator.filter", "estimator.speed", "estimator.state"]
        );
        assert!(
            found[0].1.contains("has no effect with kind = \"ekf\"")
                && found[0]
                    .1
                    .contains("filter with kind = \"output_disturbance\""),
            "{}",
            found[0].1
        );
        assert!(
            found[2]
                .1
                .contains("state with kind = \"one_step_compensation\""),
            "{}",
            found[2].1
        );
    }

    #[test]
    fn a_refused_value_is_reported_at_its_key() {
        let found = errors("kind = \"output_disturbance\"\nfilter = \"strong\"");
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].0, "estimator.filter", "{}", found[0].1);
        let found = errors("kind = \"state_feedback\"\nfilter = 0.5");
        assert_eq!(found[0].0, "estimator.filter");
    }
}
