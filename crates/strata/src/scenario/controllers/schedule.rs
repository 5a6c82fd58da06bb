//! `kind = "schedule"`: open-loop inputs, `[[controller.points]] t = 0.0, input = { u = 20.0 }`.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::super::error::Problems;
use super::super::{BuildContext, BuiltController, ScenarioError, names, tables};
use super::SettingsContext;
use crate::control::ScheduleController;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SchedulePoint {
    t: f64,
    input: BTreeMap<String, f64>,
}

/// The keys of `kind = "schedule"`: the points of the schedule.
#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct ScheduleKeys {
    points: Option<Vec<SchedulePoint>>,
}

/// The points `(t, u)` of `table`, every error kept in `problems`.
pub(super) fn parse(
    table: &toml::Table,
    context: &SettingsContext<'_>,
    problems: &mut Problems,
) -> Vec<(f64, Vec<f64>)> {
    let keys = super::accepted_keys("schedule", &[tables::fields_of::<ScheduleKeys>()]);
    let schedule: ScheduleKeys = tables::read(table, "controller", &keys, problems);
    let Some(given) = schedule.points else {
        if !table.contains_key("points") {
            problems.push(ScenarioError::invalid(
                "controller.points",
                "missing",
                "[[controller.points]] with t and input = { name = value }",
            ));
        }
        return Vec::new();
    };
    let inputs = &context.info.inputs;
    let mut points = Vec::with_capacity(given.len());
    for (i, p) in given.iter().enumerate() {
        let field = format!("controller.points[{i}].input");
        if let Some(u) = problems.keep(names::complete(inputs, &p.input, &field)) {
            points.push((p.t, u));
        }
    }
    points
}

/// The schedule controller of `points`.
pub(super) fn build(
    points: &[(f64, Vec<f64>)],
    _context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let controller = ScheduleController::new(points.to_vec()).map_err(|e| {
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
