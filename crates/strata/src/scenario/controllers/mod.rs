//! Builds the controller named by `[controller] kind = "..."`; one file per kind. The
//! controller table holds the algorithm's keys only: the problem is `[problem]` and
//! `[bounds]`, the estimator `[estimator]`.

mod epsac;
mod hold;
mod lmga;
mod nmpc;
mod schedule;

use std::collections::BTreeMap;

use super::error::Problems;
use super::{BuildContext, BuiltController, ScenarioError, limits, names, tables};
use crate::control::{EpsacSettings, LmgaSettings, NmpcSettings, TrackingQpSettings};
use crate::error::ControlError;
use crate::model::ModelInfo;
use crate::problem::{Bounds, ControlProblem};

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

/// A parsed `[controller]`: the kind and its settings, before the controller is built.
#[derive(Debug, Clone)]
pub(crate) enum ControllerSpec {
    /// `hold`: the held input (`None`: the initial input).
    Hold(Option<Vec<f64>>),
    /// `schedule`: the points `(t, u)`.
    Schedule(Vec<(f64, Vec<f64>)>),
    /// `lmga` or `psmga` (`kind`).
    Lmga {
        /// `lmga` or `psmga`.
        kind: &'static str,
        /// The GA controller's settings.
        settings: LmgaSettings,
    },
    /// `epsac`.
    Epsac(EpsacSettings),
    /// `nmpc`.
    Nmpc(NmpcSettings),
}

/// What the settings of a controller are read against: the model's signals, and, when they
/// could be read, the bounds (the default input scales) and the number of decisions per input
/// of the problem's plan.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SettingsContext<'a> {
    /// The controller's model.
    pub info: &'a ModelInfo,
    /// The bounds of `[bounds]`.
    pub bounds: Option<&'a Bounds>,
    /// Decisions per input of the plan of `[problem]`.
    pub moves: Option<usize>,
}

impl ControllerSpec {
    /// Model predictions per step, for the work estimate of a run whose plan has `decisions`
    /// decision variables: each kind's own count (hold and schedule: the one model step of
    /// their estimator).
    pub fn work_estimate(&self, decisions: usize) -> u64 {
        match self {
            Self::Hold(_) | Self::Schedule(_) => 1,
            Self::Lmga { settings, .. } => settings.work_estimate(decisions),
            Self::Epsac(settings) => settings.work_estimate(decisions),
            Self::Nmpc(settings) => settings.work_estimate(decisions),
        }
    }

    /// `epsac` or `nmpc`: the tracking controllers.
    pub fn is_tracking(&self) -> Option<&'static str> {
        match self {
            Self::Epsac(_) => Some("epsac"),
            Self::Nmpc(_) => Some("nmpc"),
            _ => None,
        }
    }

    /// Builds the controller.
    pub fn build(&self, context: &BuildContext<'_>) -> Result<BuiltController, ScenarioError> {
        match self {
            Self::Hold(input) => hold::build(input.as_deref(), context),
            Self::Schedule(points) => schedule::build(points, context),
            Self::Lmga { kind, settings } => lmga::build(settings, context, kind),
            Self::Epsac(settings) => epsac::build(settings, context),
            Self::Nmpc(settings) => nmpc::build(settings, context),
        }
    }
}

/// `controller.input_scaling` of EPSAC and NMPC, `{ name = s }`, replaced in `table` by one
/// scale per input in input order, NaN for an input left out (its default, filled in by
/// [`fill_input_scaling`]); removed when empty.
fn resolve_input_scaling(table: &mut toml::Table, info: &ModelInfo, problems: &mut Problems) {
    let Some(value) = table.remove("input_scaling") else {
        return;
    };
    let field = "controller.input_scaling";
    let given: BTreeMap<String, f64> = match value.try_into() {
        Ok(given) => given,
        Err(e) => {
            let message = super::limits::plain(e.to_string().trim_end());
            problems.push(ScenarioError::invalid(
                field,
                message,
                "{ input = scale } per input",
            ));
            return;
        }
    };
    if given.is_empty() {
        return;
    }
    if let Some(scales) = problems.keep(names::partial(&info.inputs, &given, field, f64::NAN)) {
        let array = scales.into_iter().map(toml::Value::Float).collect();
        table.insert("input_scaling".into(), toml::Value::Array(array));
    }
}

/// The inputs left out of `input_scaling` (NaN) given their default: the width of their
/// bounds where finite, else 1.
fn fill_input_scaling(tracking: &mut TrackingQpSettings, bounds: &Bounds) {
    if tracking.input_scaling.is_empty() {
        return;
    }
    let defaults = crate::solve::input_scales(&[], bounds);
    for (s, d) in tracking.input_scaling.iter_mut().zip(defaults) {
        if s.is_nan() {
            *s = d;
        }
    }
}

/// `value` of `field` within `limit`, or the limit's error kept in `problems`.
fn limited(value: usize, limit: usize, field: &str, problems: &mut Problems) {
    let _ = problems.keep(limits::at_most(value, limit, field));
}

/// What an unknown key of a `kind` controller accepts: the keys of its settings.
fn accepted_keys(kind: &str, keys: &[&[&str]]) -> String {
    format!(
        "the keys of a `{kind}` controller: {} (see docs/problem.md)",
        tables::key_list(keys)
    )
}

/// A settings struct's problems (its `problems()`) as scenario errors, kept in `problems`.
fn keep_control_errors(errors: Vec<ControlError>, problems: &mut Problems) {
    for error in errors {
        problems.push(control_error(error));
    }
}

/// Parses `[controller]` into its kind and settings, every error of the table kept in
/// `problems` (`None` when the kind is missing or unknown).
pub(crate) fn parse(
    table: &toml::Table,
    context: &SettingsContext<'_>,
    problems: &mut Problems,
) -> Option<ControllerSpec> {
    let kind = match table.get("kind") {
        Some(toml::Value::String(kind)) => kind.as_str(),
        Some(other) => {
            problems.push(ScenarioError::invalid(
                "controller.kind",
                format!("{other} is not a string"),
                KINDS.join(", "),
            ));
            return None;
        }
        None => {
            problems.push(ScenarioError::invalid(
                "controller.kind",
                "missing",
                KINDS.join(", "),
            ));
            return None;
        }
    };
    let Some(kind) = KINDS.iter().copied().find(|k| *k == kind) else {
        problems.push(ScenarioError::invalid(
            "controller.kind",
            format!("unknown controller `{kind}`"),
            KINDS.join(", "),
        ));
        return None;
    };
    let mut table = table.clone();
    for (key, now) in MOVED {
        if table.remove(*key).is_some() {
            problems.push(ScenarioError::invalid(
                format!("controller.{key}"),
                "this key is no longer part of [controller]",
                format!("it moved to {now} (see docs/problem.md)"),
            ));
        }
    }
    let rest = problems.keep(settings_for(&table, kind))?;
    Some(match kind {
        "hold" => ControllerSpec::Hold(hold::parse(&rest, context, problems)),
        "schedule" => ControllerSpec::Schedule(schedule::parse(&rest, context, problems)),
        "epsac" => ControllerSpec::Epsac(epsac::parse(&rest, context, problems)),
        "nmpc" => ControllerSpec::Nmpc(nmpc::parse(&rest, context, problems)),
        _ => ControllerSpec::Lmga {
            kind,
            settings: lmga::parse(&rest, context, kind, problems),
        },
    })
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
                "in_level_rule",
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
        ControlError::InvalidSettings { problems } => {
            ScenarioError::from_errors(problems.into_iter().map(control_error).collect())
                .unwrap_or_else(|| {
                    ScenarioError::invalid("controller", "invalid", "settings matching the model")
                })
        }
        other => ScenarioError::invalid(
            "controller",
            other.to_string(),
            "settings matching the model",
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Signal;

    fn spec(text: &str) -> ControllerSpec {
        let info = ModelInfo {
            name: "two_inputs".into(),
            states: vec![Signal::new("x", "", "")],
            inputs: vec![Signal::new("u", "", ""), Signal::new("v", "", "")],
            outputs: vec![Signal::new("y", "", "")],
            seconds_per_time_unit: 1.0,
        };
        let context = SettingsContext {
            info: &info,
            bounds: None,
            moves: None,
        };
        let table: toml::Table = toml::from_str(text).expect("toml");
        let mut problems = Problems::default();
        let spec = parse(&table, &context, &mut problems);
        problems.into_result().expect("valid settings");
        spec.expect("a kind")
    }

    #[test]
    fn each_kind_counts_its_own_work() {
        let decisions = 4;
        let work = |text: &str| spec(text).work_estimate(decisions);
        assert_eq!(work("kind = \"hold\""), 1);
        assert_eq!(
            work("kind = \"schedule\"\npoints = [{ t = 0.0, input = { u = 1.0, v = 2.0 } }]"),
            1
        );
        // M·(1 + G) evaluations; prioritised inputs run the GA once per input.
        assert_eq!(
            work("kind = \"lmga\"\npopulation = 10\ngenerations = 20"),
            210
        );
        assert_eq!(
            work("kind = \"psmga\"\npopulation = 10\ngenerations = 20"),
            210
        );
        assert_eq!(
            work(
                "kind = \"lmga\"\npopulation = 10\ngenerations = 20\ninput_priority = [\"v\", \"u\"]"
            ),
            420
        );
        assert_eq!(
            work("kind = \"lmga\"\noptimiser = \"grid\"\ngrid_points = 101"),
            404
        );
        assert_eq!(
            work("kind = \"lmga\"\ngrid_comparison_points = 11"),
            210 + 44
        );
        // EPSAC: a base response and one per decision per iteration.
        assert_eq!(work("kind = \"epsac\"\nmax_iterations = 3"), 3 * 5);
        // NMPC: the SQP's iterations, or PANOC's (a cost and its gradient each).
        assert_eq!(work("kind = \"nmpc\"\nmax_iterations = 3"), 3 * 6);
        assert_eq!(
            work("kind = \"nmpc\"\nnlp_solver = \"panoc\"\npanoc_max_iterations = 500"),
            1000
        );
    }

    #[test]
    fn the_settings_keep_the_file_format() {
        let ControllerSpec::Nmpc(settings) = spec(
            "kind = \"nmpc\"\nmax_duration = 0.5\nqp_backend = \"clarabel\"\ntolerance = 1e-3\n\
             input_scaling = { v = 2.0 }",
        ) else {
            panic!("nmpc")
        };
        assert_eq!(
            settings.tracking.max_duration,
            Some(std::time::Duration::from_millis(500))
        );
        assert_eq!(
            settings.tracking.qp_backend,
            crate::solve::qp::QpBackend::Clarabel
        );
        // Without the bounds, an input left out keeps NaN until its default is known.
        assert!(settings.tracking.input_scaling[0].is_nan());
        assert!((settings.tracking.input_scaling[1] - 2.0).abs() < 1e-15);
        assert!((settings.tolerance - 1e-3).abs() < 1e-18);
        let ControllerSpec::Lmga { settings, .. } = spec(
            "kind = \"lmga\"\nmutation_variance = { u = 4.0, v = 1.0 }\noptimiser = \"grid\"\n\
             grid_points = 11\ninput_priority = [\"v\", \"u\"]\nseed = 3",
        ) else {
            panic!("lmga")
        };
        assert_eq!(settings.ga.mutation_variance, [4.0, 1.0]);
        assert_eq!(settings.ga.seed, 3);
        assert_eq!(
            settings.optimiser,
            crate::control::lmga::Optimiser::Grid { points: 11 }
        );
        assert_eq!(
            settings.input_priority,
            crate::control::lmga::InputPriority::Ordered(vec![1, 0])
        );
    }
}
