//! The raw TOML layout of a scenario file (deserialised, not yet validated).

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

use super::pair::Pair;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ScenarioFile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub duration: f64,
    pub plant: PlantSection,
    pub model: Option<ModelSection>,
    pub initial: InitialSection,
    #[serde(default)]
    pub bounds: BoundsSection,
    pub noise: Option<NoiseSection>,
    #[serde(default)]
    pub events: Vec<EventSection>,
    pub problem: Option<toml::Table>,
    pub estimator: Option<toml::Table>,
    pub controller: toml::Table,
    /// The variants of `strata sweep` ([`crate::sweep`]); refused by a single run.
    pub sweep: Option<toml::Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PlantSection {
    pub kind: String,
    pub sample_time: Option<f64>,
    pub substeps: Option<i64>,
    pub integrator: Option<String>,
    /// Built-in plants: overrides; equation plants: the parameters (spans give file order).
    #[serde(default)]
    pub parameters: BTreeMap<String, Spanned<ParameterValue>>,
    /// The fields below describe equation plants (`kind = "equations"` or
    /// `"difference_equations"`); see `scenario/plant.rs`.
    pub name: Option<String>,
    pub description: Option<String>,
    pub time_unit: Option<String>,
    pub states: Option<Vec<SignalSection>>,
    pub inputs: Option<Vec<SignalSection>>,
    pub outputs: Option<Vec<SignalSection>>,
    pub uncertainty: Option<BTreeMap<String, UncertaintyValue>>,
    #[serde(rename = "let")]
    pub lets: Option<BTreeMap<String, Spanned<String>>>,
    pub der: Option<BTreeMap<String, Spanned<String>>>,
    pub next: Option<BTreeMap<String, Spanned<String>>>,
    pub output: Option<BTreeMap<String, Spanned<String>>>,
}

/// A signal of an equation plant.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SignalSection {
    pub name: String,
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub description: String,
}

/// The uncertainty of an equation plant's parameter: a half-width `d` (the interval
/// `[value − d, value + d]`) or an interval `[low, high]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(crate) enum UncertaintyValue {
    HalfWidth(f64),
    Interval(Pair),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ModelSection {
    pub substeps: Option<i64>,
    pub integrator: Option<String>,
    #[serde(default)]
    pub parameters: BTreeMap<String, ParameterValue>,
}

/// A parameter value: a number, or `"+"`, `"-"`, `"nominal"` for a parameter with a published
/// uncertainty.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(crate) enum ParameterValue {
    Number(f64),
    Text(String),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct InitialSection {
    pub state: BTreeMap<String, f64>,
    pub input: BTreeMap<String, f64>,
    #[serde(default)]
    pub reference: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BoundsSection {
    #[serde(default)]
    pub input: BTreeMap<String, Pair>,
    #[serde(default)]
    pub input_rate: BTreeMap<String, Pair>,
    /// `[low, high]` or `{ range = [low, high], soft = …, weight = … }`.
    #[serde(default)]
    pub output: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct NoiseSection {
    pub seed: u64,
    pub std: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct EventSection {
    pub t: f64,
    #[serde(default)]
    pub reference: BTreeMap<String, f64>,
    #[serde(default)]
    pub plant: BTreeMap<String, ParameterValue>,
    #[serde(default)]
    pub measured: bool,
}
