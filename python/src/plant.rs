//! A simulated plant whose step is a Python callable `f(x, u) -> x_next` (prototyping: the
//! slow path, one interpreter call per sample). Names, sample time and the output map are
//! the scenario plant's; the controller keeps the scenario's model.

use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use strata::error::ModelError;
use strata::model::{DiscreteModel, ModelInfo};

/// The first exception a plant callable raised in a run (the step then returns NaN, which
/// stops the simulation at that sample).
pub(crate) type Failure = Arc<Mutex<Option<PyErr>>>;

pub(crate) struct PythonPlant {
    callable: Py<PyAny>,
    scenario_plant: Box<dyn DiscreteModel>,
    failure: Failure,
}

impl PythonPlant {
    pub(crate) fn new(
        callable: Py<PyAny>,
        scenario_plant: Box<dyn DiscreteModel>,
        failure: Failure,
    ) -> Self {
        Self {
            callable,
            scenario_plant,
            failure,
        }
    }

    fn call(&self, x: &[f64], u: &[f64], x_next: &mut [f64]) -> PyResult<()> {
        Python::attach(|py| {
            let result = self.callable.call1(
                py,
                (PyArray1::from_slice(py, x), PyArray1::from_slice(py, u)),
            )?;
            let result = result.bind(py);
            let values: Vec<f64> = match result.extract::<PyReadonlyArray1<'_, f64>>() {
                Ok(array) => array.as_array().to_vec(),
                Err(_) => result.extract().map_err(|_| {
                    PyValueError::new_err(
                        "the plant callable returned no sequence of numbers; accepted: the next state, a 1-D array or a sequence of floats",
                    )
                })?,
            };
            if values.len() != x_next.len() {
                return Err(PyValueError::new_err(format!(
                    "the plant callable returned {} values; accepted: {} (the next state {})",
                    values.len(),
                    x_next.len(),
                    self.info()
                        .states
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            x_next.copy_from_slice(&values);
            Ok(())
        })
    }
}

impl DiscreteModel for PythonPlant {
    fn info(&self) -> &ModelInfo {
        self.scenario_plant.info()
    }

    fn sample_time(&self) -> f64 {
        self.scenario_plant.sample_time()
    }

    fn step(&self, x: &[f64], u: &[f64], x_next: &mut [f64]) {
        if let Err(error) = self.call(x, u, x_next) {
            x_next.fill(f64::NAN);
            if let Ok(mut slot) = self.failure.lock()
                && slot.is_none()
            {
                *slot = Some(error);
            }
        }
    }

    fn output(&self, x: &[f64], y: &mut [f64]) {
        self.scenario_plant.output(x, y);
    }

    fn outputs_are_states(&self) -> bool {
        self.scenario_plant.outputs_are_states()
    }

    fn set_parameter(&mut self, name: &str, _value: f64) -> Result<(), ModelError> {
        Err(ModelError::InvalidSetting {
            field: format!("plant parameter `{name}`"),
            value: "an event".into(),
            accepted: "no plant-parameter events when the plant is a Python callable (its parameters are the callable's own)".into(),
        })
    }

    fn clone_box(&self) -> Box<dyn DiscreteModel> {
        Box::new(Self {
            callable: Python::attach(|py| self.callable.clone_ref(py)),
            scenario_plant: self.scenario_plant.clone(),
            failure: Arc::clone(&self.failure),
        })
    }
}
