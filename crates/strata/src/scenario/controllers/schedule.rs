//! `kind = "schedule"`: open-loop inputs, `[[controller.points]] t = 0.0, input = { u = 20.0 }`.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::super::names;
use super::super::{BuildContext, BuiltController, ScenarioError};
use crate::control::ScheduleController;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SchedulePoint {
    t: f64,
    input: BTreeMap<String, f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScheduleSection {
    points: Vec<SchedulePoint>,
}

pub(super) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let section: ScheduleSection = super::section(table, "schedule")?;
    let inputs = &context.model.info().inputs;
    let mut points = Vec::with_capacity(section.points.len());
    for (i, p) in section.points.iter().enumerate() {
        let field = format!("controller.points[{i}].input");
        points.push((p.t, names::complete(inputs, &p.input, &field)?));
    }
    let controller = ScheduleController::new(points).map_err(|e| {
        ScenarioError::invalid(
            "controller.points",
            e.to_string(),
            "points with t strictly increasing, the first at t ≤ 0",
        )
    })?;
    Ok(BuiltController {
        controller: Box::new(controller),
        annotations: Vec::new(),
    })
}
