//! `kind = "hold"`: a constant input (default: the initial input).

use std::collections::BTreeMap;

use serde::Deserialize;

use super::super::error::Problems;
use super::super::{BuildContext, BuiltController, ScenarioError, names, tables};
use super::SettingsContext;
use crate::control::HoldController;

/// The keys of `kind = "hold"`: the held input by name.
#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct HoldKeys {
    input: Option<BTreeMap<String, f64>>,
}

/// The held input of `table` (`None`: the initial input), every error kept in `problems`.
pub(super) fn parse(
    table: &toml::Table,
    context: &SettingsContext<'_>,
    problems: &mut Problems,
) -> Option<Vec<f64>> {
    let keys = super::accepted_keys("hold", &[tables::fields_of::<HoldKeys>()]);
    let held: HoldKeys = tables::read(table, "controller", &keys, problems);
    let map = held.input?;
    problems.keep(names::complete(
        &context.info.inputs,
        &map,
        "controller.input",
    ))
}

/// The hold controller of `input` (`None`: the initial input).
pub(super) fn build(
    input: Option<&[f64]>,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let input = input.unwrap_or(context.initial_input).to_vec();
    let controller = HoldController::new(input)
        .map_err(|e| ScenarioError::invalid("controller.input", e.to_string(), "finite numbers"))?;
    Ok(BuiltController {
        controller: Box::new(controller),
        annotations: Vec::new(),
    })
}
