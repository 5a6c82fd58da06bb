//! The closed-loop runner.

use std::time::Instant;

use super::noise::NoiseSource;
use super::{Event, EventAction, MeasurementNoise, StepRecord, Trajectory};
use crate::control::{Controller, Observation};
use crate::error::{ModelError, SimError};
use crate::model::DiscreteModel;
use crate::problem::Bounds;

/// Half a microsecond: an event at time t applies at sample k when `k·Ts ≥ t − EVENT_SLACK`,
/// so that decimal event times that are multiples of Ts are not missed by rounding.
const EVENT_SLACK: f64 = 5e-7;

/// A closed loop: plant, initial conditions, duration, events, bounds and noise.
///
/// Per sample `k`: apply the events due, measure `y(k) = g(x(k)) + noise`, call the controller
/// for `u(k)`, record, advance the plant `x(k+1) = F(x(k), u(k))`. The applied input is what the
/// controller returned (not clipped), so bound violations are visible in the
/// [`Summary`](super::Summary).
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The simulated plant (may differ from any controller's model).
    pub plant: Box<dyn DiscreteModel>,
    /// `x(0)`.
    pub initial_state: Vec<f64>,
    /// `u(−1)`, the input applied before the run.
    pub initial_input: Vec<f64>,
    /// References at `t = 0`, one per output (NaN: none).
    pub initial_reference: Vec<f64>,
    /// Number of samples to simulate.
    pub steps: usize,
    /// Timed events.
    pub events: Vec<Event>,
    /// Bounds counted for violations.
    pub bounds: Bounds,
    /// Measurement noise, if any.
    pub noise: Option<MeasurementNoise>,
}

/// What a run produced: the trajectory until the end or until the error.
#[derive(Debug, Clone)]
pub struct SimOutcome {
    /// The samples simulated (all of them unless `error` is set).
    pub trajectory: Trajectory,
    /// Why the run stopped early, if it did.
    pub error: Option<SimError>,
}

impl Simulation {
    /// Checks dimensions of initial conditions, bounds and noise against the plant.
    pub fn validate(&self) -> Result<(), ModelError> {
        let info = self.plant.info();
        let dims = [
            ("initial_state", self.initial_state.len(), info.state_dim()),
            ("initial_input", self.initial_input.len(), info.input_dim()),
            (
                "initial_reference",
                self.initial_reference.len(),
                info.output_dim(),
            ),
        ];
        for (what, found, expected) in dims {
            if found != expected {
                return Err(ModelError::DimensionMismatch {
                    what: what.into(),
                    expected,
                    found,
                });
            }
        }
        if let Some(noise) = &self.noise
            && noise.standard_deviation.len() != info.output_dim()
        {
            return Err(ModelError::DimensionMismatch {
                what: "noise.standard_deviation".into(),
                expected: info.output_dim(),
                found: noise.standard_deviation.len(),
            });
        }
        self.bounds.validate(info)
    }

    /// Runs the loop with `controller`; `progress(done, total)` is called after every sample.
    pub fn run(
        &self,
        controller: &mut dyn Controller,
        progress: &mut dyn FnMut(usize, usize),
    ) -> SimOutcome {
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
        let mut trajectory = Trajectory {
            info: info.clone(),
            sample_time: ts,
            initial_input: self.initial_input.clone(),
            steps: Vec::with_capacity(self.steps),
            final_state: x.clone(),
        };
        let fail = |trajectory: Trajectory, error: SimError| SimOutcome {
            trajectory,
            error: Some(error),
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
                                trajectory,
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
                state: &x,
                previous_input: &u_prev,
                reference: &reference,
                measured_disturbances: &measured,
            };
            let started = Instant::now();
            let result = controller.compute(&observation);
            let elapsed_us = started.elapsed().as_secs_f64() * 1e6;
            let output = match result {
                Ok(output) => output,
                Err(source) => return fail(trajectory, SimError::Controller { step: k, source }),
            };
            if output.input.len() != info.input_dim() {
                return fail(
                    trajectory,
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
                    trajectory,
                    SimError::NonFiniteInput {
                        step: k,
                        time: t,
                        input: info.inputs[i].name.clone(),
                        value: *v,
                    },
                );
            }
            plant.step(&x, &output.input, &mut x_next);
            trajectory.steps.push(StepRecord {
                time: t,
                state: x.clone(),
                outputs: y.clone(),
                input: output.input.clone(),
                reference: reference.clone(),
                status: output.status,
                iterations: output.iterations,
                compute_time_us: elapsed_us,
                diagnostics: output.diagnostics,
            });
            if let Some((i, v)) = x_next.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return fail(
                    trajectory,
                    SimError::NonFiniteState {
                        step: k,
                        time: t,
                        state: info.states[i].name.clone(),
                        value: *v,
                    },
                );
            }
            std::mem::swap(&mut x, &mut x_next);
            trajectory.final_state.copy_from_slice(&x);
            u_prev = output.input;
            progress(k + 1, self.steps);
        }
        SimOutcome {
            trajectory,
            error: None,
        }
    }
}
