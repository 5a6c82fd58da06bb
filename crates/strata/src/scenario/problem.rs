//! `[problem]`: the horizons, the input parametrisation and the objective — tracking
//! (`[problem.tracking]`) or prioritised goals (`[[problem.levels]]`) — shared by every
//! controller kind.
//!
//! ```toml
//! [problem]
//! prediction_horizon = 20          # N2 (the chapter's p), samples
//! control_horizon = 1              # Nu, free moves per input (control_horizon plans)
//! first_sample = 1                 # N1
//! parametrization = "stair_like"   # stair_like | control_horizon (default: stair_like when
//! stair_constant = 0.85            # stair_constant is given, else control_horizon)
//! # block = 2                      # control_horizon: each move held for b samples
//! # in_level_rule = "weighted_objective"   # psmga: or "weighted_fitness"
//! # weight_exponent = 1.0          # in-level weights enter as ω^γ
//! [[problem.levels]]               # prioritised goals, highest level first …
//! goals = [{ name = "g1", output = "y1", range = [40.0, 60.0] }]
//! # [problem.tracking]             # … or the tracking objective
//! # output_weights = { c_B = 1.0 } # γ (outputs not listed: 1); move_weights = { u = 0.01 } λ
//! ```

use std::collections::BTreeMap;

use serde::Deserialize;

use super::annotations::goal_annotations;
use super::pair::Pair;
use super::tables::{PerInput, per_input};
use super::{ScenarioError, limits, names};
use crate::figure::Annotation;
use crate::model::{ModelInfo, Signal};
use crate::parametrize::{ControlHorizon, Parametrization, StairLike};
use crate::problem::{
    ExtremumSense, Goal, GoalKind, GoalSignal, Horizon, InLevelRule, Interval, Objective,
    Priorities, PriorityLevel, ResidualOrder, Setpoint, Tracking, WeightedGoal,
};

/// Default smoothing α of setpoint goals (SPEC A.4).
const DEFAULT_SMOOTHING: f64 = 0.95;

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
    range: Option<Pair>,
    setpoint: Option<SetpointValue>,
    smoothing: Option<f64>,
    tolerance: Option<f64>,
    extremum: Option<String>,
    threshold: Option<f64>,
    #[serde(default = "one")]
    weight: f64,
    #[serde(default)]
    critical: bool,
    order: Option<i64>,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LevelSection {
    goals: Vec<GoalSection>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TrackingSection {
    #[serde(default)]
    output_weights: BTreeMap<String, f64>,
    #[serde(default)]
    move_weights: BTreeMap<String, f64>,
    #[serde(default)]
    input_weights: BTreeMap<String, f64>,
    #[serde(default)]
    input_reference: BTreeMap<String, f64>,
    #[serde(default)]
    terminal_weights: BTreeMap<String, f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProblemSection {
    prediction_horizon: Option<i64>,
    control_horizon: Option<i64>,
    first_sample: Option<i64>,
    parametrization: Option<String>,
    stair_constant: Option<PerInput>,
    block: Option<i64>,
    in_level_rule: Option<String>,
    weight_exponent: Option<f64>,
    levels: Option<Vec<LevelSection>>,
    tracking: Option<TrackingSection>,
}

/// The parsed `[problem]`: everything of a [`ControlProblem`](crate::problem::ControlProblem)
/// but the model and the bounds, and the plot lines of its goals.
#[derive(Debug, Clone)]
pub(crate) struct ProblemSpec {
    pub horizon: Horizon,
    pub parametrization: Parametrization,
    pub objective: Objective,
    pub annotations: Vec<Annotation>,
}

/// An integer key `problem.NAME`, `min` ≤ value ≤ `max`.
fn count(
    value: Option<i64>,
    default: usize,
    field: &str,
    (min, max): (i64, usize),
    accepted: &str,
) -> Result<usize, ScenarioError> {
    match value {
        None => Ok(default),
        Some(v) if v >= min => match usize::try_from(v) {
            Ok(v) if v <= max => Ok(v),
            _ => Err(ScenarioError::invalid(
                format!("problem.{field}"),
                format!("{v} is above the limit of {max}"),
                format!("{accepted}, at most {max} (see Limits in docs/problem.md)"),
            )),
        },
        Some(v) => Err(ScenarioError::invalid(
            format!("problem.{field}"),
            format!("{v} is not accepted"),
            accepted,
        )),
    }
}

/// Parses `[problem]` for a model with `info`.
pub(crate) fn parse(table: &toml::Table, info: &ModelInfo) -> Result<ProblemSpec, ScenarioError> {
    let section: ProblemSection = super::tables::parse_table(
        table,
        "problem",
        "the keys of [problem] (see docs/problem.md)",
    )?;
    let horizon = Horizon {
        first_sample: count(
            section.first_sample,
            1,
            "first_sample",
            (1, limits::MAX_PREDICTION_HORIZON),
            "an integer N1 ≥ 1",
        )?,
        prediction: count(
            section.prediction_horizon,
            10,
            "prediction_horizon",
            (1, limits::MAX_PREDICTION_HORIZON),
            "an integer N2 ≥ 1",
        )?,
        control: count(
            section.control_horizon,
            1,
            "control_horizon",
            (1, limits::MAX_CONTROL_HORIZON),
            "an integer Nu ≥ 1",
        )?,
    };
    let kind = match (section.parametrization.as_deref(), &section.stair_constant) {
        (Some(name), _) => name.to_string(),
        (None, Some(_)) => "stair_like".into(),
        (None, None) => "control_horizon".into(),
    };
    let parametrization = match kind.as_str() {
        "stair_like" => {
            if section.control_horizon.is_some() {
                return Err(ScenarioError::invalid(
                    "problem.control_horizon",
                    "the stair-like plan has one decision per input; Nu has no effect on it",
                    "control_horizon together with parametrization = \"control_horizon\"",
                ));
            }
            if section.block.is_some() {
                return Err(ScenarioError::invalid(
                    "problem.block",
                    "move blocking applies to the control_horizon parametrisation",
                    "block together with parametrization = \"control_horizon\"",
                ));
            }
            Parametrization::StairLike(StairLike {
                stair_constant: per_input(
                    section.stair_constant,
                    vec![0.85],
                    &info.inputs,
                    "problem.stair_constant",
                )?,
            })
        }
        "control_horizon" => {
            if section.stair_constant.is_some() {
                return Err(ScenarioError::invalid(
                    "problem.stair_constant",
                    "the stair constant applies to the stair_like parametrisation",
                    "stair_constant together with parametrization = \"stair_like\"",
                ));
            }
            Parametrization::ControlHorizon(ControlHorizon {
                block: count(
                    section.block,
                    1,
                    "block",
                    (1, horizon.prediction),
                    "an integer b ≥ 1 (samples each move is held), b ≤ N2",
                )?,
            })
        }
        other => {
            return Err(ScenarioError::invalid(
                "problem.parametrization",
                format!("`{other}` is not a parametrisation"),
                "stair_like, control_horizon",
            ));
        }
    };
    let (objective, annotations) = match (section.levels, section.tracking) {
        (Some(_), Some(_)) => {
            return Err(ScenarioError::invalid(
                "problem.tracking",
                "both [problem.tracking] and [[problem.levels]] are given",
                "one objective: [problem.tracking] or [[problem.levels]]",
            ));
        }
        (None, None) => {
            return Err(ScenarioError::invalid(
                "problem",
                "no objective",
                "[problem.tracking] (track the references) or [[problem.levels]] (prioritised goals)",
            ));
        }
        (Some(levels), None) => {
            let priorities =
                priorities(levels, section.in_level_rule, section.weight_exponent, info)?;
            let annotations = goal_annotations(&priorities, info);
            (Objective::Prioritised(priorities), annotations)
        }
        (None, Some(tracking)) => {
            for (key, given) in [
                ("in_level_rule", section.in_level_rule.is_some()),
                ("weight_exponent", section.weight_exponent.is_some()),
            ] {
                if given {
                    return Err(ScenarioError::invalid(
                        format!("problem.{key}"),
                        "applies to priority levels only",
                        "no in-level key with [problem.tracking]",
                    ));
                }
            }
            (
                Objective::Tracking(self::tracking(&tracking, info)?),
                Vec::new(),
            )
        }
    };
    Ok(ProblemSpec {
        horizon,
        parametrization,
        objective,
        annotations,
    })
}

fn tracking(section: &TrackingSection, info: &ModelInfo) -> Result<Tracking, ScenarioError> {
    let f = "problem.tracking";
    let optional = |table: &BTreeMap<String, f64>, signals: &[Signal], key: &str, default: f64| {
        if table.is_empty() {
            Ok(Vec::new())
        } else {
            names::partial(signals, table, &format!("{f}.{key}"), default)
        }
    };
    Ok(Tracking {
        output_weights: names::partial(
            &info.outputs,
            &section.output_weights,
            &format!("{f}.output_weights"),
            1.0,
        )?,
        move_weights: names::partial(
            &info.inputs,
            &section.move_weights,
            &format!("{f}.move_weights"),
            0.0,
        )?,
        input_weights: optional(&section.input_weights, &info.inputs, "input_weights", 0.0)?,
        input_reference: optional(
            &section.input_reference,
            &info.inputs,
            "input_reference",
            f64::NAN,
        )?,
        terminal_weights: optional(
            &section.terminal_weights,
            &info.outputs,
            "terminal_weights",
            0.0,
        )?,
    })
}

fn priorities(
    levels: Vec<LevelSection>,
    rule: Option<String>,
    weight_exponent: Option<f64>,
    info: &ModelInfo,
) -> Result<Priorities, ScenarioError> {
    let mut out = Vec::with_capacity(levels.len());
    let mut names: Vec<(String, String)> = Vec::new();
    for (l, level) in levels.iter().enumerate() {
        let mut goals = Vec::with_capacity(level.goals.len());
        for (g, s) in level.goals.iter().enumerate() {
            let field = format!("problem.levels[{l}].goals[{g}]");
            let parsed = goal(s, &field, info)?;
            if let Some((_, first)) = names.iter().find(|(n, _)| *n == parsed.name) {
                return Err(ScenarioError::invalid(
                    format!("{field}.name"),
                    format!("`{}` is also the name of {first}", parsed.name),
                    "a name per goal (the report and the figures tell goals apart by it)",
                ));
            }
            names.push((parsed.name.clone(), field.clone()));
            goals.push(WeightedGoal {
                goal: parsed,
                weight: s.weight,
                critical: s.critical,
            });
        }
        out.push(PriorityLevel { goals });
    }
    let rule = match rule.as_deref() {
        None => InLevelRule::default(),
        Some(name) => InLevelRule::from_name(name).ok_or_else(|| {
            ScenarioError::invalid(
                "problem.in_level_rule",
                format!("`{name}` is not a rule"),
                "weighted_objective, weighted_fitness",
            )
        })?,
    };
    Ok(Priorities {
        levels: out,
        rule,
        weight_exponent: weight_exponent.unwrap_or(1.0),
    })
}

fn goal(section: &GoalSection, field: &str, info: &ModelInfo) -> Result<Goal, ScenarioError> {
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
    if let Some(tolerance) = section.tolerance {
        if section.setpoint.is_none() {
            return Err(ScenarioError::invalid(
                format!("{field}.tolerance"),
                "only setpoint goals have a tolerance (a range goal is met inside its range)",
                "tolerance together with setpoint",
            ));
        }
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(ScenarioError::invalid(
                format!("{field}.tolerance"),
                format!("{tolerance} is not accepted"),
                "a finite tolerance ≥ 0 in the signal's units (0 or absent: met only exactly)",
            ));
        }
    }
    if section.threshold.is_some() && section.extremum.is_none() {
        return Err(ScenarioError::invalid(
            format!("{field}.threshold"),
            "only extremum goals have a threshold",
            "threshold together with extremum",
        ));
    }
    let kind = if let Some(Pair([low, high])) = section.range {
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
            tolerance: section.tolerance.unwrap_or(0.0),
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
    let extremum = matches!(kind, GoalKind::Extremum { .. });
    let order = match section.order {
        None | Some(2) if !extremum => ResidualOrder::Squared,
        None | Some(1) => ResidualOrder::Linear,
        Some(other) => {
            return Err(ScenarioError::invalid(
                format!("{field}.order"),
                other.to_string(),
                if extremum {
                    "1 (an extremum goal's cost is linear)"
                } else {
                    "2 (J = Σ r², the default) or 1 (J = Σ |r|, the ℓ1 form)"
                },
            ));
        }
    };
    Ok(Goal {
        name: section.name.clone().unwrap_or_else(|| field.to_string()),
        signal,
        kind,
        order,
    })
}
