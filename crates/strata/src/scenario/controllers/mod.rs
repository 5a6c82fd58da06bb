//! Builds the controller named by `[controller] kind = "..."`; one file per kind. The
//! controller table holds the algorithm's keys only: the problem is `[problem]` and
//! `[bounds]`, the estimator `[estimator]`.

mod epsac;
mod hold;
mod lmga;
mod nmpc;
mod schedule;

use std::collections::BTreeMap;

use super::{BuildContext, BuiltController, ScenarioError, names};
use crate::error::ControlError;
use crate::problem::ControlProblem;

/// Every accepted controller kind.
pub const KINDS: &[&str] = &["hold", "schedule", "lmga", "psmga", "epsac", "nmpc"];

/// Keys that were once in `[controller]`, and where they are now.
const MOVED: &[(&str, &str)] = &[
    ("prediction_horizon", "[problem] prediction_horizon"),
    ("control_horizon", "[problem] control_horizon"),
    ("first_sample", "[problem] first_sample"),
    ("stair_constant", "[problem] stair_constant"),
    ("levels", "[[problem.levels]]"),
    ("in_level_rule", "[problem] in_level_rule"),
    ("weight_exponent", "[problem] weight_exponent"),
    ("output_weights", "[problem.tracking] output_weights"),
    ("move_weights", "[problem.tracking] move_weights"),
    (
        "output_penalty",
        "[bounds.output]: a hard bound is y = { range = [low, high], soft = false }",
    ),
    (
        "slack_weight",
        "[bounds.output]: y = { range = [low, high], soft = true, weight = ρ }",
    ),
    (
        "slack_linear_weight",
        "[bounds.output]: y = { range = [low, high], soft = true, linear_weight = ρ₁ }",
    ),
    (
        "compensation",
        "[estimator] kind = \"one_step_compensation\" (or \"outputs_as_states\" for none)",
    ),
    (
        "state_source",
        "[estimator] state = \"outputs\" | \"plant_state\"",
    ),
    (
        "disturbance_filter",
        "[estimator] kind = \"output_disturbance\", filter = c",
    ),
];

/// `controller.input_scaling` of EPSAC and NMPC: the scales `s_i` named per input; an input
/// left out keeps its default (the width of its bounds, else 1). Empty when none is given.
fn input_scaling(
    given: &BTreeMap<String, f64>,
    context: &BuildContext<'_>,
) -> Result<Vec<f64>, ScenarioError> {
    if given.is_empty() {
        return Ok(Vec::new());
    }
    let defaults = crate::solve::input_scales(&[], context.bounds);
    let given = names::partial(
        &context.model.info().inputs,
        given,
        "controller.input_scaling",
        f64::NAN,
    )?;
    Ok(given
        .iter()
        .zip(defaults)
        .map(|(g, d)| if g.is_nan() { d } else { *g })
        .collect())
}

pub(crate) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let kind = match table.get("kind") {
        Some(toml::Value::String(kind)) => kind.as_str(),
        Some(other) => {
            return Err(ScenarioError::invalid(
                "controller.kind",
                format!("{other} is not a string"),
                KINDS.join(", "),
            ));
        }
        None => {
            return Err(ScenarioError::invalid(
                "controller.kind",
                "missing",
                KINDS.join(", "),
            ));
        }
    };
    for (key, now) in MOVED {
        if table.contains_key(*key) {
            return Err(ScenarioError::invalid(
                format!("controller.{key}"),
                "this key is no longer part of [controller]",
                format!("it moved to {now} (see docs/problem.md)"),
            ));
        }
    }
    let rest = settings_for(table, kind)?;
    match kind {
        "hold" => hold::build(&rest, context),
        "schedule" => schedule::build(&rest, context),
        "lmga" | "psmga" => lmga::build(&rest, context, kind),
        "epsac" => epsac::build(&rest, context),
        "nmpc" => nmpc::build(&rest, context),
        other => Err(ScenarioError::invalid(
            "controller.kind",
            format!("unknown controller `{other}`"),
            KINDS.join(", "),
        )),
    }
}

/// The algorithm keys of `kind`: the keys directly under `[controller]` plus those of the
/// sub-table named after the kind (`[controller.epsac]`, `[controller.lmga]`; `psmga` reads
/// `[controller.lmga]` too). Sub-tables of the other kinds are settings for another controller
/// and are skipped, so that one file runs with either controller by changing `kind`.
fn settings_for(table: &toml::Table, kind: &str) -> Result<toml::Table, ScenarioError> {
    let own = |name: &str| name == kind || (kind == "psmga" && name == "lmga");
    let mut rest = toml::Table::new();
    let mut nested: Option<(&str, &toml::Table)> = None;
    for (key, value) in table {
        if key == "kind" {
            continue;
        }
        match value {
            toml::Value::Table(sub) if KINDS.contains(&key.as_str()) => {
                if own(key) {
                    nested = Some((key.as_str(), sub));
                }
            }
            _ => {
                rest.insert(key.clone(), value.clone());
            }
        }
    }
    if let Some((name, sub)) = nested {
        for (key, value) in sub {
            if rest.contains_key(key) {
                return Err(ScenarioError::invalid(
                    format!("controller.{name}.{key}"),
                    format!("`{key}` is also given directly in [controller]"),
                    "each key once: in [controller] or in its kind's sub-table",
                ));
            }
            rest.insert(key.clone(), value.clone());
        }
    }
    Ok(rest)
}

/// Deserialises a table into a section type, naming `field` in errors.
pub(crate) fn parse_table<T: serde::de::DeserializeOwned>(
    table: &toml::Table,
    field: &str,
    accepted: &str,
) -> Result<T, ScenarioError> {
    table.clone().try_into().map_err(|e: toml::de::Error| {
        // serde's "problem\nin `key`": the key belongs in the field.
        let message = super::limits::plain(e.to_string().trim_end());
        match message.rsplit_once("\nin `") {
            Some((problem, key)) if key.ends_with('`') => ScenarioError::invalid(
                format!("{field}.{}", key.trim_end_matches('`')),
                problem,
                accepted,
            ),
            _ => ScenarioError::invalid(field, message, accepted),
        }
    })
}

/// Deserialises a controller table into its section type, naming the controller in errors.
pub(crate) fn section<T: serde::de::DeserializeOwned>(
    table: &toml::Table,
    kind: &str,
) -> Result<T, ScenarioError> {
    parse_table(
        table,
        "controller",
        &format!("the keys of a `{kind}` controller (see docs/problem.md)"),
    )
}

/// The problem of the scenario, or an error saying that `kind` needs one.
pub(crate) fn problem<'a>(
    context: &BuildContext<'a>,
    kind: &str,
) -> Result<&'a ControlProblem, ScenarioError> {
    context.problem.ok_or_else(|| {
        ScenarioError::invalid(
            "problem",
            format!("missing: kind = \"{kind}\" optimises a [problem]"),
            "a [problem] section with the horizons and [problem.tracking] or [[problem.levels]]",
        )
    })
}

/// A seconds key as a time budget.
pub(crate) fn duration(
    seconds: Option<f64>,
    field: &str,
) -> Result<Option<std::time::Duration>, ScenarioError> {
    match seconds {
        None => Ok(None),
        Some(s) if s.is_finite() && s > 0.0 && s < 1e9 => {
            Ok(Some(std::time::Duration::from_secs_f64(s)))
        }
        Some(s) => Err(ScenarioError::invalid(
            field,
            format!("{s} s is not accepted"),
            "a time budget in seconds, 0 < t < 1e9",
        )),
    }
}

/// A controller's setting error as a scenario error; problem fields are named under
/// `problem.` or `bounds.`, the others under `controller.`.
pub(crate) fn control_error(error: ControlError) -> ScenarioError {
    match error {
        ControlError::InvalidSetting {
            field,
            value,
            accepted,
        } => {
            let problem_fields = [
                "first_sample",
                "prediction_horizon",
                "control_horizon",
                "block",
                "stair_constant",
                "objective",
                "parametrization",
            ];
            let qualified = if field.starts_with("bounds.")
                || field.starts_with("estimator")
                || field.starts_with("problem.")
            {
                field
            } else if problem_fields.contains(&field.as_str())
                || field.starts_with("levels")
                || field.starts_with("weight_exponent")
            {
                format!("problem.{field}")
            } else if field.ends_with("_weights") || field == "input_reference" {
                format!("problem.tracking.{field}")
            } else {
                format!("controller.{field}")
            };
            ScenarioError::invalid(qualified, format!("{value} is not accepted"), accepted)
        }
        other => ScenarioError::invalid(
            "controller",
            other.to_string(),
            "settings matching the model",
        ),
    }
}
