//! Validates a parsed scenario and builds the simulation and the controller.

use super::bounds::{intervals, output_bounds};
use super::file::ScenarioFile;
use super::limits::MAX_STEPS;
use super::plant::PlantModels;
use super::{BuildContext, ScenarioError, controllers, estimator, limits, names, problem};
use crate::control::Controller;
use crate::figure::EventMarker;
use crate::figure::{Annotation, Figure};
use crate::model::DiscreteModel;
use crate::problem::{Bounds, ControlProblem, OutputLimit};
use crate::sim::{Event, EventAction, MeasurementNoise, SimOutcome, Simulation};

/// A parsed scenario file, not yet validated against the plant.
#[derive(Debug, Clone)]
pub struct Scenario {
    file: String,
    text: String,
    raw: ScenarioFile,
    allow_large: bool,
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
    /// The control problem of `[problem]`, when the file has one.
    pub problem: Option<ControlProblem>,
    /// Things the file says that will not happen as written (an event after the end of the
    /// run), for the caller to show; the run is valid all the same.
    pub warnings: Vec<String>,
}

impl BuiltScenario {
    /// Runs the loop; `progress(done, total)` after every sample.
    pub fn run(&mut self, progress: &mut dyn FnMut(usize, usize)) -> SimOutcome {
        self.simulation
            .run_with_progress(self.controller.as_mut(), progress)
    }

    /// The `summary.json` text of `outcome`, a run of this scenario (metrics against its
    /// bounds; `error` when the run stopped early).
    pub fn summary_json(&self, outcome: &SimOutcome) -> String {
        let summary = crate::sim::Summary::of(&outcome.trajectory, &self.bounds);
        self.summary_json_of(&summary, outcome)
    }

    /// The `summary.json` text of a run summarised by `summary` (built as the run streamed,
    /// [`SummaryBuilder`](crate::sim::SummaryBuilder)); `outcome` gives the plant and the
    /// error (its trajectory may be a reduced one).
    pub fn summary_json_of(&self, summary: &crate::sim::Summary, outcome: &SimOutcome) -> String {
        let error = outcome.error.as_ref().map(|e| e.to_string());
        crate::io::summary_json(&crate::io::RunSummary {
            scenario: &self.name,
            description: &self.description,
            controller: self.controller.name(),
            trajectory: &outcome.trajectory,
            summary,
            error: error.as_deref(),
        })
    }

    /// The standard figure of a run of this scenario.
    pub fn figure(&self, name: &str, outcome: &SimOutcome) -> Figure {
        let subtitle = if self.description.is_empty() {
            format!("controller {}", self.controller.name())
        } else {
            format!(
                "{} (controller {})",
                self.description,
                self.controller.name()
            )
        };
        Figure::standard(
            name,
            &self.name,
            outcome.trajectory.clone(),
            &self.bounds,
            &self.annotations,
        )
        .with_subtitle(subtitle)
        .with_events(self.event_markers())
    }

    /// One marker per event time after 0, its changes joined (`c_B → 0.8`; more than two
    /// parameters at once: `8 parameters changed`).
    pub fn event_markers(&self) -> Vec<EventMarker> {
        let info = self.simulation.plant().info();
        let mut markers: Vec<(f64, Vec<String>)> = Vec::new();
        for event in self.simulation.events() {
            if event.time <= 0.0 {
                continue;
            }
            let change = match &event.action {
                EventAction::SetReference { output, value } => format!(
                    "{} → {}",
                    info.outputs.get(*output).map_or("?", |s| s.name.as_str()),
                    crate::figure::compact_number(*value, 4)
                ),
                EventAction::SetPlantParameter { name, value, .. } => {
                    format!("{name} → {}", crate::figure::compact_number(*value, 4))
                }
            };
            match markers
                .iter_mut()
                .find(|(t, _)| (t - event.time).abs() < 1e-9)
            {
                Some((_, changes)) => changes.push(change),
                None => markers.push((event.time, vec![change])),
            }
        }
        markers.sort_by(|a, b| a.0.total_cmp(&b.0));
        markers
            .into_iter()
            .map(|(time, changes)| EventMarker {
                time,
                label: if changes.len() > 2 {
                    format!("{} parameters changed", changes.len())
                } else {
                    changes.join(", ")
                },
            })
            .collect()
    }
}

impl Scenario {
    /// Parses TOML text; `file` names the source in messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let raw: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::parse(text, &e))?;
        if raw.sweep.is_some() {
            return Err(ScenarioError::invalid(
                "sweep",
                "this file describes a campaign of runs",
                "`strata sweep` for a file with [sweep], or one variant written by `strata sweep --emit`",
            ));
        }
        Ok(Self {
            file: file.to_string(),
            text: text.to_string(),
            raw,
            allow_large: false,
        })
    }

    pub(super) fn raw(&self) -> &ScenarioFile {
        &self.raw
    }

    pub(super) fn text(&self) -> &str {
        &self.text
    }

    /// Scenario name.
    pub fn name(&self) -> &str {
        &self.raw.name
    }

    /// Lifts the limit on the estimated work of a run
    /// ([`MAX_WORK`](super::limits::MAX_WORK) model steps; the CLI's `--allow-large`), for a
    /// long run asked for on purpose: memory stays bounded (a run can stream its steps), the
    /// size limits stay, only the time is the user's.
    pub fn allow_large(mut self, allow: bool) -> Self {
        self.allow_large = allow;
        self
    }

    /// Validates everything and builds the loop and the controller.
    pub fn build(&self) -> Result<BuiltScenario, ScenarioError> {
        self.build_with_model(&|model| model)
    }

    /// [`build`](Self::build), with the controller's prediction model (and the estimator's,
    /// which is a copy of it) replaced by `wrap(model)`, e.g. a [`Counted`](crate::model::Counted)
    /// one; the plant is not wrapped.
    pub fn build_with_model(
        &self,
        wrap: &dyn Fn(Box<dyn DiscreteModel>) -> Box<dyn DiscreteModel>,
    ) -> Result<BuiltScenario, ScenarioError> {
        self.build_unlocated(wrap)
            .map_err(|e| e.located_in(&self.text))
    }

    fn build_unlocated(
        &self,
        wrap: &dyn Fn(Box<dyn DiscreteModel>) -> Box<dyn DiscreteModel>,
    ) -> Result<BuiltScenario, ScenarioError> {
        let raw = &self.raw;
        let PlantModels {
            plant,
            model,
            parameters,
        } = super::plant::build(&raw.plant, raw.model.as_ref(), &self.text)?;
        let model = wrap(model);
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
        // u(−1), the input the plant held before the run, outside its bounds: legitimate (a
        // plant switched off before the controller starts; do-mpc's default u(−1) = 0), but
        // worth saying, since the first move is measured from it.
        let mut warnings = Vec::new();
        for (i, (u, b)) in initial_input.iter().zip(&bounds.input).enumerate() {
            if !b.contains(*u, 0.0) {
                let name = &info.inputs[i].name;
                warnings.push(format!(
                    "initial.input.{name} = {u} is outside bounds.input.{name} = [{}, {}]: the plant held it before t = 0; the first move is measured from it",
                    b.low, b.high
                ));
            }
        }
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
        limits::at_most(
            raw.events.len(),
            limits::MAX_EVENTS,
            "events (the number of [[events]])",
        )?;
        let mut events = Vec::new();
        let mut scratch = plant.clone();
        let mut order: Vec<usize> = (0..raw.events.len()).collect();
        order.sort_by(|&a, &b| raw.events[a].t.total_cmp(&raw.events[b].t));
        let end = steps * ts;
        // What each event changes, to refuse two events changing one thing at one time.
        let mut changed: Vec<(f64, String, usize)> = Vec::new();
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
            if section.reference.is_empty() && section.plant.is_empty() {
                return Err(ScenarioError::invalid(
                    &field,
                    format!("the event at t = {} s changes nothing", section.t),
                    "reference = { output = value } and/or plant = { parameter = value }",
                ));
            }
            if section.t >= end - 1e-9 {
                warnings.push(format!(
                    "{field} at t = {} s is at or after the end of the run ({end} s): it never happens",
                    section.t
                ));
            }
            let targets = section
                .reference
                .keys()
                .map(|n| format!("reference.{n}"))
                .chain(section.plant.keys().map(|n| format!("plant.{n}")));
            for target in targets {
                if let Some((_, _, other)) = changed
                    .iter()
                    .find(|(t, what, _)| (t - section.t).abs() < 1e-9 && *what == target)
                {
                    return Err(ScenarioError::invalid(
                        format!("{field}.{target}"),
                        format!(
                            "also set by events[{other}] at the same time t = {} s (which one wins would be arbitrary)",
                            section.t
                        ),
                        "one event per change and time",
                    ));
                }
                changed.push((section.t, target, e));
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
            for (name, value) in &section.plant {
                let f = format!("{field}.plant.{name}");
                let value = parameters.value(name, value, &f)?;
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
        // The work of the run, before the controller allocates anything.
        let (horizon, decisions) = match &spec {
            None => (1, 1),
            Some(spec) => {
                let moves = match spec.parametrization {
                    crate::parametrize::Parametrization::StairLike(_) => 1,
                    crate::parametrize::Parametrization::ControlHorizon(_) => spec.horizon.control,
                };
                (
                    spec.horizon.prediction,
                    model.info().inputs.len().saturating_mul(moves),
                )
            }
        };
        if let Some(evaluations) = limits::evaluations_per_step(&raw.controller, decisions)
            && !self.allow_large
        {
            limits::check_work(steps as usize, horizon, evaluations)?;
        }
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
        // A tracking controller with nothing to track would never move the plant.
        let tracking_kind = raw
            .controller
            .get("kind")
            .and_then(|k| k.as_str())
            .filter(|k| matches!(*k, "epsac" | "nmpc"));
        let tracks = matches!(
            control_problem.as_ref().map(|p| &p.objective),
            Some(crate::problem::Objective::Tracking(_))
        );
        let referenced = simulation.initial_reference().iter().any(|r| r.is_finite())
            || simulation
                .events()
                .iter()
                .any(|e| matches!(e.action, EventAction::SetReference { .. }));
        if let Some(kind) = tracking_kind
            && tracks
            && !referenced
        {
            return Err(ScenarioError::invalid(
                "initial.reference",
                format!(
                    "no output has a reference, at t = 0 or in an event: the tracking cost of `{kind}` is empty and the plant would never be moved"
                ),
                "a reference for at least one output (initial.reference or [[events]] reference)",
            ));
        }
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
            problem: control_problem,
            warnings,
        })
    }
}
