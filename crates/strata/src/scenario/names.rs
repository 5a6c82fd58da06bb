//! Maps `{ name = value }` tables onto model signals, with errors naming the field.

use std::collections::BTreeMap;

use super::ScenarioError;
use crate::model::Signal;

fn names(signals: &[Signal]) -> String {
    signals
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Index of `name` among `signals`, or an error for `field`.
pub(crate) fn index(signals: &[Signal], name: &str, field: &str) -> Result<usize, ScenarioError> {
    signals.iter().position(|s| s.name == name).ok_or_else(|| {
        ScenarioError::invalid(
            format!("{field}.{name}"),
            format!("no signal called `{name}`"),
            names(signals),
        )
    })
}

/// A vector with one entry per signal; every signal must be given.
pub(crate) fn complete(
    signals: &[Signal],
    table: &BTreeMap<String, f64>,
    field: &str,
) -> Result<Vec<f64>, ScenarioError> {
    let mut out = partial(signals, table, field, f64::NAN)?;
    for (i, s) in signals.iter().enumerate() {
        if !table.contains_key(&s.name) {
            return Err(ScenarioError::invalid(
                format!("{field}.{}", s.name),
                "missing",
                format!("a finite value for every one of: {}", names(signals)),
            ));
        }
        out[i] = table[&s.name];
    }
    Ok(out)
}

/// A vector with one entry per signal, `default` where the table has none.
pub(crate) fn partial(
    signals: &[Signal],
    table: &BTreeMap<String, f64>,
    field: &str,
    default: f64,
) -> Result<Vec<f64>, ScenarioError> {
    let mut out = vec![default; signals.len()];
    for (name, &value) in table {
        let i = index(signals, name, field)?;
        if !value.is_finite() {
            return Err(ScenarioError::invalid(
                format!("{field}.{name}"),
                format!("{value} is not finite"),
                "a finite number",
            ));
        }
        out[i] = value;
    }
    Ok(out)
}
