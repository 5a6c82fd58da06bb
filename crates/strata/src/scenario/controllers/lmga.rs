//! `kind = "lmga"` / `kind = "psmga"`: the problem of `[problem]` solved by the GA.
//!
//! ```toml
//! [controller]
//! kind = "lmga"                   # lmga: one goal per level; psmga: weighted goals per level
//! population = 10                 # M
//! generations = 20
//! crossover = 0.9                 # λ of eq. (10)
//! mutation_variance = 5.0         # σ²: a number or { u = 5.0 } per input (the chapter's)
//! # mutation_scale = 0.05         # or σ = scale·(u_max − u_min) per input (not both)
//! # mutation_fine = 0.1           # the second offspring of a pair mutates with f·σ (default 1)
//! # warm_start = true             # seed "hold" and the shifted previous best (default false)
//! seed = 1
//! # optimiser = "genetic"         # or "grid" (one decision per stage), grid_points = 2001
//! # input_priority = ["dilution", "Q_K"]  # solve input by input, in this order
//! # grid_comparison_points = 2001  # also solve each step on a grid: diagnostic grid_fitness
//! # max_duration = 0.5            # time budget per step, seconds (default: none)
//! ```

use super::super::error::Problems;
use super::super::tables::{PerInput, per_input};
use super::super::{BuildContext, BuiltController, ScenarioError, tables};
use super::super::{limits, names};
use super::SettingsContext;
use crate::control::LmgaController;
use crate::control::lmga::{LmgaSettings, Optimiser};
use crate::ga::GaSettings;
use crate::problem::Objective;

/// `key` of `table`, one number or `{ input = number }` per input, replaced by the numbers
/// (one, or one per input in input order).
fn resolve_per_input(
    table: &mut toml::Table,
    key: &str,
    context: &SettingsContext<'_>,
    problems: &mut Problems,
) {
    let Some(value) = table.remove(key) else {
        return;
    };
    let field = format!("controller.{key}");
    let given: PerInput = match value.try_into() {
        Ok(given) => given,
        Err(e) => {
            problems.push(ScenarioError::invalid(
                &field,
                limits::plain(e.to_string().trim_end()),
                "a number, or { input = number } per input",
            ));
            return;
        }
    };
    if let Some(values) = problems.keep(per_input(
        Some(given),
        Vec::new(),
        &context.info.inputs,
        &field,
    )) {
        let array = values.into_iter().map(toml::Value::Float).collect();
        table.insert(key.into(), toml::Value::Array(array));
    }
}

/// `input_priority` of `table`, input names, replaced by their indices.
fn resolve_input_priority(
    table: &mut toml::Table,
    context: &SettingsContext<'_>,
    problems: &mut Problems,
) {
    let Some(value) = table.remove("input_priority") else {
        return;
    };
    let field = "controller.input_priority";
    let list: Vec<String> = match value.try_into() {
        Ok(list) => list,
        Err(e) => {
            problems.push(ScenarioError::invalid(
                field,
                limits::plain(e.to_string().trim_end()),
                "a list of input names, highest priority first",
            ));
            return;
        }
    };
    let indices: Option<Vec<toml::Value>> = list
        .iter()
        .map(|name| {
            problems
                .keep(names::index(&context.info.inputs, name, field))
                .map(|i| toml::Value::Integer(i64::try_from(i).unwrap_or(i64::MAX)))
        })
        .collect();
    if let Some(indices) = indices {
        table.insert("input_priority".into(), toml::Value::Array(indices));
    }
}

/// `grid_points` of `table`, taken out: the first grid of `optimiser = "grid"`.
fn take_grid_points(table: &mut toml::Table, problems: &mut Problems) -> Option<usize> {
    let value = table.remove("grid_points")?;
    let points = match value.try_into::<usize>() {
        Ok(points) => points,
        Err(e) => {
            problems.push(ScenarioError::invalid(
                "controller.grid_points",
                limits::plain(e.to_string().trim_end()),
                "at least 2",
            ));
            return None;
        }
    };
    problems.keep(limits::at_most(
        points,
        limits::MAX_GRID_POINTS,
        "controller.grid_points",
    ))
}

/// Reads the `lmga` / `psmga` keys of `table` (flat: the GA's and the controller's), every
/// error kept in `problems`; with the problem's plan known, the settings are checked.
pub(super) fn parse(
    table: &toml::Table,
    context: &SettingsContext<'_>,
    kind: &str,
    problems: &mut Problems,
) -> LmgaSettings {
    let mut table = table.clone();
    if table.contains_key("mutation_variance") && table.contains_key("mutation_scale") {
        problems.push(ScenarioError::invalid(
            "controller.mutation_scale",
            "given together with mutation_variance",
            "one of mutation_variance (σ² in input units, the chapter's) and mutation_scale (σ = scale·(u_max − u_min), a number > 0 or one per input)",
        ));
        table.remove("mutation_scale");
    }
    resolve_per_input(&mut table, "mutation_variance", context, problems);
    resolve_per_input(&mut table, "mutation_scale", context, problems);
    if let Some(scales) = table.get("mutation_scale").and_then(toml::Value::as_array)
        && let Some(v) = scales
            .iter()
            .filter_map(toml::Value::as_float)
            .find(|v| !(v.is_finite() && *v > 0.0))
    {
        problems.push(ScenarioError::invalid(
            "controller.mutation_scale",
            format!("{v} is not accepted"),
            "a finite number > 0, or { input = number } per input (σ = scale·(u_max − u_min))",
        ));
        table.remove("mutation_scale");
    }
    resolve_input_priority(&mut table, context, problems);
    let grid_points = take_grid_points(&mut table, problems);
    let shared = tables::fields_of::<GaSettings>();
    let own_keys = tables::fields_of::<LmgaSettings>();
    let keys = super::accepted_keys(kind, &[shared, own_keys, &["grid_points"]]);
    let (ga, own) = tables::split(&table, shared);
    let mut settings: LmgaSettings = tables::read(&own, "controller", &keys, problems);
    settings.ga = tables::read(&ga, "controller", &keys, problems);
    match (&mut settings.optimiser, grid_points) {
        (Optimiser::Grid { points }, Some(given)) => *points = given,
        (Optimiser::Genetic, Some(_)) => problems.push(ScenarioError::invalid(
            "controller.grid_points",
            "has no effect with the genetic optimiser",
            "grid_points with optimiser = \"grid\"",
        )),
        _ => {}
    }
    let sizes = [
        (
            Some(settings.ga.population),
            limits::MAX_POPULATION,
            "controller.population",
        ),
        (
            Some(settings.ga.generations),
            limits::MAX_GENERATIONS,
            "controller.generations",
        ),
        (
            settings.grid_comparison,
            limits::MAX_GRID_POINTS,
            "controller.grid_comparison_points",
        ),
    ];
    for (value, limit, field) in sizes {
        if let Some(value) = value {
            super::limited(value, limit, field, problems);
        }
    }
    if let Some(moves) = context.moves {
        super::keep_control_errors(
            settings.problems(context.info, moves).into_iter().collect(),
            problems,
        );
    }
    settings
}

/// The GA controller of `settings` on the scenario's problem; `kind = "lmga"` needs one goal
/// per level.
pub(super) fn build(
    settings: &LmgaSettings,
    context: &BuildContext<'_>,
    kind: &str,
) -> Result<BuiltController, ScenarioError> {
    let problem = super::problem(context, kind)?;
    if kind == "lmga"
        && let Objective::Prioritised(priorities) = &problem.objective
    {
        for (l, level) in priorities.levels.iter().enumerate() {
            if level.goals.len() != 1 {
                return Err(ScenarioError::invalid(
                    format!("problem.levels[{l}].goals"),
                    format!("{} goals in one level", level.goals.len()),
                    "exactly one goal per level for kind = \"lmga\" (use kind = \"psmga\" for weighted goals in a level)",
                ));
            }
        }
    }
    let mut controller = LmgaController::new(problem.clone(), settings.clone())
        .map_err(super::control_error)?
        .with_name(kind);
    if let Some(estimator) = context.estimator {
        controller = controller.with_estimator(estimator.clone_box());
    }
    Ok(BuiltController {
        annotations: Vec::new(),
        controller: Box::new(controller),
    })
}
