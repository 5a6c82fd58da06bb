//! `kind = "lmga"` / `kind = "psmga"`: NMPC with prioritised goals solved by the GA.
//!
//! ```toml
//! [controller]
//! kind = "lmga"                   # lmga: one goal per level; psmga: weighted goals per level
//! prediction_horizon = 20         # p, samples
//! stair_constant = 0.85           # β of eq. (9): a number or { u = 0.85 } per input
//! # control_horizon = 2           # instead of stair-like: Nu free moves, input held after
//! population = 10                 # M
//! generations = 20
//! crossover = 0.9                 # λ of eq. (10)
//! mutation_variance = 5.0         # σ²: a number or { u = 5.0 } per input
//! seed = 1
//! # output_penalty = false        # lethal penalty for predictions outside bounds.output
//! # compensation = true           # add e(k) = y(k) − ŷ(k|k−1) to the predictions
//! # state_source = "measured_outputs"   # or "plant_state"
//! # optimiser = "genetic"         # or "grid" (one decision per stage), grid_points = 2001
//! # in_level_rule = "weighted_objective"  # or "weighted_fitness" (psmga)
//! # weight_exponent = 1.0         # in-level weights enter as ω^γ
//! # input_priority = ["dilution", "Q_K"]  # solve input by input, in this order
//! # grid_comparison_points = 2001  # also solve each step on a grid: diagnostic grid_fitness
//! [[controller.levels]]
//! goals = [{ name = "g1", output = "y1", range = [40.0, 60.0] }]
//! [[controller.levels]]
//! goals = [{ name = "g3", output = "y2", setpoint = 30.0, smoothing = 0.95, weight = 30.0 },
//!          { name = "g4", output = "y1", setpoint = 50.0, weight = 1.0 }]
//! ```
//! A goal names one `output` or `input` and has exactly one of `range = [low, high]`,
//! `setpoint = value` (or `"reference"`: the scenario's reference of that output) with
//! `smoothing` α (default 0.95), or `extremum = "minimize" | "maximize"` with an optional
//! `threshold`.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::super::names;
use super::super::{BuildContext, BuiltController, ScenarioError};
use crate::control::LmgaController;
use crate::control::lmga::{InputPriority, LmgaSettings, Optimiser, StateSource};
use crate::error::ControlError;
use crate::figure::{Annotation, AnnotationKind, LineStyle};
use crate::ga::GaSettings;
use crate::model::Signal;
use crate::parametrize::{ControlHorizon, Parametrization, StairLike};
use crate::problem::{
    ExtremumSense, Goal, GoalKind, GoalSignal, InLevelRule, Interval, Priorities, PriorityLevel,
    Setpoint, WeightedGoal,
};

/// Default smoothing α of setpoint goals (SPEC A.4).
const DEFAULT_SMOOTHING: f64 = 0.95;
/// Default first-grid size of `optimiser = "grid"`.
const DEFAULT_GRID_POINTS: usize = 2001;

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum PerInput {
    One(f64),
    Each(BTreeMap<String, f64>),
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum SetpointValue {
    Number(f64),
    Word(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalSection {
    name: Option<String>,
    output: Option<String>,
    input: Option<String>,
    range: Option<[f64; 2]>,
    setpoint: Option<SetpointValue>,
    smoothing: Option<f64>,
    extremum: Option<String>,
    threshold: Option<f64>,
    #[serde(default = "one")]
    weight: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LevelSection {
    goals: Vec<GoalSection>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LmgaSection {
    prediction_horizon: Option<i64>,
    stair_constant: Option<PerInput>,
    control_horizon: Option<i64>,
    population: Option<i64>,
    generations: Option<i64>,
    crossover: Option<f64>,
    mutation_variance: Option<PerInput>,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    output_penalty: bool,
    #[serde(default = "yes")]
    compensation: bool,
    state_source: Option<String>,
    optimiser: Option<String>,
    grid_points: Option<i64>,
    grid_comparison_points: Option<i64>,
    in_level_rule: Option<String>,
    weight_exponent: Option<f64>,
    input_priority: Option<Vec<String>>,
    levels: Vec<LevelSection>,
}

fn yes() -> bool {
    true
}

fn count(
    value: Option<i64>,
    default: usize,
    field: &str,
    accepted: &str,
) -> Result<usize, ScenarioError> {
    match value {
        None => Ok(default),
        Some(v) if v >= 0 => Ok(v as usize),
        Some(v) => Err(ScenarioError::invalid(
            format!("controller.{field}"),
            format!("{v} is negative"),
            accepted,
        )),
    }
}

fn per_input(
    value: Option<PerInput>,
    default: Vec<f64>,
    inputs: &[Signal],
    field: &str,
) -> Result<Vec<f64>, ScenarioError> {
    match value {
        None => Ok(default),
        Some(PerInput::One(v)) => Ok(vec![v]),
        Some(PerInput::Each(table)) => {
            names::complete(inputs, &table, &format!("controller.{field}"))
        }
    }
}

fn from_control_error(error: ControlError) -> ScenarioError {
    match error {
        ControlError::InvalidSetting {
            field,
            value,
            accepted,
        } => ScenarioError::invalid(
            format!("controller.{field}"),
            format!("{value} is not accepted"),
            accepted,
        ),
        other => ScenarioError::invalid(
            "controller",
            other.to_string(),
            "settings matching the model",
        ),
    }
}

fn goal(
    section: &GoalSection,
    field: &str,
    context: &BuildContext<'_>,
) -> Result<Goal, ScenarioError> {
    let info = context.model.info();
    let signal = match (&section.output, &section.input) {
        (Some(name), None) => GoalSignal::Output(names::index(
            &info.outputs,
            name,
            &format!("{field}.output"),
        )?),
        (None, Some(name)) => {
            GoalSignal::Input(names::index(&info.inputs, name, &format!("{field}.input"))?)
        }
        _ => {
            return Err(ScenarioError::invalid(
                field,
                "a goal needs exactly one of `output` and `input`",
                "output = \"NAME\" or input = \"NAME\"",
            ));
        }
    };
    let kinds = [
        section.range.is_some(),
        section.setpoint.is_some(),
        section.extremum.is_some(),
    ];
    if kinds.iter().filter(|k| **k).count() != 1 {
        return Err(ScenarioError::invalid(
            field,
            "a goal needs exactly one of `range`, `setpoint` and `extremum`",
            "range = [low, high], setpoint = value | \"reference\", extremum = \"minimize\" | \"maximize\"",
        ));
    }
    if section.smoothing.is_some() && section.setpoint.is_none() {
        return Err(ScenarioError::invalid(
            format!("{field}.smoothing"),
            "only setpoint goals have a reference trajectory",
            "smoothing together with setpoint",
        ));
    }
    if section.threshold.is_some() && section.extremum.is_none() {
        return Err(ScenarioError::invalid(
            format!("{field}.threshold"),
            "only extremum goals have a threshold",
            "threshold together with extremum",
        ));
    }
    let kind = if let Some([low, high]) = section.range {
        GoalKind::Range(Interval { low, high })
    } else if let Some(value) = &section.setpoint {
        let setpoint = match value {
            SetpointValue::Number(v) => Setpoint::Fixed(*v),
            SetpointValue::Word(w) if w == "reference" => Setpoint::FollowReference,
            SetpointValue::Word(w) => {
                return Err(ScenarioError::invalid(
                    format!("{field}.setpoint"),
                    format!("`{w}` is not a setpoint"),
                    "a number or \"reference\"",
                ));
            }
        };
        GoalKind::Setpoint {
            setpoint,
            smoothing: section.smoothing.unwrap_or(DEFAULT_SMOOTHING),
        }
    } else {
        let sense = match section.extremum.as_deref() {
            Some("minimize") => ExtremumSense::Minimize,
            Some("maximize") => ExtremumSense::Maximize,
            other => {
                return Err(ScenarioError::invalid(
                    format!("{field}.extremum"),
                    format!("`{}` is not accepted", other.unwrap_or_default()),
                    "\"minimize\" or \"maximize\"",
                ));
            }
        };
        GoalKind::Extremum {
            sense,
            threshold: section.threshold,
        }
    };
    Ok(Goal {
        name: section.name.clone().unwrap_or_else(|| field.to_string()),
        signal,
        kind,
    })
}

/// Plot lines for the goals: bands dash-dotted, setpoints and thresholds dotted.
fn annotations(priorities: &Priorities, context: &BuildContext<'_>) -> Vec<Annotation> {
    let info = context.model.info();
    priorities
        .goals()
        .filter_map(|g| {
            let signal = match g.signal {
                GoalSignal::Output(i) => format!("y.{}", info.outputs[i].name),
                GoalSignal::Input(i) => format!("u.{}", info.inputs[i].name),
            };
            let (kind, style) = match g.kind {
                GoalKind::Range(b) => (
                    AnnotationKind::Band {
                        low: b.low,
                        high: b.high,
                    },
                    LineStyle::DashDot,
                ),
                GoalKind::Setpoint {
                    setpoint: Setpoint::Fixed(v),
                    ..
                } => (AnnotationKind::Level { value: v }, LineStyle::Dotted),
                GoalKind::Extremum {
                    threshold: Some(t), ..
                } => (AnnotationKind::Level { value: t }, LineStyle::Dotted),
                _ => return None,
            };
            Some(Annotation {
                signal,
                label: g.name.clone(),
                kind,
                style,
            })
        })
        .collect()
}

pub(super) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
    kind: &str,
) -> Result<BuiltController, ScenarioError> {
    let section: LmgaSection = super::section(table, kind)?;
    let info = context.model.info();
    let mut levels = Vec::with_capacity(section.levels.len());
    for (l, level) in section.levels.iter().enumerate() {
        if kind == "lmga" && level.goals.len() != 1 {
            return Err(ScenarioError::invalid(
                format!("controller.levels[{l}].goals"),
                format!("{} goals in one level", level.goals.len()),
                "exactly one goal per level for kind = \"lmga\" (use kind = \"psmga\" for weighted goals in a level)",
            ));
        }
        let mut goals = Vec::with_capacity(level.goals.len());
        for (g, s) in level.goals.iter().enumerate() {
            let field = format!("controller.levels[{l}].goals[{g}]");
            goals.push(WeightedGoal {
                goal: goal(s, &field, context)?,
                weight: s.weight,
            });
        }
        levels.push(PriorityLevel { goals });
    }
    let rule = match section.in_level_rule.as_deref() {
        None => InLevelRule::default(),
        Some(name) => InLevelRule::from_name(name).ok_or_else(|| {
            ScenarioError::invalid(
                "controller.in_level_rule",
                format!("`{name}` is not a rule"),
                "weighted_objective, weighted_fitness",
            )
        })?,
    };
    let priorities = Priorities {
        levels,
        rule,
        weight_exponent: section.weight_exponent.unwrap_or(1.0),
    };
    let parametrization = match (&section.stair_constant, section.control_horizon) {
        (Some(_), Some(_)) => {
            return Err(ScenarioError::invalid(
                "controller.control_horizon",
                "both stair_constant and control_horizon are given",
                "one of them (stair-like control or a plain control horizon)",
            ));
        }
        (_, Some(moves)) => Parametrization::ControlHorizon(ControlHorizon {
            moves: count(Some(moves), 1, "control_horizon", "Nu ≥ 1")?,
        }),
        (_, None) => Parametrization::StairLike(StairLike {
            stair_constant: per_input(
                section.stair_constant,
                vec![0.85],
                &info.inputs,
                "stair_constant",
            )?,
        }),
    };
    let defaults = GaSettings::default();
    let ga = GaSettings {
        population: count(
            section.population,
            defaults.population,
            "population",
            "M ≥ 2",
        )?,
        generations: count(
            section.generations,
            defaults.generations,
            "generations",
            "at least 1",
        )?,
        crossover: section.crossover.unwrap_or(defaults.crossover),
        mutation_variance: per_input(
            section.mutation_variance,
            defaults.mutation_variance,
            &info.inputs,
            "mutation_variance",
        )?,
        seed: section.seed,
    };
    let state_source = match section.state_source.as_deref() {
        None | Some("measured_outputs") => StateSource::MeasuredOutputs,
        Some("plant_state") => StateSource::PlantState,
        Some(other) => {
            return Err(ScenarioError::invalid(
                "controller.state_source",
                format!("`{other}` is not accepted"),
                "measured_outputs, plant_state",
            ));
        }
    };
    let optimiser = match section.optimiser.as_deref() {
        None | Some("genetic") => Optimiser::Genetic,
        Some("grid") => Optimiser::Grid {
            points: count(
                section.grid_points,
                DEFAULT_GRID_POINTS,
                "grid_points",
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
        prediction_horizon: count(
            section.prediction_horizon,
            20,
            "prediction_horizon",
            "p ≥ 1",
        )?,
        parametrization,
        ga,
        input_priority,
        output_penalty: section.output_penalty,
        compensation: section.compensation,
        state_source,
        optimiser,
        grid_comparison: section
            .grid_comparison_points
            .map(|p| count(Some(p), 0, "grid_comparison_points", "at least 2"))
            .transpose()?,
    };
    let controller = LmgaController::new(
        context.model.clone_box(),
        context.bounds.clone(),
        &priorities,
        settings,
    )
    .map_err(from_control_error)?
    .with_name(kind);
    Ok(BuiltController {
        annotations: annotations(&priorities, context),
        controller: Box::new(controller),
    })
}
