//! `kind = "hold"`: a constant input (default: the initial input).

use std::collections::BTreeMap;

use serde::Deserialize;

use super::super::names;
use super::super::{BuildContext, BuiltController, ScenarioError};
use crate::control::HoldController;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HoldSection {
    input: Option<BTreeMap<String, f64>>,
}

pub(super) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let section: HoldSection = super::section(table, "hold")?;
    let input = match &section.input {
        None => context.initial_input.to_vec(),
        Some(map) => names::complete(&context.model.info().inputs, map, "controller.input")?,
    };
    let controller = HoldController::new(input)
        .map_err(|e| ScenarioError::invalid("controller.input", e.to_string(), "finite numbers"))?;
    Ok(BuiltController {
        controller: Box::new(controller),
        annotations: Vec::new(),
    })
}
