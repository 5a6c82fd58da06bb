//! `strata serve SCENARIO`: the scenario's controller and estimator on a live plant, over a
//! line protocol (`--listen`, newline-delimited JSON over TCP) and/or OPC UA (`--opcua`);
//! docs/online.md.
//!
//! One controller for one plant, shared by every transport and connection behind a mutex, so
//! that every client sees the same sample counter. What a step does (count a non-finite
//! measurement, step under the controller's time budget, log a status other than `solved` or
//! `open`) is here, once; the transports only carry values in and out.

mod line;
#[cfg(feature = "opcua")]
mod opcua;
#[cfg(not(feature = "opcua"))]
#[path = "opcua_absent.rs"]
mod opcua;
mod opcua_settings;

use std::path::Path;
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use strata::StrataError;
use strata::control::ControlStatus;
use strata::online::OnlineController;
use strata::scenario::Scenario;

use crate::error::CliError;

pub use self::line::Settings as LineSettings;
pub use self::opcua_settings::{Mode as OpcuaMode, Settings as OpcuaSettings};

/// The line protocol's address when no transport is named.
pub const DEFAULT_LISTEN: &str = "127.0.0.1:7700";

/// The settings of `strata serve`, each with its command-line flag.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The line protocol's settings; `listen` is `None` when only OPC UA is served.
    pub line: LineSettings,
    /// `--opcua ADDR` and its settings, if OPC UA is served.
    pub opcua: Option<OpcuaSettings>,
    /// `--allow-remote`: bind to addresses other than loopback (each transport then needs
    /// its credentials: `--token-file`, `--opcua-users`).
    pub allow_remote: bool,
    /// `--cpu N`: the CPU the whole server runs on; `None`: wherever the system schedules it.
    pub cpu: Option<usize>,
}

/// The controller of the plant and what the server counts of it.
pub(crate) struct Plant {
    pub(crate) online: OnlineController,
    /// Measured outputs of the next step, in the order of `online.outputs()`.
    pub(crate) y: Vec<f64>,
    /// Samples answered with a non-finite or missing measurement.
    pub(crate) non_finite_samples: u64,
    /// Samples whose status was neither `solved` nor `open` (as `strata run` counts them).
    pub(crate) unsolved_samples: u64,
    /// A step was answered and the next sample not yet prepared.
    preparation_due: bool,
}

/// What one step reports beside `online.last()`.
pub(crate) struct Stepped {
    /// Index `k` of the sample answered.
    pub(crate) sample: usize,
    /// The controller's own time, µs.
    pub(crate) compute_us: f64,
}

impl Plant {
    fn new(online: OnlineController) -> Self {
        let ny = online.outputs().len();
        Self {
            online,
            y: vec![f64::NAN; ny],
            non_finite_samples: 0,
            unsolved_samples: 0,
            preparation_due: false,
        }
    }

    /// One sample with the measurements in `self.y` (and the references and measured
    /// disturbances already set): counts a non-finite measurement, steps the controller
    /// (under its own time budget) and logs to stderr a status other than `solved` or `open`.
    /// An error is the controller refusing the observation, with the sample and time.
    pub(crate) fn step(&mut self, state: Option<&[f64]>) -> Result<Stepped, String> {
        if self.y.iter().any(|v| !v.is_finite()) {
            self.non_finite_samples += 1;
        }
        let sample = self.online.steps();
        let time = sample as f64 * self.online.sample_time();
        let started = Instant::now();
        let stepped = self.online.step(&self.y, state).map(|_| ());
        let compute_us = started.elapsed().as_secs_f64() * 1e6;
        stepped.map_err(|e| format!("sample {sample} (t = {time} s): {e}"))?;
        self.preparation_due = true;
        let result = self.online.last();
        if !matches!(result.status, ControlStatus::Solved | ControlStatus::Open) {
            self.unsolved_samples += 1;
            let wall = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64());
            crate::console::warn(&format!(
                "strata serve: sample {sample} (t = {time} s, unix time {wall:.3}): status {}, {} iterations, {compute_us:.0} µs",
                result.status.as_str(),
                result.iterations
            ));
        }
        Ok(Stepped { sample, compute_us })
    }

    /// Once a step's answer is out: prepares the next sample (a real-time iteration's
    /// preparation phase, outside the latency between measurement and input; nothing for
    /// other controllers). A failure is logged; the next step prepares for itself.
    pub(crate) fn prepare_after_answer(&mut self) {
        if !std::mem::take(&mut self.preparation_due) {
            return;
        }
        if let Err(e) = self.online.prepare() {
            crate::console::warn(&format!(
                "strata serve: preparing sample {}: {e}",
                self.online.steps()
            ));
        }
    }
}

/// The plant every transport steps.
pub(crate) type SharedPlant = Arc<Mutex<Plant>>;

/// The plant behind `shared`, or `None` if a step panicked while holding it (until a reset).
pub(crate) fn lock(shared: &SharedPlant) -> Option<std::sync::MutexGuard<'_, Plant>> {
    shared.lock().ok()
}

/// Runs the server until the process is stopped.
pub fn serve(
    scenario: &Path,
    settings: &[(String, String)],
    mut serve_settings: Settings,
) -> Result<ExitCode, CliError> {
    if serve_settings.line.listen.is_none() && serve_settings.opcua.is_none() {
        serve_settings.line.listen = Some(DEFAULT_LISTEN.to_string());
    }
    if serve_settings.line.listen.is_some() {
        serve_settings.line.validate(serve_settings.allow_remote)?;
    }
    if let Some(cpu) = serve_settings.cpu {
        pin_to(cpu)?;
    }
    let online = load(scenario, settings)?;
    let opcua = match &serve_settings.opcua {
        Some(opcua_settings) => Some(opcua::Prepared::new(
            opcua_settings,
            serve_settings.allow_remote,
            &online,
        )?),
        None => None,
    };
    let line = match &serve_settings.line.listen {
        Some(_) => Some(line::Prepared::new(
            &serve_settings.line,
            serve_settings.allow_remote,
            &online,
            scenario,
        )?),
        None => None,
    };
    let plant: SharedPlant = Arc::new(Mutex::new(Plant::new(online)));
    let opcua = opcua
        .map(|prepared| prepared.start(Arc::clone(&plant)))
        .transpose()?;
    if let Some(line) = line {
        line.run(plant);
    }
    if let Some(opcua) = opcua {
        opcua.wait()?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Pins the calling thread, and so every thread it starts after (the connections, the OPC UA
/// runtime), to CPU `cpu`.
fn pin_to(cpu: usize) -> Result<(), CliError> {
    let cores = core_affinity::get_core_ids().unwrap_or_default();
    let refused = |why: &str| CliError::Serve {
        message: format!("--cpu {cpu}: {why}"),
    };
    let Some(core) = cores.iter().find(|core| core.id == cpu) else {
        return Err(if cores.is_empty() {
            refused("this system does not let a process choose its CPUs; accepted: no --cpu")
        } else {
            refused(&format!(
                "no such CPU; accepted: one of {} (the CPUs this process may run on)",
                cores
                    .iter()
                    .map(|core| core.id.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        });
    };
    if core_affinity::set_for_current(*core) {
        Ok(())
    } else {
        Err(refused(
            "the system refused to pin the server to it; accepted: a CPU this process may use",
        ))
    }
}

/// The scenario `path` with the `--set` keys applied, as an online controller.
fn load(path: &Path, settings: &[(String, String)]) -> Result<OnlineController, CliError> {
    let text = crate::run::read_scenario(path)?;
    let file = path.display().to_string();
    let scenario_error = |source| CliError::Scenario {
        path: path.to_path_buf(),
        source,
    };
    let text = if settings.is_empty() {
        text
    } else {
        strata::sweep::with_keys(&text, settings)
            .map_err(|source| CliError::setting(path, settings, source))?
    };
    let scenario = Scenario::from_toml_str(&text, &file).map_err(scenario_error)?;
    OnlineController::from_scenario(scenario).map_err(|e| match e {
        StrataError::Scenario(source) => scenario_error(source),
        other => CliError::Serve {
            message: format!("{file}: {other}"),
        },
    })
}

/// The one address `text` names, for the flag `flag`.
pub(crate) fn resolve(flag: &str, text: &str) -> Result<std::net::SocketAddr, CliError> {
    use std::net::ToSocketAddrs;
    let bad = |why: String| CliError::Serve {
        message: format!(
            "{flag} `{text}`: {why}; accepted: HOST:PORT such as 127.0.0.1:7700 (port 0: any free port)"
        ),
    };
    let mut addresses = text.to_socket_addrs().map_err(|e| bad(e.to_string()))?;
    addresses
        .next()
        .ok_or_else(|| bad("it names no address".into()))
}

/// Reads at most `limit` bytes of `path` as text.
pub(crate) fn read_small_file(path: &Path, limit: u64) -> Result<String, CliError> {
    use std::io::Read;
    let error = |source| CliError::Read {
        path: path.to_path_buf(),
        source,
    };
    let mut text = String::new();
    std::fs::File::open(path)
        .map_err(error)?
        .take(limit + 1)
        .read_to_string(&mut text)
        .map_err(error)?;
    Ok(text)
}
