//! `[bounds]`: intervals on inputs, moves and outputs; output bounds hard or soft.
//!
//! ```toml
//! [bounds.output]
//! y1 = [0.0, 100.0]                                    # soft, default weights (1e6, 1e3)
//! y2 = { range = [0.0, 100.0], soft = false }          # hard
//! y3 = { range = [0.0, 1.0], soft = true, weight = 1e4, linear_weight = 0.0 }
//! ```

use std::collections::BTreeMap;

use super::pair::Pair;
use super::{ScenarioError, names};
use crate::model::Signal;
use crate::problem::{DEFAULT_SOFT_LINEAR, DEFAULT_SOFT_QUADRATIC, Interval, OutputLimit};

const ACCEPTED_OUTPUT: &str = "[low, high], or { range = [low, high], soft = true | false, \
                               weight = ρ > 0, linear_weight = ρ₁ ≥ 0 } (weights with soft only)";

/// One interval per signal from `{ NAME = [low, high] }`.
pub(crate) fn intervals(
    signals: &[Signal],
    table: &BTreeMap<String, Pair>,
    field: &str,
) -> Result<Vec<Interval>, ScenarioError> {
    let mut out = vec![Interval::UNBOUNDED; signals.len()];
    for (name, Pair([low, high])) in table {
        let i = names::index(signals, name, field)?;
        out[i] = interval(*low, *high, &format!("{field}.{name}"))?;
    }
    Ok(out)
}

fn interval(low: f64, high: f64, field: &str) -> Result<Interval, ScenarioError> {
    Interval::new(low, high).map_err(|message| {
        // The interval's own "problem; accepted: …" without its accepted part, which the
        // message below states for every case.
        let problem = message
            .split_once("; accepted: ")
            .map_or(message.as_str(), |(p, _)| p);
        ScenarioError::invalid(
            field,
            problem,
            "[low, high] with low ≤ high, low < inf and high > -inf (otherwise ±inf allowed)",
        )
    })
}

fn number(value: &toml::Value, field: &str) -> Result<f64, ScenarioError> {
    match value {
        toml::Value::Float(v) => Ok(*v),
        toml::Value::Integer(v) => Ok(*v as f64),
        other => Err(ScenarioError::invalid(
            field,
            format!("{other} is not a number"),
            "a number",
        )),
    }
}

fn pair(value: &toml::Value, field: &str) -> Result<Interval, ScenarioError> {
    match value {
        toml::Value::Array(items) if items.len() == 2 => {
            interval(number(&items[0], field)?, number(&items[1], field)?, field)
        }
        other => Err(ScenarioError::invalid(
            field,
            format!("{other} is not a [low, high] pair"),
            ACCEPTED_OUTPUT,
        )),
    }
}

/// Output intervals and their hard/soft settings from `[bounds.output]`.
pub(crate) fn output_bounds(
    outputs: &[Signal],
    table: &BTreeMap<String, toml::Value>,
) -> Result<(Vec<Interval>, Vec<OutputLimit>), ScenarioError> {
    let mut bounds = vec![Interval::UNBOUNDED; outputs.len()];
    let mut limits = vec![OutputLimit::default(); outputs.len()];
    for (name, value) in table {
        let i = names::index(outputs, name, "bounds.output")?;
        let field = format!("bounds.output.{name}");
        match value {
            toml::Value::Table(t) => {
                for key in t.keys() {
                    if !["range", "soft", "weight", "linear_weight"].contains(&key.as_str()) {
                        return Err(ScenarioError::invalid(
                            format!("{field}.{key}"),
                            "unknown key",
                            "range, soft, weight, linear_weight",
                        ));
                    }
                }
                let Some(range) = t.get("range") else {
                    return Err(ScenarioError::invalid(
                        format!("{field}.range"),
                        "missing",
                        ACCEPTED_OUTPUT,
                    ));
                };
                bounds[i] = pair(range, &format!("{field}.range"))?;
                let soft = match t.get("soft") {
                    None => true,
                    Some(toml::Value::Boolean(b)) => *b,
                    Some(other) => {
                        return Err(ScenarioError::invalid(
                            format!("{field}.soft"),
                            format!("{other} is not true or false"),
                            "true (slack in the cost) or false (hard)",
                        ));
                    }
                };
                let weight = t
                    .get("weight")
                    .map(|v| number(v, &format!("{field}.weight")))
                    .transpose()?;
                let linear = t
                    .get("linear_weight")
                    .map(|v| number(v, &format!("{field}.linear_weight")))
                    .transpose()?;
                limits[i] = if soft {
                    let limit = OutputLimit::Soft {
                        quadratic: weight.unwrap_or(DEFAULT_SOFT_QUADRATIC),
                        linear: linear.unwrap_or(DEFAULT_SOFT_LINEAR),
                    };
                    limit.validate(&field).map_err(|e| match e {
                        crate::error::ControlError::InvalidSetting {
                            field,
                            value,
                            accepted,
                        } => ScenarioError::invalid(
                            field,
                            format!("{value} is not accepted"),
                            accepted,
                        ),
                        other => ScenarioError::invalid(&field, other.to_string(), ACCEPTED_OUTPUT),
                    })?;
                    limit
                } else {
                    if weight.is_some() || linear.is_some() {
                        return Err(ScenarioError::invalid(
                            format!("{field}.weight"),
                            "a hard bound has no slack weight",
                            "weight and linear_weight with soft = true",
                        ));
                    }
                    OutputLimit::Hard
                };
            }
            other => bounds[i] = pair(other, &field)?,
        }
    }
    Ok((bounds, limits))
}
