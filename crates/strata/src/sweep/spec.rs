//! `[sweep]`: the variants of a scenario (SPEC B.6's robustness campaign over the parameter
//! extremes, noise draws, tuning values).
//!
//! ```toml
//! [sweep]
//! plant = { k10 = ["+", "-"], k20 = ["+", "-"] }    # plant parameters: "+", "-", "nominal" or numbers
//! noise_seeds = [1, 2, 3]                          # or { from = 1, to = 8 }
//! keys = { "problem.prediction_horizon" = [3, 5] } # any scalar key of the file, by dotted path
//! tolerance = { c_B = 0.02 }                       # |x − w| before each event, per output
//! ```
//! The variants are every combination, in the order plant parameters, noise seeds, keys
//! (parameters and keys each in alphabetical order), the last varying fastest; variant `i` is
//! the same run whatever the number of threads.

use crate::scenario::{Scenario, ScenarioError};

/// Most variants one sweep may have.
pub const MAX_VARIANTS: usize = 100_000;

/// One swept key and its values.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    /// Label in tables (`k10`, `noise_seed`, `problem.prediction_horizon`).
    label: String,
    /// Dotted path in the scenario file.
    path: Vec<String>,
    values: Vec<toml::Value>,
}

/// A scenario and the variants of its `[sweep]` section.
#[derive(Debug, Clone)]
pub struct Sweep {
    file: String,
    base: toml::Table,
    axes: Vec<Axis>,
    tolerance: Vec<(String, f64)>,
}

/// One variant: its index, the swept values and the complete scenario text.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Index among the variants (0-based).
    pub index: usize,
    /// `(label, value)` of every axis (strings without their quotes).
    pub values: Vec<(String, String)>,
    /// The scenario file of this run (no `[sweep]`), runnable with `strata run`.
    pub text: String,
}

fn values_of(value: &toml::Value, field: &str) -> Result<Vec<toml::Value>, ScenarioError> {
    let list = match value {
        toml::Value::Array(list) => list.clone(),
        _ => {
            return Err(ScenarioError::invalid(
                field,
                format!("`{value}` is not a list"),
                "a non-empty list of values",
            ));
        }
    };
    if list.is_empty() {
        return Err(ScenarioError::invalid(
            field,
            "an empty list",
            "a non-empty list of values",
        ));
    }
    if let Some(bad) = list
        .iter()
        .find(|v| matches!(v, toml::Value::Array(_) | toml::Value::Table(_)))
    {
        return Err(ScenarioError::invalid(
            field,
            format!("`{bad}` is not a scalar"),
            "numbers, strings or booleans",
        ));
    }
    Ok(list)
}

impl Sweep {
    /// Parses a scenario file with a `[sweep]` section; every variant is built once, so that a
    /// bad value is refused before anything runs.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let mut base: toml::Table =
            toml::from_str(text).map_err(|e| ScenarioError::parse(text, &e))?;
        let Some(section) = base.remove("sweep") else {
            return Err(ScenarioError::invalid(
                "sweep",
                "missing",
                "a [sweep] section with plant, noise_seeds or keys (see README, strata sweep)",
            ));
        };
        let toml::Value::Table(section) = section else {
            return Err(ScenarioError::invalid(
                "sweep",
                "not a table",
                "a [sweep] section",
            ));
        };
        let mut axes = Vec::new();
        let mut tolerance = Vec::new();
        // Axes in a fixed order whatever the file's: plant parameters, noise seeds, keys.
        let rank = |key: &str| match key {
            "plant" => 0,
            "noise_seeds" => 1,
            "keys" => 2,
            _ => 3,
        };
        let mut entries: Vec<(&String, &toml::Value)> = section.iter().collect();
        entries.sort_by_key(|(key, _)| rank(key));
        for (key, value) in entries {
            match key.as_str() {
                "plant" => {
                    let Some(table) = value.as_table() else {
                        return Err(ScenarioError::invalid(
                            "sweep.plant",
                            "not a table",
                            "{ parameter = [values] }",
                        ));
                    };
                    for (name, list) in table {
                        axes.push(Axis {
                            label: name.clone(),
                            path: vec!["plant".into(), "parameters".into(), name.clone()],
                            values: values_of(list, &format!("sweep.plant.{name}"))?,
                        });
                    }
                }
                "noise_seeds" => {
                    let seeds: Vec<toml::Value> = match value {
                        toml::Value::Table(range) => {
                            let bound = |k: &str| {
                                range
                                    .get(k)
                                    .and_then(toml::Value::as_integer)
                                    .ok_or_else(|| {
                                        ScenarioError::invalid(
                                            format!("sweep.noise_seeds.{k}"),
                                            "missing or not an integer",
                                            "{ from = first seed, to = last seed }",
                                        )
                                    })
                            };
                            let (from, to) = (bound("from")?, bound("to")?);
                            if from < 0 || to < from || to - from >= MAX_VARIANTS as i64 {
                                return Err(ScenarioError::invalid(
                                    "sweep.noise_seeds",
                                    format!("from = {from}, to = {to}"),
                                    format!("0 ≤ from ≤ to, at most {MAX_VARIANTS} seeds"),
                                ));
                            }
                            (from..=to).map(toml::Value::Integer).collect()
                        }
                        other => values_of(other, "sweep.noise_seeds")?,
                    };
                    if let Some(bad) = seeds.iter().find(|v| v.as_integer().is_none_or(|s| s < 0)) {
                        return Err(ScenarioError::invalid(
                            "sweep.noise_seeds",
                            format!("`{bad}`"),
                            "non-negative integers",
                        ));
                    }
                    if !base.contains_key("noise") {
                        return Err(ScenarioError::invalid(
                            "sweep.noise_seeds",
                            "the scenario has no [noise] section",
                            "noise_seeds with a [noise] section",
                        ));
                    }
                    axes.push(Axis {
                        label: "noise_seed".into(),
                        path: vec!["noise".into(), "seed".into()],
                        values: seeds,
                    });
                }
                "keys" => {
                    let Some(table) = value.as_table() else {
                        return Err(ScenarioError::invalid(
                            "sweep.keys",
                            "not a table",
                            "{ \"section.key\" = [values] }",
                        ));
                    };
                    for (dotted, list) in table {
                        let path: Vec<String> = dotted.split('.').map(str::to_string).collect();
                        if path.iter().any(String::is_empty) || path[0] == "sweep" {
                            return Err(ScenarioError::invalid(
                                format!("sweep.keys.{dotted}"),
                                "not a key path",
                                "a dotted path such as problem.prediction_horizon",
                            ));
                        }
                        axes.push(Axis {
                            label: dotted.clone(),
                            path,
                            values: values_of(list, &format!("sweep.keys.{dotted}"))?,
                        });
                    }
                }
                "tolerance" => {
                    let Some(table) = value.as_table() else {
                        return Err(ScenarioError::invalid(
                            "sweep.tolerance",
                            "not a table",
                            "{ output = tolerance }",
                        ));
                    };
                    for (name, v) in table {
                        let x = v.as_float().or(v.as_integer().map(|i| i as f64));
                        match x {
                            Some(x) if x.is_finite() && x > 0.0 => {
                                tolerance.push((name.clone(), x));
                            }
                            _ => {
                                return Err(ScenarioError::invalid(
                                    format!("sweep.tolerance.{name}"),
                                    format!("`{v}`"),
                                    "a positive number",
                                ));
                            }
                        }
                    }
                }
                other => {
                    return Err(ScenarioError::invalid(
                        format!("sweep.{other}"),
                        "unknown key",
                        "plant, noise_seeds, keys, tolerance",
                    ));
                }
            }
        }
        if axes.is_empty() {
            return Err(ScenarioError::invalid(
                "sweep",
                "nothing to vary",
                "plant, noise_seeds or keys with at least one value",
            ));
        }
        let count = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .filter(|&n| n <= MAX_VARIANTS);
        if count.is_none() {
            return Err(ScenarioError::invalid(
                "sweep",
                "too many combinations",
                format!("at most {MAX_VARIANTS} variants"),
            ));
        }
        let sweep = Self {
            file: file.to_string(),
            base,
            axes,
            tolerance,
        };
        for i in 0..sweep.len() {
            let variant = sweep.variant(i)?;
            let scenario = Scenario::from_toml_str(&variant.text, file).map_err(|e| {
                ScenarioError::invalid(
                    "sweep",
                    format!("variant {i} ({}): {e}", describe_values(&variant.values)),
                    "values the scenario accepts",
                )
            })?;
            let built = scenario.build().map_err(|e| {
                ScenarioError::invalid(
                    "sweep",
                    format!("variant {i} ({}): {e}", describe_values(&variant.values)),
                    "values the scenario accepts",
                )
            })?;
            if i == 0 {
                let outputs: Vec<&str> = built
                    .simulation
                    .plant()
                    .info()
                    .outputs
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect();
                if let Some((output, _)) = sweep
                    .tolerance
                    .iter()
                    .find(|(n, _)| !outputs.contains(&n.as_str()))
                {
                    return Err(ScenarioError::invalid(
                        format!("sweep.tolerance.{output}"),
                        "not an output of the plant",
                        outputs.join(", "),
                    ));
                }
            }
        }
        Ok(sweep)
    }

    /// Number of variants.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Whether there are no variants (never, once parsed).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Labels of the swept axes, in column order.
    pub fn labels(&self) -> Vec<String> {
        self.axes.iter().map(|a| a.label.clone()).collect()
    }

    /// Tolerances per output name, from `[sweep] tolerance`.
    pub fn tolerance(&self) -> &[(String, f64)] {
        &self.tolerance
    }

    /// The scenario's name (each variant is named `NAME_0000`, …).
    pub fn name(&self) -> &str {
        self.base
            .get("name")
            .and_then(toml::Value::as_str)
            .unwrap_or("sweep")
    }

    /// The file the sweep was read from.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Variant `index` (`index < len()`).
    pub fn variant(&self, index: usize) -> Result<Variant, ScenarioError> {
        let mut table = self.base.clone();
        let mut rest = index;
        let mut picks = vec![0; self.axes.len()];
        for (a, axis) in self.axes.iter().enumerate().rev() {
            picks[a] = rest % axis.values.len();
            rest /= axis.values.len();
        }
        let mut values = Vec::with_capacity(self.axes.len());
        for (axis, &pick) in self.axes.iter().zip(&picks) {
            let value = axis.values[pick].clone();
            let shown = value
                .as_str()
                .map_or_else(|| value.to_string(), str::to_string);
            values.push((axis.label.clone(), shown));
            set(&mut table, &axis.path, value).map_err(|problem| {
                ScenarioError::invalid(
                    format!("sweep.{}", axis.label),
                    problem,
                    "a key whose parent section exists in the scenario",
                )
            })?;
        }
        let name = table
            .get("name")
            .and_then(toml::Value::as_str)
            .unwrap_or("sweep")
            .to_string();
        table.insert(
            "name".into(),
            toml::Value::String(format!("{name}_{index:04}")),
        );
        let text = toml::to_string(&table).map_err(|e| {
            ScenarioError::invalid(
                "sweep",
                format!("variant {index}: {e}"),
                "a scenario TOML can hold",
            )
        })?;
        Ok(Variant {
            index,
            values,
            text,
        })
    }
}

/// `text` with every `(dotted key, value)` of `settings` set, as a `[sweep]` variant sets its
/// keys (`strata run --set problem.prediction_horizon=20`): the value is read as a TOML value
/// (`20`, `0.5`, `true`, `"epsac"`), else taken as a string (`epsac`); only a scalar can be set,
/// and every parent of the key must exist in the file except `plant.parameters`. The scenario
/// built from the result checks the key and the value as it checks the file's own.
pub fn with_keys(text: &str, settings: &[(String, String)]) -> Result<String, ScenarioError> {
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| ScenarioError::parse(text, &e))?;
    for (dotted, written) in settings {
        let field = format!("--set {dotted}");
        let path: Vec<String> = dotted.split('.').map(str::to_string).collect();
        if path.iter().any(String::is_empty) || path[0] == "sweep" {
            return Err(ScenarioError::invalid(
                &field,
                "not a key path",
                "a dotted path such as problem.prediction_horizon",
            ));
        }
        let value = toml::from_str::<toml::Table>(&format!("value = {written}"))
            .ok()
            .and_then(|mut t| t.remove("value"))
            .unwrap_or_else(|| toml::Value::String(written.clone()));
        if matches!(value, toml::Value::Array(_) | toml::Value::Table(_)) {
            return Err(ScenarioError::invalid(
                &field,
                format!("`{written}` is not a scalar"),
                "a number, a string or a boolean",
            ));
        }
        let existing = path[..path.len() - 1]
            .iter()
            .try_fold(&table, |t, k| t.get(k).and_then(toml::Value::as_table))
            .and_then(|t| t.get(&path[path.len() - 1]));
        if let Some(toml::Value::Table(_) | toml::Value::Array(_)) = existing {
            return Err(ScenarioError::invalid(
                &field,
                "a section or a list, not a scalar key",
                "the dotted path of a number, string or boolean",
            ));
        }
        set(&mut table, &path, value).map_err(|problem| {
            ScenarioError::invalid(
                &field,
                problem,
                "a key whose parent section exists in the scenario",
            )
        })?;
    }
    toml::to_string(&table).map_err(|e| {
        ScenarioError::invalid("--set", e.to_string(), "values a scenario TOML can hold")
    })
}

/// `k10 = "+", noise_seed = 3`.
pub fn describe_values(values: &[(String, String)]) -> String {
    values
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Sets `path` in `table`; every parent but the last must exist except `plant.parameters`,
/// which is created.
fn set(table: &mut toml::Table, path: &[String], value: toml::Value) -> Result<(), String> {
    let (last, parents) = path.split_last().ok_or("an empty key path")?;
    let mut here = table;
    for (depth, key) in parents.iter().enumerate() {
        let create = depth == 1 && parents[0] == "plant" && key == "parameters";
        if create && !here.contains_key(key) {
            here.insert(key.clone(), toml::Value::Table(toml::Table::new()));
        }
        here = match here.get_mut(key) {
            Some(toml::Value::Table(t)) => t,
            Some(_) => {
                return Err(format!(
                    "`{}` is not a section",
                    parents[..=depth].join(".")
                ));
            }
            None => {
                return Err(format!(
                    "the scenario has no [{}]",
                    parents[..=depth].join(".")
                ));
            }
        };
    }
    here.insert(last.clone(), value);
    Ok(())
}
