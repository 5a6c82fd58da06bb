//! A scenario's controller and estimator stepped from outside the simulator: on a live plant,
//! from a binding or behind a server, one [`OnlineController::step`] per sample.
//!
//! The controller sees what the simulator would give it ([`Observation`]): the sample index
//! and time `k·Ts`, the measured outputs, the input it returned at the previous sample, the
//! references and the measured disturbances, both kept from step to step until changed. Fed
//! the measurements of a recorded run, it returns that run's inputs bit for bit.
//!
//! After the first step a step allocates nothing here (the buffers keep their size; a measured
//! disturbance allocates once, the first time it is named); the controllers allocate nothing
//! after their first step either (see [`Controller::compute_into`]).

use crate::StrataError;
use crate::control::{ControlOutput, Controller, Observation};
use crate::error::ControlError;
use crate::observation::PlantState;
use crate::scenario::Scenario;

/// A scenario's controller (with its estimator), stepped one sample at a time.
#[derive(Debug)]
pub struct OnlineController {
    scenario: Scenario,
    controller: Box<dyn Controller>,
    output_names: Vec<String>,
    input_names: Vec<String>,
    state_names: Vec<String>,
    parameter_names: Vec<String>,
    outputs_are_states: bool,
    sample_time: f64,
    initial_input: Vec<f64>,
    initial_reference: Vec<f64>,
    step: usize,
    previous_input: Vec<f64>,
    reference: Vec<f64>,
    measured: Vec<(String, f64)>,
    outputs: Vec<f64>,
    state: Vec<f64>,
    result: ControlOutput,
}

/// `what` names `name`; accepted: one of `names`.
fn unknown(what: &str, name: &str, kind: &str, names: &[String]) -> ControlError {
    ControlError::UnknownName {
        what: what.to_string(),
        name: name.to_string(),
        accepted: format!("one of the {kind} {}", names.join(", ")),
    }
}

/// Checks that `values` has `expected` entries.
fn check_len(what: &str, values: &[f64], expected: usize) -> Result<(), ControlError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(ControlError::DimensionMismatch {
            what: what.to_string(),
            expected,
            found: values.len(),
        })
    }
}

impl OnlineController {
    /// Builds the scenario's controller and estimator; the scenario is kept for
    /// [`reset`](Self::reset).
    pub fn from_scenario(scenario: Scenario) -> Result<Self, StrataError> {
        let built = scenario.build()?;
        let plant = built.simulation.plant();
        let info = plant.info().clone();
        let names = |signals: &[crate::model::Signal]| -> Vec<String> {
            signals.iter().map(|s| s.name.clone()).collect()
        };
        let parameter_names: Vec<String> = plant.parameters().into_iter().map(|p| p.name).collect();
        Ok(Self {
            output_names: names(&info.outputs),
            input_names: names(&info.inputs),
            state_names: names(&info.states),
            outputs_are_states: plant.outputs_are_states(),
            sample_time: plant.sample_time(),
            initial_input: built.simulation.initial_input().to_vec(),
            initial_reference: built.simulation.initial_reference().to_vec(),
            step: 0,
            previous_input: built.simulation.initial_input().to_vec(),
            reference: built.simulation.initial_reference().to_vec(),
            measured: Vec::with_capacity(parameter_names.len()),
            parameter_names,
            outputs: vec![f64::NAN; info.output_dim()],
            state: vec![f64::NAN; info.state_dim()],
            result: ControlOutput {
                input: Vec::with_capacity(info.input_dim()),
                ..ControlOutput::default()
            },
            controller: built.controller,
            scenario,
        })
    }

    /// Starts over as at construction: a fresh controller and estimator (built again from the
    /// scenario), the scenario's initial input and references, no measured disturbances.
    pub fn reset(&mut self) -> Result<(), StrataError> {
        let built = self.scenario.build()?;
        self.controller = built.controller;
        self.step = 0;
        self.previous_input.copy_from_slice(&self.initial_input);
        self.reference.copy_from_slice(&self.initial_reference);
        self.measured.clear();
        self.outputs.fill(f64::NAN);
        self.state.fill(f64::NAN);
        self.result
            .set(&[], crate::control::ControlStatus::Open, 0, &[]);
        Ok(())
    }

    /// The scenario the controller was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Controller name.
    pub fn name(&self) -> &str {
        self.controller.name()
    }

    /// Output names, in the order of `y` and of the references.
    pub fn outputs(&self) -> &[String] {
        &self.output_names
    }

    /// Input names, in the order of `u`.
    pub fn inputs(&self) -> &[String] {
        &self.input_names
    }

    /// State names, in the order of the plant state.
    pub fn states(&self) -> &[String] {
        &self.state_names
    }

    /// The plant's parameter names: those a measured disturbance may name.
    pub fn parameters(&self) -> &[String] {
        &self.parameter_names
    }

    /// Sample time, seconds.
    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    /// Samples stepped since construction or the last reset.
    pub fn steps(&self) -> usize {
        self.step
    }

    /// The current references, one per output (NaN where an output has none).
    pub fn reference(&self) -> &[f64] {
        &self.reference
    }

    /// The input applied at the previous sample, `u(k−1)`.
    pub fn previous_input(&self) -> &[f64] {
        &self.previous_input
    }

    /// Sets the input actually applied at the last sample, `u(k−1)` of the next step, where it
    /// was not this controller's answer: an operator in manual mode, an actuator that clipped
    /// it, another controller in charge (bumpless transfer), or a shadow run beside a
    /// controller that drives the plant. The estimator and the move penalty of the next step
    /// see this input.
    pub fn set_applied_input(&mut self, input: &[f64]) -> Result<(), ControlError> {
        check_len("applied input", input, self.input_names.len())?;
        self.previous_input.copy_from_slice(input);
        Ok(())
    }

    /// The result of the last step (status `open` and no input before the first).
    pub fn last(&self) -> &ControlOutput {
        &self.result
    }

    /// The index of output `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.output_names.iter().position(|n| n == name)
    }

    /// Sets every reference (NaN: none), kept for the later steps.
    pub fn set_reference(&mut self, reference: &[f64]) -> Result<(), ControlError> {
        check_len("reference", reference, self.output_names.len())?;
        self.reference.copy_from_slice(reference);
        Ok(())
    }

    /// Sets the reference of output `name`, kept for the later steps.
    pub fn set_reference_of(&mut self, name: &str, value: f64) -> Result<(), ControlError> {
        let i = self
            .output_index(name)
            .ok_or_else(|| unknown("reference", name, "outputs", &self.output_names))?;
        self.reference[i] = value;
        Ok(())
    }

    /// Sets the measured disturbance `name` (a plant parameter), kept for the later steps.
    pub fn set_measured(&mut self, name: &str, value: f64) -> Result<(), ControlError> {
        if !self.parameter_names.iter().any(|n| n == name) {
            return Err(unknown(
                "measured",
                name,
                "plant parameters",
                &self.parameter_names,
            ));
        }
        match self.measured.iter_mut().find(|(n, _)| n == name) {
            Some(entry) => entry.1 = value,
            None => self.measured.push((name.to_string(), value)),
        }
        Ok(())
    }

    /// Sets the measured disturbance of plant parameter `i` (in the order of
    /// [`parameters`](Self::parameters)), kept for the later steps; allocates only the first
    /// time a parameter is measured.
    pub fn set_measured_at(&mut self, i: usize, value: f64) -> Result<(), ControlError> {
        let Some(name) = self.parameter_names.get(i) else {
            return Err(ControlError::DimensionMismatch {
                what: "measured".into(),
                expected: self.parameter_names.len(),
                found: i + 1,
            });
        };
        match self.measured.iter_mut().find(|(n, _)| n == name) {
            Some(entry) => entry.1 = value,
            None => self.measured.push((name.clone(), value)),
        }
        Ok(())
    }

    /// The measured disturbances set so far, `(parameter name, value)`.
    pub fn measured(&self) -> &[(String, f64)] {
        &self.measured
    }

    /// One sample: `y` the measured outputs (a non-finite value is the estimator's to handle,
    /// answered with a status); `state` the plant state, read only by a state-feedback
    /// estimator (`None`: `y` where the outputs are the states, else NaN). Returns the input
    /// `u(k)` with its status; it becomes `u(k−1)` of the next step.
    pub fn step(
        &mut self,
        y: &[f64],
        state: Option<&[f64]>,
    ) -> Result<&ControlOutput, ControlError> {
        check_len("y", y, self.output_names.len())?;
        if let Some(state) = state {
            check_len("state", state, self.state_names.len())?;
        }
        self.outputs.copy_from_slice(y);
        match state {
            Some(state) => self.state.copy_from_slice(state),
            None if self.outputs_are_states => self.state.copy_from_slice(&self.outputs),
            None => self.state.fill(f64::NAN),
        }
        let observation = Observation {
            step: self.step,
            time: self.step as f64 * self.sample_time,
            outputs: &self.outputs,
            plant_state: PlantState::new(&self.state),
            previous_input: &self.previous_input,
            reference: &self.reference,
            measured_disturbances: &self.measured,
        };
        self.controller
            .compute_into(&observation, &mut self.result)?;
        check_len(
            "controller input",
            &self.result.input,
            self.input_names.len(),
        )?;
        self.step += 1;
        self.previous_input.copy_from_slice(&self.result.input);
        Ok(&self.result)
    }

    /// Prepares the next sample once `u(k)` of the last [`step`](Self::step) is applied,
    /// while waiting for the next measurement: the preparation phase of a real-time iteration
    /// (`nlp_solver = "rti"`, [`Controller::prepare`]), nothing for other controllers. Returns
    /// whether anything was prepared. Optional: without it the next step prepares for itself.
    pub fn prepare(&mut self) -> Result<bool, ControlError> {
        if self.step == 0 {
            return Ok(false);
        }
        self.controller.prepare()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENARIO: &str = include_str!("../../../scenarios/robot/epsac_setpoint.toml");

    fn controller() -> OnlineController {
        let scenario = Scenario::from_toml_str(SCENARIO, "epsac_setpoint.toml").unwrap();
        OnlineController::from_scenario(scenario).unwrap()
    }

    #[test]
    fn stepping_gives_the_inputs_of_the_run() {
        let scenario = Scenario::from_toml_str(SCENARIO, "epsac_setpoint.toml").unwrap();
        let mut built = scenario.build().unwrap();
        let outcome = built.run(&mut |_, _| {});
        let mut online = controller();
        for record in outcome.trajectory.steps.iter().take(20) {
            online.set_reference(&record.reference).unwrap();
            let result = online.step(&record.outputs, None).unwrap();
            assert_eq!(result.status, record.status);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&result.input), bits(&record.input));
        }
        assert_eq!(online.steps(), 20);
    }

    #[test]
    fn bad_lengths_and_names_are_errors_saying_what_is_accepted() {
        let mut online = controller();
        let e = online.step(&[0.0], None).unwrap_err().to_string();
        assert_eq!(e, "`y` has 1 entries, expected 2");
        let e = online
            .set_reference_of("nope", 1.0)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "`reference` names `nope`; accepted: one of the outputs phi, r"
        );
        let e = online.set_measured("nope", 1.0).unwrap_err().to_string();
        assert!(e.starts_with("`measured` names `nope`; accepted: one of the plant parameters"));
        assert!(online.step(&[0.0, 0.5], Some(&[1.0])).is_err());
        assert_eq!(online.steps(), 0);
    }

    /// An input applied in place of the answer (manual mode, a clipped actuator) is the next
    /// step's `u(k−1)`: the estimator and the move penalty see it, so the next answer differs
    /// from that of a controller whose answer was applied.
    #[test]
    fn an_applied_input_other_than_the_answer_is_the_next_steps_previous_input() {
        let (mut applied, mut answered) = (controller(), controller());
        let first = applied.step(&[0.0, 0.5], None).unwrap().input.clone();
        answered.step(&[0.0, 0.5], None).unwrap();
        let other: Vec<f64> = first.iter().map(|u| u + 1.0).collect();
        applied.set_applied_input(&other).unwrap();
        assert_eq!(applied.previous_input(), &other[..]);
        let a = applied.step(&[0.01, 0.5], None).unwrap().input.clone();
        let b = answered.step(&[0.01, 0.5], None).unwrap().input.clone();
        assert_ne!(a, b);
        let e = applied.set_applied_input(&[1.0]).unwrap_err().to_string();
        assert_eq!(e, "`applied input` has 1 entries, expected 2");
    }

    #[test]
    fn reset_starts_over() {
        let mut online = controller();
        let first: Vec<Vec<f64>> = (0..3)
            .map(|_| online.step(&[0.0, 0.5], None).unwrap().input.clone())
            .collect();
        online.set_reference_of("r", 0.3).unwrap();
        online.reset().unwrap();
        assert_eq!(online.steps(), 0);
        let again: Vec<Vec<f64>> = (0..3)
            .map(|_| online.step(&[0.0, 0.5], None).unwrap().input.clone())
            .collect();
        assert_eq!(first, again);
    }

    #[test]
    fn a_nan_measurement_is_a_status_not_an_error() {
        let mut online = controller();
        online.step(&[0.0, 0.5], None).unwrap();
        let result = online.step(&[f64::NAN, 0.5], None).unwrap();
        assert!(result.input.iter().all(|u| u.is_finite()));
    }
}
