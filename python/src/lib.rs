//! `strata._strata`: the Python bindings. Scenarios run and controllers step in Rust with the
//! interpreter released; results come back as NumPy arrays and plain dicts. The Python package
//! (`python/strata/__init__.py`) wraps these in its public classes.

use std::collections::BTreeMap;

mod plant;

use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use strata::StrataError as RustStrataError;
use strata::catalogue::select_experiments;
use strata::io::{Column, figure_svg, trajectory_columns, trajectory_csv};
use strata::online::OnlineController;
use strata::plants::{PlantKind, PlantSpec};
use strata::scenario::{BuiltScenario, Comparison, Scenario, ScenarioError as RustScenarioError};
use strata::sim::SimOutcome;
use strata::sweep::{Sweep, run_sweep, sweep_csv, sweep_json, sweep_svg};

create_exception!(
    _strata,
    StrataError,
    PyException,
    "Any error raised by strata."
);
create_exception!(
    _strata,
    ScenarioError,
    StrataError,
    "A scenario that cannot be read or built; `.file`, `.field` (None for a syntax error) and `.line` (None where the message has none) say where."
);
create_exception!(
    _strata,
    SimulationStopped,
    StrataError,
    "A run that stopped before its end (a non-finite state, a controller error); `.result` holds the samples recorded until then."
);

/// Samples between two calls of a progress callback.
const PROGRESS_EVERY: usize = 25;

fn scenario_error(py: Python<'_>, file: &str, error: &RustScenarioError) -> PyErr {
    // One line per error of the file, each `file:line:column: …`.
    let message = error
        .errors()
        .iter()
        .map(|e| {
            let at = e
                .location()
                .map_or_else(String::new, |(line, column)| format!(":{line}:{column}"));
            format!("{file}{at}: {e}")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let (field, line) = match error {
        RustScenarioError::Parse { .. } => (None, error.location().map(|(line, _)| line)),
        RustScenarioError::Invalid { field, .. } => {
            (Some(field.clone()), error.location().map(|(line, _)| line))
        }
        RustScenarioError::Several { errors, .. } => (
            errors.first().and_then(|e| match e {
                RustScenarioError::Invalid { field, .. } => Some(field.clone()),
                _ => None,
            }),
            error.location().map(|(line, _)| line),
        ),
    };
    let err = ScenarioError::new_err(message);
    let value = err.value(py);
    let _ = value.setattr("file", file);
    let _ = value.setattr("field", field);
    let _ = value.setattr("line", line);
    err
}

/// Parses and builds a scenario.
fn build(py: Python<'_>, text: &str, file: &str) -> PyResult<BuiltScenario> {
    Scenario::from_toml_str(text, file)
        .and_then(|s| s.build())
        .map_err(|e| scenario_error(py, file, &e))
}

/// A finished (or stopped) run: the three documents of `strata run` and the table.
#[pyclass(module = "strata._strata", frozen)]
struct RunOutput {
    name: String,
    controller: String,
    columns: Vec<(String, Column)>,
    csv: String,
    summary: String,
    svg: Result<String, String>,
    error: Option<String>,
}

impl RunOutput {
    /// The documents of `strata run` for `outcome`, a run of `built`.
    fn of(built: &BuiltScenario, outcome: &SimOutcome) -> Self {
        let trajectory = &outcome.trajectory;
        Self {
            name: built.name.clone(),
            controller: built.controller.name().to_string(),
            columns: trajectory_columns(trajectory),
            csv: trajectory_csv(trajectory),
            summary: built.summary_json(outcome),
            svg: figure_svg(&built.figure("plot", outcome)).map_err(|e| e.to_string()),
            error: outcome.error.as_ref().map(|e| e.to_string()),
        }
    }
}

#[pymethods]
impl RunOutput {
    /// Scenario name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Controller name.
    #[getter]
    fn controller(&self) -> &str {
        &self.controller
    }

    /// Why the run stopped early, or None.
    #[getter]
    fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// The columns of `trajectory.csv` by name: NumPy float arrays (NaN for empty cells),
    /// `status` as a list of str.
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (name, column) in &self.columns {
            match column {
                Column::Numbers(values) => {
                    dict.set_item(name, values.clone().into_pyarray(py))?;
                }
                Column::Statuses(statuses) => {
                    let names: Vec<&str> = statuses.iter().map(|s| s.as_str()).collect();
                    dict.set_item(name, PyList::new(py, names)?)?;
                }
            }
        }
        Ok(dict)
    }

    /// The text of `trajectory.csv`.
    fn csv(&self) -> &str {
        &self.csv
    }

    /// The text of `summary.json`.
    fn summary_json(&self) -> &str {
        &self.summary
    }

    /// The text of `plot.svg`.
    fn figure_svg(&self) -> PyResult<String> {
        self.svg
            .clone()
            .map_err(|e| StrataError::new_err(format!("the figure could not be drawn: {e}")))
    }
}

/// Calls `progress(done, total)` with the interpreter held; a callback that raises stops
/// nothing (the run goes on) and its error is raised when the call returns.
struct Progress {
    callback: Option<Py<PyAny>>,
    failed: Option<PyErr>,
}

impl Progress {
    fn call(&mut self, done: usize, total: usize) {
        if self.failed.is_some() {
            return;
        }
        if let Some(callback) = &self.callback {
            let result = Python::attach(|py| callback.call1(py, (done, total)).map(|_| ()));
            if let Err(e) = result {
                self.failed = Some(e);
            }
        }
    }
}

/// Runs a scenario given as TOML text; `file` names it in messages. `plant(x, u) -> x_next`,
/// when given, replaces the simulated plant.
#[pyfunction]
#[pyo3(signature = (text, file, progress = None, plant = None))]
fn run(
    py: Python<'_>,
    text: &str,
    file: &str,
    progress: Option<Py<PyAny>>,
    plant: Option<Py<PyAny>>,
) -> PyResult<RunOutput> {
    let mut built = build(py, text, file)?;
    let failure = plant::Failure::default();
    if let Some(callable) = plant {
        let scenario_plant = built.simulation.plant().clone_box();
        let python = plant::PythonPlant::new(callable, scenario_plant, failure.clone());
        built.simulation = built
            .simulation
            .with_plant(Box::new(python))
            .map_err(|e| StrataError::new_err(format!("{file}: {e}")))?;
    }
    let mut progress = Progress {
        callback: progress,
        failed: None,
    };
    let (output, stopped) = py.detach(|| {
        let outcome = built.run(&mut |done, total| {
            if done % PROGRESS_EVERY == 0 || done == total {
                progress.call(done, total);
            }
        });
        let output = RunOutput::of(&built, &outcome);
        let error = output.error.clone();
        (output, error)
    });
    if let Some(e) = progress.failed {
        return Err(e);
    }
    if let Some(message) = stopped {
        let err = SimulationStopped::new_err(format!("{file}: {message}"));
        err.value(py).setattr("result", Py::new(py, output)?)?;
        if let Some(cause) = failure.lock().ok().and_then(|mut slot| slot.take()) {
            err.set_cause(py, Some(cause));
        }
        return Err(err);
    }
    Ok(output)
}

/// An SVG text, or why it could not be drawn.
type Figure = (Option<String>, Option<String>);

fn figure(svg: Result<String, strata::io::OutputError>) -> Figure {
    match svg {
        Ok(svg) => (Some(svg), None),
        Err(e) => (None, Some(e.to_string())),
    }
}

/// Runs scenarios of one plant (`(text, file)` each) and measures them alike: returns the
/// `compare.json` text, the `compare.svg` text (or why it could not be drawn) and each run.
#[pyfunction]
#[pyo3(signature = (scenarios, progress = None))]
fn compare(
    py: Python<'_>,
    scenarios: Vec<(String, String)>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, Figure, Vec<RunOutput>)> {
    let mut built = Vec::with_capacity(scenarios.len());
    for (text, file) in &scenarios {
        built.push((file.clone(), build(py, text, file)?));
    }
    Comparison::check(&built).map_err(PyValueError::new_err)?;
    let mut progress = Progress {
        callback: progress,
        failed: None,
    };
    let result = py.detach(|| {
        let comparison = Comparison::run(built, &mut |run, done, total| {
            if done % PROGRESS_EVERY == 0 || done == total {
                progress.call(run, done);
            }
        })?;
        let runs = comparison
            .runs
            .iter()
            .map(|r| RunOutput::of(&r.built, &r.outcome))
            .collect();
        let svg = figure(comparison.svg());
        Ok::<_, String>((comparison.json(), svg, runs))
    });
    if let Some(e) = progress.failed {
        return Err(e);
    }
    result.map_err(PyValueError::new_err)
}

/// Runs every variant of a sweep file on `threads` threads (0: one per core); returns the
/// `sweep.json`, `sweep.csv` and `sweep.svg` texts (the figure, or why it could not be
/// drawn). The results do not depend on `threads`.
#[pyfunction]
#[pyo3(signature = (text, file, threads = 0, progress = None))]
fn sweep(
    py: Python<'_>,
    text: &str,
    file: &str,
    threads: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, String, Figure)> {
    let sweep = Sweep::from_toml_str(text, file).map_err(|e| scenario_error(py, file, &e))?;
    let indices: Vec<usize> = (0..sweep.len()).collect();
    let total = indices.len();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let failed = std::sync::Mutex::new(None::<PyErr>);
    let runs = py.detach(|| {
        run_sweep(&sweep, &indices, threads, &|_| {
            let done = finished.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            if let Some(callback) = &progress
                && let Err(e) = Python::attach(|py| callback.call1(py, (done, total)).map(|_| ()))
                && let Ok(mut slot) = failed.lock()
                && slot.is_none()
            {
                *slot = Some(e);
            }
        })
    });
    if let Some(e) = failed.into_inner().ok().flatten() {
        return Err(e);
    }
    let runs = runs.map_err(|e| scenario_error(py, file, &e))?;
    Ok((
        sweep_json(sweep.name(), &runs),
        sweep_csv(&sweep.labels(), &runs),
        figure(sweep_svg(sweep.name(), &runs)),
    ))
}

/// Reruns the published experiments (ids containing `only`, or all) and returns their checks.
#[pyfunction]
#[pyo3(signature = (only = None, progress = None))]
fn reproduce<'py>(
    py: Python<'py>,
    only: Option<&str>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let list = select_experiments(only).map_err(|ids| {
        PyValueError::new_err(format!(
            "no experiment id contains `{}`; accepted: a part of one of {}",
            only.unwrap_or(""),
            ids.join(", ")
        ))
    })?;
    let mut progress = Progress {
        callback: progress,
        failed: None,
    };
    let total = list.len();
    let results = py.detach(|| {
        let mut results = Vec::with_capacity(total);
        for (i, experiment) in list.iter().enumerate() {
            results.push((experiment.id, (experiment.run)()));
            progress.call(i + 1, total);
        }
        results
    });
    if let Some(e) = progress.failed {
        return Err(e);
    }
    let checks = PyList::empty(py);
    for (id, result) in results {
        let result = result.map_err(|e| StrataError::new_err(format!("{id}: {e}")))?;
        for c in result.checks {
            let d = PyDict::new(py);
            d.set_item("name", &c.name)?;
            d.set_item("expected", c.expected)?;
            d.set_item("measured", c.measured)?;
            d.set_item("tolerance", c.tolerance)?;
            d.set_item("pass", c.pass)?;
            d.set_item("comparison", c.comparison)?;
            d.set_item("detail", &c.detail)?;
            d.set_item("experiment", id)?;
            d.set_item("source", c.source.kind.as_str())?;
            d.set_item("source_detail", &c.source.detail)?;
            checks.append(d)?;
        }
    }
    Ok(checks)
}

/// The built-in plants with their signals and parameters.
#[pyfunction]
fn plants(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for kind in PlantKind::ALL {
        let model = PlantSpec::new(kind)
            .build()
            .map_err(|e| StrataError::new_err(e.to_string()))?;
        let info = model.info();
        let d = PyDict::new(py);
        d.set_item("kind", kind.name())?;
        d.set_item("name", &info.name)?;
        d.set_item("sample_time", model.sample_time())?;
        for (key, signals) in [
            ("states", &info.states),
            ("inputs", &info.inputs),
            ("outputs", &info.outputs),
        ] {
            let entries = PyList::empty(py);
            for s in signals {
                let e = PyDict::new(py);
                e.set_item("name", &s.name)?;
                e.set_item("unit", &s.unit)?;
                e.set_item("description", &s.description)?;
                entries.append(e)?;
            }
            d.set_item(key, entries)?;
        }
        let parameters = PyList::empty(py);
        for p in model.parameters() {
            let e = PyDict::new(py);
            e.set_item("name", &p.name)?;
            e.set_item("value", p.value)?;
            e.set_item("nominal", p.nominal)?;
            e.set_item("uncertainty", p.uncertainty)?;
            e.set_item("interval", p.interval.map(|[a, b]| (a, b)))?;
            e.set_item("unit", &p.unit)?;
            e.set_item("description", &p.description)?;
            parameters.append(e)?;
        }
        d.set_item("parameters", parameters)?;
        list.append(d)?;
    }
    Ok(list)
}

/// A vector argument: a 1-D float array (read in place) or any sequence of numbers.
fn vector(
    value: &Bound<'_, PyAny>,
    what: &str,
    expected: usize,
    into: &mut Vec<f64>,
) -> PyResult<()> {
    into.clear();
    if let Ok(array) = value.extract::<PyReadonlyArray1<'_, f64>>() {
        match array.as_slice() {
            Ok(slice) => into.extend_from_slice(slice),
            Err(_) => into.extend(array.as_array().iter().copied()),
        }
    } else {
        let list: Vec<f64> = value.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "`{what}` must be a 1-D array or a sequence of {expected} numbers; got {}",
                value
                    .get_type()
                    .name()
                    .map_or_else(|_| "an object".to_string(), |n| n.to_string())
            ))
        })?;
        into.extend(list);
    }
    if into.len() != expected {
        return Err(PyValueError::new_err(format!(
            "`{what}` has {} values; accepted: {expected} ({})",
            into.len(),
            what
        )));
    }
    Ok(())
}

/// The result of one control step.
#[pyclass(module = "strata._strata", frozen)]
struct StepResult {
    #[pyo3(get)]
    u: Py<PyAny>,
    #[pyo3(get)]
    status: &'static str,
    #[pyo3(get)]
    iterations: usize,
    #[pyo3(get)]
    diagnostics: Py<PyDict>,
}

#[pymethods]
impl StepResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "StepResult(u={}, status='{}', iterations={})",
            self.u
                .bind(py)
                .repr()
                .map_or_else(|_| "?".into(), |r| r.to_string()),
            self.status,
            self.iterations
        )
    }
}

/// The table `key` of `table` (created when absent); an error naming `path` when `key` holds
/// something else.
fn subtable<'a>(
    table: &'a mut toml::Table,
    key: &str,
    path: &str,
    file: &str,
) -> PyResult<&'a mut toml::Table> {
    table
        .entry(key)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .ok_or_else(|| StrataError::new_err(format!("{file}: `{path}` is not a table")))
}

/// A scenario's controller (with its estimator), stepped from Python: a thin wrapper over
/// [`strata::online::OnlineController`].
#[pyclass(module = "strata._strata")]
struct Controller {
    text: String,
    file: String,
    /// In a mutex because Python objects may be shared between threads (uncontended: a few
    /// nanoseconds per step).
    online: std::sync::Mutex<OnlineController>,
    /// Argument buffers, reused from step to step.
    outputs: Vec<f64>,
    state: Vec<f64>,
    buffer: Vec<f64>,
}

/// The controller of `text` (a scenario file named `file`).
fn online(py: Python<'_>, text: &str, file: &str) -> PyResult<OnlineController> {
    let scenario = Scenario::from_toml_str(text, file).map_err(|e| scenario_error(py, file, &e))?;
    OnlineController::from_scenario(scenario).map_err(|e| match e {
        RustStrataError::Scenario(e) => scenario_error(py, file, &e),
        other => StrataError::new_err(format!("{file}: {other}")),
    })
}

impl Controller {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, OnlineController>> {
        self.online
            .lock()
            .map_err(|_| StrataError::new_err("the controller failed in an earlier step; reset it"))
    }
}

#[pymethods]
impl Controller {
    /// The controller of a scenario given as TOML text.
    #[staticmethod]
    fn from_text(py: Python<'_>, text: String, file: String) -> PyResult<Self> {
        let online = online(py, &text, &file)?;
        Ok(Self {
            text,
            file,
            online: std::sync::Mutex::new(online),
            outputs: Vec::new(),
            state: Vec::new(),
            buffer: Vec::new(),
        })
    }

    /// Controller name.
    #[getter]
    fn name(&self) -> PyResult<String> {
        Ok(self.lock()?.name().to_string())
    }

    /// Output names, in the order `step` expects `y`.
    #[getter]
    fn outputs(&self) -> PyResult<Vec<String>> {
        Ok(self.lock()?.outputs().to_vec())
    }

    /// Input names, in the order of `u`.
    #[getter]
    fn inputs(&self) -> PyResult<Vec<String>> {
        Ok(self.lock()?.inputs().to_vec())
    }

    /// Sample time, seconds.
    #[getter]
    fn sample_time(&self) -> PyResult<f64> {
        Ok(self.lock()?.sample_time())
    }

    /// Samples stepped since construction or the last reset.
    #[getter]
    fn steps(&self) -> PyResult<usize> {
        Ok(self.lock()?.steps())
    }

    /// The current references (NaN where an output has none).
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        Ok(self.lock()?.reference().to_vec().into_pyarray(py))
    }

    /// One sample: `y` measured outputs; `reference` new references (kept for later steps;
    /// a sequence with NaN for none, or a dict by output name); `measured` measured
    /// disturbances by parameter name (kept); `state` the plant state, read only by a
    /// state-feedback estimator (default: `y` where the outputs are the states, else NaN).
    #[pyo3(signature = (y, reference = None, measured = None, state = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        y: &Bound<'_, PyAny>,
        reference: Option<&Bound<'_, PyAny>>,
        measured: Option<BTreeMap<String, f64>>,
        state: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<StepResult> {
        let Self {
            online,
            outputs,
            state: state_buffer,
            buffer,
            ..
        } = self;
        let online = online.get_mut().map_err(|_| {
            StrataError::new_err("the controller failed in an earlier step; reset it")
        })?;
        let value_error = |e: strata::ControlError| PyValueError::new_err(e.to_string());
        let ny = online.outputs().len();
        vector(y, "y", ny, outputs)?;
        if let Some(reference) = reference {
            if let Ok(by_name) = reference.extract::<BTreeMap<String, f64>>() {
                for (name, value) in by_name {
                    online.set_reference_of(&name, value).map_err(value_error)?;
                }
            } else {
                vector(reference, "reference", ny, buffer)?;
                online.set_reference(buffer).map_err(value_error)?;
            }
        }
        for (name, value) in measured.into_iter().flatten() {
            online.set_measured(&name, value).map_err(value_error)?;
        }
        if let Some(state) = state {
            let n = online.states().len();
            vector(state, "state", n, state_buffer)?;
        }
        let k = online.steps();
        let result = online
            .step(outputs, state.map(|_| state_buffer.as_slice()))
            .map_err(|e| PyValueError::new_err(format!("step {k}: {e}")))?;
        let diagnostics = PyDict::new(py);
        for (name, value) in &result.diagnostics {
            diagnostics.set_item(*name, *value)?;
        }
        Ok(StepResult {
            u: result.input.clone().into_pyarray(py).into_any().unbind(),
            status: result.status.as_str(),
            iterations: result.iterations,
            diagnostics: diagnostics.unbind(),
        })
    }

    /// Sets the input actually applied at the last sample where it was not the answer of
    /// `step` (an operator in manual mode, a clipping actuator, another controller in charge):
    /// the next step's `u(k−1)`, seen by the estimator and the move penalty. `u` is a sequence
    /// in the order of `inputs`.
    fn set_applied_input(&mut self, u: &Bound<'_, PyAny>) -> PyResult<()> {
        let Self { online, buffer, .. } = self;
        let online = online.get_mut().map_err(|_| {
            StrataError::new_err("the controller failed in an earlier step; reset it")
        })?;
        let nu = online.inputs().len();
        vector(u, "u", nu, buffer)?;
        online
            .set_applied_input(buffer)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Prepares the next sample once the input of the last step is applied, while waiting
    /// for the next measurement: the preparation phase of a real-time iteration
    /// (`nlp_solver = "rti"`; the next `step` is then its feedback phase). Returns whether
    /// anything was prepared (`False` for controllers with nothing to prepare). Optional:
    /// without it the next step prepares for itself.
    fn prepare(&mut self) -> PyResult<bool> {
        let online = self.online.get_mut().map_err(|_| {
            StrataError::new_err("the controller failed in an earlier step; reset it")
        })?;
        online
            .prepare()
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Starts over as at construction: a fresh controller and estimator, the scenario's
    /// initial input and references; `state` (a dict by state name) replaces
    /// the scenario's initial state the estimator starts from.
    #[pyo3(signature = (state = None))]
    fn reset(&mut self, py: Python<'_>, state: Option<BTreeMap<String, f64>>) -> PyResult<()> {
        let text = match state {
            None => self.text.clone(),
            Some(state) => {
                let mut table: toml::Table = self
                    .text
                    .parse()
                    .map_err(|e| StrataError::new_err(format!("{}: {e}", self.file)))?;
                let initial = subtable(&mut table, "initial", "initial", &self.file)?;
                let entry = subtable(initial, "state", "initial.state", &self.file)?;
                for (name, value) in state {
                    entry.insert(name, toml::Value::Float(value));
                }
                table.to_string()
            }
        };
        let fresh = online(py, &text, &self.file)?;
        self.online = std::sync::Mutex::new(fresh);
        Ok(())
    }

    fn __repr__(&self) -> PyResult<String> {
        let online = self.lock()?;
        Ok(format!(
            "Controller('{}', outputs={:?}, inputs={:?}, steps={})",
            online.name(),
            online.outputs(),
            online.inputs(),
            online.steps()
        ))
    }
}

/// TOML text from JSON text (a scenario given as a Python dict).
#[pyfunction]
fn toml_from_json(json: &str) -> PyResult<String> {
    let value: serde_json::Value = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("the scenario dict: {e}")))?;
    toml::to_string(&value).map_err(|e| {
        PyValueError::new_err(format!(
            "the scenario dict cannot be written as TOML ({e}); accepted: str keys, numbers, str, bool, lists and dicts (no None)"
        ))
    })
}

#[pymodule]
fn _strata(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("StrataError", py.get_type::<StrataError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SimulationStopped", py.get_type::<SimulationStopped>())?;
    m.add_class::<RunOutput>()?;
    m.add_class::<StepResult>()?;
    m.add_class::<Controller>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(plants, m)?)?;
    m.add_function(wrap_pyfunction!(toml_from_json, m)?)?;
    Ok(())
}
