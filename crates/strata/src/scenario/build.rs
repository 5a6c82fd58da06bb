//! Validates a parsed scenario and builds the simulation and the controller.

use super::bounds::{intervals, output_bounds};
use super::error::Problems;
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
    /// How the controller's model differs from the plant (`substeps 4 (plant 8)`, the
    /// parameters that differ), `None` when it is an exact copy (no `[model]`).
    pub model_difference: Option<String>,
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

    /// The standard figure of a run of this scenario; with the account of priority levels, a
    /// panel per level with its violation (the level's `J`; 0 where it was met, above 0 where
    /// it gave way).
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
        let figure = Figure::standard(
            name,
            &self.name,
            outcome.trajectory.clone(),
            &self.bounds,
            &self.annotations,
        )
        .with_subtitle(subtitle)
        .with_events(self.event_markers());
        let mut figure = figure;
        for (violation, _) in crate::control::LEVEL_COLUMNS {
            if outcome.trajectory.diagnostic(violation).is_none() {
                break;
            }
            figure = figure.with_diagnostic_panel(violation);
        }
        figure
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
                    crate::number::compact_number(*value, 4)
                ),
                EventAction::SetPlantParameter { name, value, .. } => {
                    format!("{name} → {}", crate::number::compact_number(*value, 4))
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
            model_difference,
        } = super::plant::build(&raw.plant, raw.model.as_ref(), &self.text)?;
        let model = wrap(model);
        let info = plant.info().clone();
        let ts = plant.sample_time();
        // Every section that can be read without the others is read, and all their errors
        // reported together.
        let mut problems = Problems::default();
        let steps = problems.keep(steps_of(raw.duration, ts));
        let initial_state = problems.keep(names::complete(
            &info.states,
            &raw.initial.state,
            "initial.state",
        ));
        let initial_input = problems.keep(names::complete(
            &info.inputs,
            &raw.initial.input,
            "initial.input",
        ));
        let initial_reference = problems.keep(names::partial(
            &info.outputs,
            &raw.initial.reference,
            "initial.reference",
            f64::NAN,
        ));
        let bounds = problems.keep(bounds_of(raw, &info));
        // u(−1), the input the plant held before the run, outside its bounds: legitimate (a
        // plant switched off before the controller starts; do-mpc's default u(−1) = 0), but
        // worth saying, since the first move is measured from it.
        let mut warnings = Vec::new();
        if let (Some(initial_input), Some((bounds, _))) = (&initial_input, &bounds) {
            for (i, (u, b)) in initial_input.iter().zip(&bounds.input).enumerate() {
                if !b.contains(*u, 0.0) {
                    let name = &info.inputs[i].name;
                    warnings.push(format!(
                        "initial.input.{name} = {u} is outside bounds.input.{name} = [{}, {}]: the plant held it before t = 0; the first move is measured from it",
                        b.low, b.high
                    ));
                }
            }
        }
        let noise = problems.keep(noise_of(raw, &info));
        let end = steps.map(|steps| steps * ts);
        let events = problems.keep(events_of(
            raw,
            plant.as_ref(),
            &parameters,
            end,
            &mut warnings,
        ));
        let spec = match &raw.problem {
            None => Some(None),
            Some(table) => problems.keep(problem::parse(table, model.info())).map(Some),
        };
        let estimator_spec = match &raw.estimator {
            None => Some(None),
            Some(table) => problems.keep(estimator::parse(table)).map(Some),
        };
        let moves = spec
            .as_ref()
            .and_then(|spec| spec.as_ref().map(moves_per_input));
        let settings_context = controllers::SettingsContext {
            info: model.info(),
            bounds: bounds.as_ref().map(|(bounds, _)| bounds),
            moves,
        };
        let controller = controllers::parse(&raw.controller, &settings_context, &mut problems);
        problems.into_result()?;
        let (
            Some(steps),
            Some(initial_state),
            Some(initial_input),
            Some(initial_reference),
            Some((bounds, output_limits)),
            Some(noise),
            Some(events),
            Some(spec),
            Some(estimator_spec),
            Some(controller),
        ) = (
            steps,
            initial_state,
            initial_input,
            initial_reference,
            bounds,
            noise,
            events,
            spec,
            estimator_spec,
            controller,
        )
        else {
            return Err(ScenarioError::invalid(
                "scenario",
                "a section could not be read",
                "a complete scenario file (see docs/problem.md)",
            ));
        };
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
        // The work of the run, before the controller allocates anything.
        let (horizon, decisions) = match &spec {
            None => (1, 1),
            Some(spec) => (
                spec.horizon.prediction,
                model
                    .info()
                    .inputs
                    .len()
                    .saturating_mul(moves_per_input(spec)),
            ),
        };
        if !self.allow_large {
            limits::check_work(steps as usize, horizon, controller.work_estimate(decisions))?;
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
        let estimator = match &estimator_spec {
            None => None,
            Some(spec) => Some(spec.build(model.as_ref(), simulation.initial_state())?),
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
        let built = controller.build(&context)?;
        // A tracking controller with nothing to track would never move the plant.
        let tracking_kind = controller.is_tracking();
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
            model_difference,
        })
    }
}

/// The parametrisation's decisions per input of a parsed `[problem]`.
fn moves_per_input(spec: &problem::ProblemSpec) -> usize {
    match spec.parametrization {
        crate::parametrize::Parametrization::StairLike(_) => 1,
        crate::parametrize::Parametrization::ControlHorizon(_) => spec.horizon.control,
    }
}

/// The number of samples of a run of `duration` seconds at sample time `ts`.
fn steps_of(duration: f64, ts: f64) -> Result<f64, ScenarioError> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(ScenarioError::invalid(
            "duration",
            format!("{duration} s"),
            "a finite number of seconds > 0",
        ));
    }
    let steps = (duration / ts).round();
    if !(1.0..=MAX_STEPS as f64).contains(&steps) {
        return Err(ScenarioError::invalid(
            "duration",
            format!("{duration} s is {steps} samples of {ts} s"),
            format!("from one sample to {MAX_STEPS} samples"),
        ));
    }
    Ok(steps)
}

/// The events of `[[events]]` in time order, checked against the plant (a parameter event is
/// tried on a copy of it); an event at or after `end` (seconds) is a warning.
fn events_of(
    raw: &ScenarioFile,
    plant: &dyn DiscreteModel,
    parameters: &super::plant::ParameterResolver,
    end: Option<f64>,
    warnings: &mut Vec<String>,
) -> Result<Vec<Event>, ScenarioError> {
    let info = plant.info();
    limits::at_most(
        raw.events.len(),
        limits::MAX_EVENTS,
        "events (the number of [[events]])",
    )?;
    let mut events = Vec::new();
    let mut scratch = plant.clone_box();
    let mut order: Vec<usize> = (0..raw.events.len()).collect();
    order.sort_by(|&a, &b| raw.events[a].t.total_cmp(&raw.events[b].t));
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
        if let Some(end) = end
            && section.t >= end - 1e-9
        {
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
    Ok(events)
}

/// The bounds of `[bounds]` and the hard or soft limit per output.
fn bounds_of(
    raw: &ScenarioFile,
    info: &crate::model::ModelInfo,
) -> Result<(Bounds, Vec<OutputLimit>), ScenarioError> {
    let (output, output_limits) = output_bounds(&info.outputs, &raw.bounds.output)?;
    let bounds = Bounds {
        input: intervals(&info.inputs, &raw.bounds.input, "bounds.input")?,
        input_rate: intervals(&info.inputs, &raw.bounds.input_rate, "bounds.input_rate")?,
        output,
    };
    bounds.validate(info).map_err(|e| match e {
        crate::error::ModelError::InvalidSetting {
            field,
            value,
            accepted,
        } => ScenarioError::invalid(field, format!("{value} is not accepted"), accepted),
        other => ScenarioError::invalid("bounds", other.to_string(), "one interval per signal"),
    })?;
    Ok((bounds, output_limits))
}

/// The measurement noise of `[noise]`, when the file has one.
fn noise_of(
    raw: &ScenarioFile,
    info: &crate::model::ModelInfo,
) -> Result<Option<MeasurementNoise>, ScenarioError> {
    let Some(section) = &raw.noise else {
        return Ok(None);
    };
    let std = names::partial(&info.outputs, &section.std, "noise.std", 0.0)?;
    if let Some((i, s)) = std.iter().enumerate().find(|(_, s)| **s < 0.0) {
        return Err(ScenarioError::invalid(
            format!("noise.std.{}", info.outputs[i].name),
            format!("{s}"),
            "a standard deviation ≥ 0",
        ));
    }
    Ok(Some(MeasurementNoise {
        standard_deviation: std,
        seed: section.seed,
    }))
}
