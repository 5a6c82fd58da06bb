//! Validates a parsed scenario and builds the simulation and the controller.

use std::collections::BTreeMap;

use super::bounds::{intervals, output_bounds};
use super::file::{ParameterValue, ScenarioFile};
use super::{BuildContext, ScenarioError, controllers, estimator, names, problem};
use crate::control::Controller;
use crate::figure::{Annotation, Figure};
use crate::model::{DiscreteModel, Integrator, Parameter};
use crate::plants::{PlantKind, PlantSpec};
use crate::problem::{Bounds, ControlProblem, OutputLimit};
use crate::sim::{Event, EventAction, MeasurementNoise, SimOutcome, Simulation};

/// Longest accepted run, in samples (a typo in `duration` must not allocate gigabytes).
const MAX_STEPS: usize = 10_000_000;

/// A parsed scenario file, not yet validated against the plant.
#[derive(Debug, Clone)]
pub struct Scenario {
    file: String,
    raw: ScenarioFile,
}

/// A validated scenario: the loop to simulate and its controller.
#[derive(Debug)]
pub struct BuiltScenario {
    /// Scenario name.
    pub name: String,
    /// Scenario description.
    pub description: String,
    /// The closed loop.
    pub simulation: Simulation,
    /// The controller.
    pub controller: Box<dyn Controller>,
    /// Lines for the plots (goal bands, setpoints).
    pub annotations: Vec<Annotation>,
    /// The problem's bounds.
    pub bounds: Bounds,
    /// Hard or soft, per output.
    pub output_limits: Vec<OutputLimit>,
}

impl BuiltScenario {
    /// Runs the loop; `progress(done, total)` after every sample.
    pub fn run(&mut self, progress: &mut dyn FnMut(usize, usize)) -> SimOutcome {
        self.simulation
            .run_with_progress(self.controller.as_mut(), progress)
    }

    /// The standard figure of a run of this scenario.
    pub fn figure(&self, name: &str, outcome: &SimOutcome) -> Figure {
        Figure::standard(
            name,
            &self.name,
            outcome.trajectory.clone(),
            &self.bounds,
            &self.annotations,
        )
    }
}

fn parameter_value(
    parameters: &[Parameter],
    name: &str,
    value: &ParameterValue,
    field: &str,
) -> Result<f64, ScenarioError> {
    let accepted_names = || {
        parameters
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Some(parameter) = parameters.iter().find(|p| p.name == name) else {
        return Err(ScenarioError::invalid(
            field,
            format!("no parameter called `{name}`"),
            accepted_names(),
        ));
    };
    match value {
        ParameterValue::Number(v) => Ok(*v),
        ParameterValue::Text(text) => {
            let extreme = |sign: f64| {
                parameter
                    .uncertainty
                    .map(|d| parameter.nominal + sign * d)
                    .ok_or_else(|| {
                        ScenarioError::invalid(
                            field,
                            format!("`{name}` has no published uncertainty, so \"{text}\" has no meaning"),
                            "a number",
                        )
                    })
            };
            match text.as_str() {
                "nominal" => Ok(parameter.nominal),
                "+" => extreme(1.0),
                "-" | "−" => extreme(-1.0),
                _ => Err(ScenarioError::invalid(
                    field,
                    format!("\"{text}\" is not a parameter value"),
                    "a number, \"nominal\", or \"+\" / \"-\" (ends of the published uncertainty)",
                )),
            }
        }
    }
}

fn resolve_parameters(
    kind: PlantKind,
    table: &BTreeMap<String, ParameterValue>,
    section: &str,
) -> Result<Vec<(String, f64)>, ScenarioError> {
    let defaults = kind.parameters();
    table
        .iter()
        .map(|(name, value)| {
            let field = format!("{section}.{name}");
            parameter_value(&defaults, name, value, &field).map(|v| (name.clone(), v))
        })
        .collect()
}

fn substeps(value: Option<i64>, field: &str) -> Result<usize, ScenarioError> {
    match value {
        None => Ok(4),
        Some(n) if (1..=100_000).contains(&n) => Ok(n as usize),
        Some(n) => Err(ScenarioError::invalid(
            field,
            format!("{n} substeps"),
            "an integer from 1 to 100000",
        )),
    }
}

fn integrator(value: &Option<String>, field: &str) -> Result<Integrator, ScenarioError> {
    match value {
        None => Ok(Integrator::Rk4),
        Some(name) => Integrator::from_name(name).ok_or_else(|| {
            ScenarioError::invalid(field, format!("unknown integrator `{name}`"), "rk4, euler")
        }),
    }
}

fn build_model(spec: &PlantSpec, field: &str) -> Result<Box<dyn DiscreteModel>, ScenarioError> {
    spec.build().map_err(|e| {
        ScenarioError::invalid(
            field,
            e.to_string(),
            "see the plant's parameters with `strata plants`",
        )
    })
}

impl Scenario {
    /// Parses TOML text; `file` names the source in messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let raw: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            message: e.to_string().trim_end().to_string(),
        })?;
        Ok(Self {
            file: file.to_string(),
            raw,
        })
    }

    /// Scenario name.
    pub fn name(&self) -> &str {
        &self.raw.name
    }

    /// Validates everything and builds the loop and the controller.
    pub fn build(&self) -> Result<BuiltScenario, ScenarioError> {
        let raw = &self.raw;
        let kind = PlantKind::from_name(&raw.plant.kind).ok_or_else(|| {
            ScenarioError::invalid(
                "plant.kind",
                format!("unknown plant `{}`", raw.plant.kind),
                PlantKind::ALL.map(|k| k.name()).join(", "),
            )
        })?;
        if let Some(ts) = raw.plant.sample_time
            && !(ts.is_finite() && ts > 0.0)
        {
            return Err(ScenarioError::invalid(
                "plant.sample_time",
                format!("{ts} s"),
                "a finite number of seconds > 0",
            ));
        }
        let plant_spec = PlantSpec {
            kind,
            parameters: resolve_parameters(kind, &raw.plant.parameters, "plant.parameters")?,
            sample_time: raw.plant.sample_time,
            substeps: substeps(raw.plant.substeps, "plant.substeps")?,
            integrator: integrator(&raw.plant.integrator, "plant.integrator")?,
        };
        let plant = build_model(&plant_spec, "plant")?;
        let model_spec = match &raw.model {
            None => PlantSpec {
                substeps: 4,
                ..plant_spec.clone()
            },
            Some(section) => PlantSpec {
                kind,
                parameters: resolve_parameters(kind, &section.parameters, "model.parameters")?,
                sample_time: raw.plant.sample_time,
                substeps: substeps(section.substeps, "model.substeps")?,
                integrator: integrator(&section.integrator, "model.integrator")?,
            },
        };
        let model = build_model(&model_spec, "model")?;
        let info = plant.info().clone();
        let ts = plant.sample_time();
        if !(raw.duration.is_finite() && raw.duration > 0.0) {
            return Err(ScenarioError::invalid(
                "duration",
                format!("{} s", raw.duration),
                "a finite number of seconds > 0",
            ));
        }
        let steps = (raw.duration / ts).round();
        if !(1.0..=MAX_STEPS as f64).contains(&steps) {
            return Err(ScenarioError::invalid(
                "duration",
                format!("{} s is {steps} samples of {ts} s", raw.duration),
                format!("from one sample to {MAX_STEPS} samples"),
            ));
        }
        let initial_state = names::complete(&info.states, &raw.initial.state, "initial.state")?;
        let initial_input = names::complete(&info.inputs, &raw.initial.input, "initial.input")?;
        let initial_reference = names::partial(
            &info.outputs,
            &raw.initial.reference,
            "initial.reference",
            f64::NAN,
        )?;
        let (output, output_limits) = output_bounds(&info.outputs, &raw.bounds.output)?;
        let bounds = Bounds {
            input: intervals(&info.inputs, &raw.bounds.input, "bounds.input")?,
            input_rate: intervals(&info.inputs, &raw.bounds.input_rate, "bounds.input_rate")?,
            output,
        };
        bounds.validate(&info).map_err(|e| match e {
            crate::error::ModelError::InvalidSetting {
                field,
                value,
                accepted,
            } => ScenarioError::invalid(field, format!("{value} is not accepted"), accepted),
            other => ScenarioError::invalid("bounds", other.to_string(), "one interval per signal"),
        })?;
        let noise = match &raw.noise {
            None => None,
            Some(section) => {
                let std = names::partial(&info.outputs, &section.std, "noise.std", 0.0)?;
                if let Some((i, s)) = std.iter().enumerate().find(|(_, s)| **s < 0.0) {
                    return Err(ScenarioError::invalid(
                        format!("noise.std.{}", info.outputs[i].name),
                        format!("{s}"),
                        "a standard deviation ≥ 0",
                    ));
                }
                Some(MeasurementNoise {
                    standard_deviation: std,
                    seed: section.seed,
                })
            }
        };
        let mut events = Vec::new();
        let mut scratch = plant.clone();
        let mut order: Vec<usize> = (0..raw.events.len()).collect();
        order.sort_by(|&a, &b| raw.events[a].t.total_cmp(&raw.events[b].t));
        for &e in &order {
            let section = &raw.events[e];
            let field = format!("events[{e}]");
            if !(section.t.is_finite() && section.t >= 0.0) {
                return Err(ScenarioError::invalid(
                    format!("{field}.t"),
                    format!("{} s", section.t),
                    "a finite time ≥ 0 in seconds",
                ));
            }
            for (name, &value) in &section.reference {
                let output = names::index(&info.outputs, name, &format!("{field}.reference"))?;
                if !value.is_finite() {
                    return Err(ScenarioError::invalid(
                        format!("{field}.reference.{name}"),
                        format!("{value}"),
                        "a finite number",
                    ));
                }
                events.push(Event {
                    time: section.t,
                    action: EventAction::SetReference { output, value },
                });
            }
            let defaults = kind.parameters();
            for (name, value) in &section.plant {
                let f = format!("{field}.plant.{name}");
                let value = parameter_value(&defaults, name, value, &f)?;
                scratch.set_parameter(name, value).map_err(|err| {
                    ScenarioError::invalid(&f, err.to_string(), "see `strata plants`")
                })?;
                events.push(Event {
                    time: section.t,
                    action: EventAction::SetPlantParameter {
                        name: name.clone(),
                        value,
                        measured: section.measured,
                    },
                });
            }
        }
        let mut simulation = Simulation::new(plant, initial_state, initial_input, steps as usize)
            .map_err(|e| ScenarioError::invalid("initial", e.to_string(), "finite initial values"))?
            .with_references(
                &initial_reference
                    .iter()
                    .map(|r| r.is_finite().then_some(*r))
                    .collect::<Vec<_>>(),
            )
            .map_err(|e| {
                ScenarioError::invalid("initial.reference", e.to_string(), "one per output")
            })?
            .with_events(events);
        if let Some(noise) = noise {
            simulation = simulation.with_noise(noise).map_err(|e| {
                ScenarioError::invalid("noise.std", e.to_string(), "one per output")
            })?;
        }
        let spec = match &raw.problem {
            None => None,
            Some(table) => Some(problem::parse(table, model.info())?),
        };
        let control_problem = match &spec {
            None => None,
            Some(spec) => {
                let mut p = ControlProblem::new(model.clone_box(), spec.objective.clone());
                p.horizon = spec.horizon;
                p.parametrization = spec.parametrization.clone();
                p.bounds = bounds.clone();
                p.output_limits = output_limits.clone();
                Some(p)
            }
        };
        let estimator = match &raw.estimator {
            None => None,
            Some(table) => {
                Some(estimator::parse(table)?.build(model.as_ref(), simulation.initial_state())?)
            }
        };
        let context = BuildContext {
            file: &self.file,
            model: model.as_ref(),
            bounds: &bounds,
            problem: control_problem.as_ref(),
            estimator: estimator.as_deref(),
            initial_state: simulation.initial_state(),
            initial_input: simulation.initial_input(),
            initial_reference: simulation.initial_reference(),
        };
        let built = controllers::build(&raw.controller, &context)?;
        let mut annotations = built.annotations;
        if let Some(spec) = spec {
            annotations.extend(spec.annotations);
        }
        Ok(BuiltScenario {
            name: raw.name.clone(),
            description: raw.description.clone(),
            simulation,
            controller: built.controller,
            annotations,
            bounds,
            output_limits,
        })
    }
}
