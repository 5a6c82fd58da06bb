//! The closed-loop runner.

use std::ops::ControlFlow;
use std::time::Instant;

use super::noise::NoiseSource;
use super::{Event, EventAction, MeasurementNoise, StepRecord, Trajectory};
use crate::control::{ControlOutput, Controller, Observation};
use crate::error::{ModelError, SimError};
use crate::model::DiscreteModel;

/// Half a microsecond: an event at time t applies at sample k when `k·Ts ≥ t − EVENT_SLACK`,
/// so that decimal event times that are multiples of Ts are not missed by rounding.
const EVENT_SLACK: f64 = 5e-7;

/// A closed loop: plant, initial conditions, duration, events and noise, built with
/// [`Simulation::new`] and the `with_*` methods.
///
/// Per sample `k`: apply the events due, measure `y(k) = g(x(k)) + noise`, call the controller
/// for `u(k)`, record, advance the plant `x(k+1) = F(x(k), u(k))`. The applied input is what the
/// controller returned (not clipped), so bound violations are visible in the
/// [`Summary`](super::Summary).
#[derive(Debug, Clone)]
pub struct Simulation {
    plant: Box<dyn DiscreteModel>,
    initial_state: Vec<f64>,
    initial_input: Vec<f64>,
    initial_reference: Vec<f64>,
    steps: usize,
    events: Vec<Event>,
    noise: Option<MeasurementNoise>,
}

/// Receives every step of a run as it is simulated ([`Simulation::run_streaming`]): a writer
/// that streams the trajectory to disk, a summary built as the run goes, a reduced copy for a
/// figure. A sink that cannot take more (a full disk) breaks the run off.
pub trait StepSink {
    /// The record of the next step; `ControlFlow::Break` stops the run after it.
    fn record(&mut self, step: &StepRecord) -> ControlFlow<()>;
}

/// The recorded trajectory is the sink that keeps every step.
impl StepSink for Vec<StepRecord> {
    fn record(&mut self, step: &StepRecord) -> ControlFlow<()> {
        self.push(step.clone());
        ControlFlow::Continue(())
    }
}

/// How a streamed run ended.
#[derive(Debug, Clone)]
pub struct StreamedRun {
    /// Samples simulated and given to the sink.
    pub steps: usize,
    /// State after the last of them, `x(N)`.
    pub final_state: Vec<f64>,
    /// Why the run stopped early, if it did (the sink's break is not an error of the run).
    pub error: Option<SimError>,
    /// Whether the sink broke the run off.
    pub stopped_by_sink: bool,
}

/// What a run produced: the trajectory until the end or until the error.
#[derive(Debug, Clone)]
pub struct SimOutcome {
    /// The samples simulated (all of them unless `error` is set).
    pub trajectory: Trajectory,
    /// Why the run stopped early, if it did.
    pub error: Option<SimError>,
}

fn mismatch(what: &str, expected: usize, found: usize) -> ModelError {
    ModelError::DimensionMismatch {
        what: what.into(),
        expected,
        found,
    }
}

impl Simulation {
    /// `steps` samples of `plant` from `x(0) = initial_state` with `u(−1) = initial_input`, no
    /// references, events or noise. Checks the dimensions and that the values are finite.
    pub fn new(
        plant: Box<dyn DiscreteModel>,
        initial_state: Vec<f64>,
        initial_input: Vec<f64>,
        steps: usize,
    ) -> Result<Self, ModelError> {
        let info = plant.info();
        if initial_state.len() != info.state_dim() {
            return Err(mismatch(
                "initial_state",
                info.state_dim(),
                initial_state.len(),
            ));
        }
        if initial_input.len() != info.input_dim() {
            return Err(mismatch(
                "initial_input",
                info.input_dim(),
                initial_input.len(),
            ));
        }
        for (what, values) in [
            ("initial_state", &initial_state),
            ("initial_input", &initial_input),
        ] {
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(ModelError::InvalidSetting {
                    field: what.into(),
                    value: v.to_string(),
                    accepted: "finite numbers".into(),
                });
            }
        }
        let initial_reference = vec![f64::NAN; info.output_dim()];
        Ok(Self {
            plant,
            initial_state,
            initial_input,
            initial_reference,
            steps,
            events: Vec::new(),
            noise: None,
        })
    }

    /// Sets the reference of output `output` (by name) at `t = 0`.
    pub fn with_reference(mut self, output: &str, value: f64) -> Result<Self, ModelError> {
        let info = self.plant.info();
        let Some(i) = info.output_index(output) else {
            return Err(ModelError::InvalidSetting {
                field: "reference".into(),
                value: output.into(),
                accepted: format!(
                    "an output of the plant: {}",
                    info.outputs
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        };
        if !value.is_finite() {
            return Err(ModelError::InvalidSetting {
                field: format!("reference.{output}"),
                value: value.to_string(),
                accepted: "a finite number".into(),
            });
        }
        self.initial_reference[i] = value;
        Ok(self)
    }

    /// Sets the references at `t = 0`, one per output (`None`: no reference).
    pub fn with_references(mut self, references: &[Option<f64>]) -> Result<Self, ModelError> {
        if references.len() != self.initial_reference.len() {
            return Err(mismatch(
                "references",
                self.initial_reference.len(),
                references.len(),
            ));
        }
        for (r, value) in self.initial_reference.iter_mut().zip(references) {
            *r = value.unwrap_or(f64::NAN);
        }
        Ok(self)
    }

    /// Adds timed events.
    pub fn with_events(mut self, events: Vec<Event>) -> Self {
        self.events.extend(events);
        self
    }

    /// Adds seeded measurement noise (one standard deviation per output).
    pub fn with_noise(mut self, noise: MeasurementNoise) -> Result<Self, ModelError> {
        let outputs = self.plant.info().output_dim();
        if noise.standard_deviation.len() != outputs {
            return Err(mismatch(
                "noise.standard_deviation",
                outputs,
                noise.standard_deviation.len(),
            ));
        }
        self.noise = Some(noise);
        Ok(self)
    }

    /// The simulated plant.
    pub fn plant(&self) -> &dyn DiscreteModel {
        self.plant.as_ref()
    }

    /// `x(0)`.
    pub fn initial_state(&self) -> &[f64] {
        &self.initial_state
    }

    /// `u(−1)`.
    pub fn initial_input(&self) -> &[f64] {
        &self.initial_input
    }

    /// References at `t = 0`, one per output (NaN: none).
    pub fn initial_reference(&self) -> &[f64] {
        &self.initial_reference
    }

    /// The same loop with another simulated plant (a plant–model mismatch study, a plant
    /// computed elsewhere): it must have the same numbers of states, inputs and outputs and
    /// the same sample time; the controller keeps its own model.
    pub fn with_plant(mut self, plant: Box<dyn DiscreteModel>) -> Result<Self, ModelError> {
        let (old, new) = (self.plant.info(), plant.info());
        for (what, expected, found) in [
            ("plant states", old.state_dim(), new.state_dim()),
            ("plant inputs", old.input_dim(), new.input_dim()),
            ("plant outputs", old.output_dim(), new.output_dim()),
        ] {
            if expected != found {
                return Err(mismatch(what, expected, found));
            }
        }
        let (ts, new_ts) = (self.plant.sample_time(), plant.sample_time());
        if (ts - new_ts).abs() > 1e-12 * ts.abs() {
            return Err(ModelError::InvalidSetting {
                field: "plant sample time".into(),
                value: new_ts.to_string(),
                accepted: format!("the scenario's sample time, {ts} s"),
            });
        }
        self.plant = plant;
        Ok(self)
    }

    /// The same loop over `steps` samples instead (a shorter look at a long scenario).
    pub fn with_steps(mut self, steps: usize) -> Self {
        self.steps = steps;
        self
    }

    /// Number of samples.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The timed events.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Runs the loop with `controller`.
    pub fn run(&self, controller: &mut dyn Controller) -> SimOutcome {
        self.run_with_progress(controller, &mut |_, _| {})
    }

    /// Runs the loop with `controller`; `progress(done, total)` is called after every sample.
    pub fn run_with_progress(
        &self,
        controller: &mut dyn Controller,
        progress: &mut dyn FnMut(usize, usize),
    ) -> SimOutcome {
        let mut steps = Vec::with_capacity(self.steps);
        let run = self.run_streaming(controller, progress, &mut steps);
        SimOutcome {
            trajectory: Trajectory {
                info: self.plant.info().clone(),
                sample_time: self.plant.sample_time(),
                initial_input: self.initial_input.clone(),
                steps,
                final_state: run.final_state,
            },
            error: run.error,
        }
    }

    /// Runs the loop with `controller`, giving every step to `sink` as it is simulated instead
    /// of keeping it (bounded memory for long runs); `progress(done, total)` after every
    /// sample.
    pub fn run_streaming(
        &self,
        controller: &mut dyn Controller,
        progress: &mut dyn FnMut(usize, usize),
        sink: &mut dyn StepSink,
    ) -> StreamedRun {
        let mut plant = self.plant.clone();
        let info = plant.info().clone();
        let ts = plant.sample_time();
        let mut events: Vec<&Event> = self.events.iter().collect();
        events.sort_by(|a, b| a.time.total_cmp(&b.time));
        let mut next_event = 0;
        let mut noise = self.noise.as_ref().map(NoiseSource::new);
        let mut x = self.initial_state.clone();
        let mut x_next = vec![0.0; x.len()];
        let mut y = vec![0.0; info.output_dim()];
        let mut u_prev = self.initial_input.clone();
        let mut reference = self.initial_reference.clone();
        let mut measured: Vec<(String, f64)> = Vec::new();
        let mut output = ControlOutput::default();
        let mut record = StepRecord {
            time: 0.0,
            state: x.clone(),
            outputs: y.clone(),
            input: u_prev.clone(),
            reference: reference.clone(),
            status: crate::control::ControlStatus::Open,
            iterations: 0,
            compute_time_us: 0.0,
            preparation_time_us: f64::NAN,
            diagnostics: Vec::new(),
        };
        let mut run = StreamedRun {
            steps: 0,
            final_state: x.clone(),
            error: None,
            stopped_by_sink: false,
        };
        let fail = |mut run: StreamedRun, error: SimError| {
            run.error = Some(error);
            run
        };
        for k in 0..self.steps {
            let t = k as f64 * ts;
            while next_event < events.len() && events[next_event].time <= t + EVENT_SLACK {
                let event = events[next_event];
                next_event += 1;
                match &event.action {
                    EventAction::SetReference { output, value } => {
                        if let Some(r) = reference.get_mut(*output) {
                            *r = *value;
                        }
                    }
                    EventAction::SetPlantParameter {
                        name,
                        value,
                        measured: is_measured,
                    } => {
                        if let Err(source) = plant.set_parameter(name, *value) {
                            return fail(
                                run,
                                SimError::Event {
                                    time: event.time,
                                    source,
                                },
                            );
                        }
                        if *is_measured {
                            match measured.iter_mut().find(|(n, _)| n == name) {
                                Some(entry) => entry.1 = *value,
                                None => measured.push((name.clone(), *value)),
                            }
                        }
                    }
                }
            }
            plant.output(&x, &mut y);
            if let Some(source) = noise.as_mut() {
                source.apply(&mut y);
            }
            let observation = Observation {
                step: k,
                time: t,
                outputs: &y,
                plant_state: crate::observation::PlantState::new(&x),
                previous_input: &u_prev,
                reference: &reference,
                measured_disturbances: &measured,
            };
            let started = Instant::now();
            let result = controller.compute_into(&observation, &mut output);
            let elapsed_us = started.elapsed().as_secs_f64() * 1e6;
            if let Err(source) = result {
                return fail(run, SimError::Controller { step: k, source });
            }
            if output.input.len() != info.input_dim() {
                return fail(
                    run,
                    SimError::Controller {
                        step: k,
                        source: crate::error::ControlError::DimensionMismatch {
                            what: "controller input".into(),
                            expected: info.input_dim(),
                            found: output.input.len(),
                        },
                    },
                );
            }
            if let Some((i, v)) = output
                .input
                .iter()
                .enumerate()
                .find(|(_, v)| !v.is_finite())
            {
                return fail(
                    run,
                    SimError::NonFiniteInput {
                        step: k,
                        time: t,
                        input: info.inputs[i].name.clone(),
                        value: *v,
                    },
                );
            }
            plant.step(&x, &output.input, &mut x_next);
            // The preparation of the next sample, while the plant runs (a real-time
            // iteration's first phase; nothing for most controllers).
            let started = Instant::now();
            let prepared = match controller.prepare() {
                Ok(prepared) => prepared,
                Err(source) => return fail(run, SimError::Controller { step: k, source }),
            };
            let preparation_us = if prepared {
                started.elapsed().as_secs_f64() * 1e6
            } else {
                f64::NAN
            };
            record.time = t;
            record.state.copy_from_slice(&x);
            record.outputs.copy_from_slice(&y);
            record.input.clone_from(&output.input);
            record.reference.copy_from_slice(&reference);
            record.status = output.status;
            record.iterations = output.iterations;
            record.compute_time_us = elapsed_us + if prepared { preparation_us } else { 0.0 };
            record.preparation_time_us = preparation_us;
            record.diagnostics.clone_from(&output.diagnostics);
            let flow = sink.record(&record);
            run.steps = k + 1;
            if let Some((i, v)) = x_next.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return fail(
                    run,
                    SimError::NonFiniteState {
                        step: k,
                        time: t,
                        state: info.states[i].name.clone(),
                        value: *v,
                    },
                );
            }
            std::mem::swap(&mut x, &mut x_next);
            run.final_state.copy_from_slice(&x);
            u_prev.copy_from_slice(&output.input);
            progress(k + 1, self.steps);
            if flow.is_break() {
                run.stopped_by_sink = true;
                return run;
            }
        }
        run
    }
}
