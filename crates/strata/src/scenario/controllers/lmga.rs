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

use serde::Deserialize;

use super::super::problem::{PerInput, per_input};
use super::super::{BuildContext, BuiltController, ScenarioError};
use super::super::{limits, names};
use crate::control::LmgaController;
use crate::control::lmga::{InputPriority, LmgaSettings, Optimiser};
use crate::ga::GaSettings;
use crate::problem::Objective;

/// Default first-grid size of `optimiser = "grid"`.
const DEFAULT_GRID_POINTS: usize = 2001;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LmgaSection {
    population: Option<i64>,
    generations: Option<i64>,
    crossover: Option<f64>,
    mutation_variance: Option<PerInput>,
    mutation_scale: Option<PerInput>,
    mutation_fine: Option<f64>,
    warm_start: Option<bool>,
    #[serde(default)]
    seed: u64,
    optimiser: Option<String>,
    grid_points: Option<i64>,
    grid_comparison_points: Option<i64>,
    input_priority: Option<Vec<String>>,
    max_duration: Option<f64>,
}

/// An integer key `controller.NAME`, 0 ≤ value ≤ `max`.
fn count(
    value: Option<i64>,
    default: usize,
    field: &str,
    max: usize,
    accepted: &str,
) -> Result<usize, ScenarioError> {
    match value {
        None => Ok(default),
        Some(v) if v >= 0 => match usize::try_from(v) {
            Ok(v) if v <= max => Ok(v),
            _ => Err(ScenarioError::invalid(
                format!("controller.{field}"),
                format!("{v} is above the limit of {max}"),
                format!("{accepted}, at most {max} (see Limits in docs/problem.md)"),
            )),
        },
        Some(v) => Err(ScenarioError::invalid(
            format!("controller.{field}"),
            format!("{v} is negative"),
            accepted,
        )),
    }
}

pub(super) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
    kind: &str,
) -> Result<BuiltController, ScenarioError> {
    let section: LmgaSection = super::section(table, kind)?;
    let problem = super::problem(context, kind)?;
    let info = context.model.info();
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
    let defaults = GaSettings::default();
    if section.mutation_variance.is_some() && section.mutation_scale.is_some() {
        return Err(ScenarioError::invalid(
            "controller.mutation_scale",
            "given together with mutation_variance",
            "one of mutation_variance (σ² in input units, the chapter's) and mutation_scale              (σ = scale·(u_max − u_min), a number > 0 or one per input)",
        ));
    }
    let mutation_scale = section
        .mutation_scale
        .map(|v| {
            per_input(
                Some(v),
                Vec::new(),
                &info.inputs,
                "controller.mutation_scale",
            )
        })
        .transpose()?;
    if let Some(v) = mutation_scale
        .iter()
        .flatten()
        .find(|v| !(v.is_finite() && **v > 0.0))
    {
        return Err(ScenarioError::invalid(
            "controller.mutation_scale",
            format!("{v} is not accepted"),
            "a finite number > 0, or { input = number } per input (σ = scale·(u_max − u_min))",
        ));
    }
    let ga = GaSettings {
        population: count(
            section.population,
            defaults.population,
            "population",
            limits::MAX_POPULATION,
            "M ≥ 2",
        )?,
        generations: count(
            section.generations,
            defaults.generations,
            "generations",
            limits::MAX_GENERATIONS,
            "at least 1",
        )?,
        crossover: section.crossover.unwrap_or(defaults.crossover),
        mutation_variance: per_input(
            section.mutation_variance,
            defaults.mutation_variance,
            &info.inputs,
            "controller.mutation_variance",
        )?,
        mutation_scale,
        mutation_fine: section.mutation_fine.unwrap_or(defaults.mutation_fine),
        warm_start: section.warm_start.unwrap_or(defaults.warm_start),
        seed: section.seed,
    };
    let optimiser = match section.optimiser.as_deref() {
        None | Some("genetic") => {
            if section.grid_points.is_some() {
                return Err(ScenarioError::invalid(
                    "controller.grid_points",
                    "has no effect with the genetic optimiser",
                    "grid_points with optimiser = \"grid\"",
                ));
            }
            Optimiser::Genetic
        }
        Some("grid") => Optimiser::Grid {
            points: count(
                section.grid_points,
                DEFAULT_GRID_POINTS,
                "grid_points",
                limits::MAX_GRID_POINTS,
                "at least 2",
            )?,
        },
        Some(other) => {
            return Err(ScenarioError::invalid(
                "controller.optimiser",
                format!("`{other}` is not accepted"),
                "genetic, grid",
            ));
        }
    };
    let input_priority = match &section.input_priority {
        None => InputPriority::Equal,
        Some(list) => InputPriority::Ordered(
            list.iter()
                .map(|name| names::index(&info.inputs, name, "controller.input_priority"))
                .collect::<Result<_, _>>()?,
        ),
    };
    let settings = LmgaSettings {
        ga,
        input_priority,
        optimiser,
        grid_comparison: section
            .grid_comparison_points
            .map(|p| {
                count(
                    Some(p),
                    0,
                    "grid_comparison_points",
                    limits::MAX_GRID_POINTS,
                    "at least 2",
                )
            })
            .transpose()?,
        max_duration: super::duration(section.max_duration, "controller.max_duration")?,
    };
    let mut controller = LmgaController::new(problem.clone(), settings)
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
