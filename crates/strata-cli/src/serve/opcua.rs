//! The OPC UA transport of `strata serve` (`--opcua ADDR`), through the async-opcua server
//! (docs/online.md, "OPC UA").
//!
//! The namespace `urn:strata:NAME` (`NAME` the scenario's `name`) holds one folder `NAME` with a
//! variable per measured output (`y.NAME`) and measured disturbance (`measured.NAME`),
//! written by the client; per reference (`reference.NAME`, writable with
//! `--writable-references`); per input (`u.NAME`, read only: the controller's answer); and
//! `status`, `iterations`, `compute_us`, `sample`, `non_finite_samples`, `unsolved_samples`,
//! `error` and one `diagnostics.NAME` per diagnostic of the controller (added at the first
//! step that reports it). Every value lives in one store behind a mutex, read and written
//! through the node manager's callbacks, so that a read never waits for a step of another
//! transport.
//!
//! Triggered mode: a write to `trigger` steps the controller with the measurements written
//! so far; the answer is published before the write is acknowledged. Periodic mode: the
//! server steps at the scenario's sample time on its own clock and publishes each answer at
//! the sample's start plus `--opcua-deadline`.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, mpsc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use opcua::server::address_space::{AccessLevel, ObjectBuilder, VariableBuilder};
use opcua::server::diagnostics::NamespaceMetadata;
use opcua::server::node_manager::memory::{SimpleNodeManager, simple_node_manager};
use opcua::server::{ANONYMOUS_USER_TOKEN_ID, ServerBuilder, ServerEndpoint, ServerUserToken};
use opcua::types::{DataTypeId, DataValue, NodeId, StatusCode, Variant};
use strata::online::OnlineController;

use super::SharedPlant;
use super::opcua_settings::{Mode, Settings};
use crate::error::CliError;

/// Largest users file read, bytes.
const MAX_USERS_BYTES: u64 = 64 * 1024;

/// At most this many OPC UA sessions at once.
const MAX_SESSIONS: usize = 16;

/// A scalar's place in the store, one per variable.
#[derive(Debug, Clone)]
enum Slot {
    Y(usize),
    Measured(usize),
    Reference(usize),
    U(usize),
    Status,
    Iterations,
    ComputeUs,
    Sample,
    NonFinite,
    Unsolved,
    Error,
    Trigger,
    Diagnostic(&'static str),
}

/// Every value the namespace shows.
struct Store {
    y: Vec<f64>,
    measured: Vec<f64>,
    reference: Vec<f64>,
    pending_measured: Vec<(usize, f64)>,
    pending_reference: Vec<(usize, f64)>,
    published: Published,
    trigger: Variant,
    /// Diagnostic names with a variable (or one on its way).
    announced: Vec<&'static str>,
}

/// The answer of one step, as published.
#[derive(Debug, Clone, Default)]
struct Published {
    u: Vec<f64>,
    status: String,
    iterations: u32,
    compute_us: f64,
    /// Index of the last sample answered; −1 before the first.
    sample: i64,
    diagnostics: Vec<(&'static str, f64)>,
    reference: Vec<f64>,
    non_finite_samples: u64,
    unsolved_samples: u64,
    error: String,
}

fn lock(store: &Mutex<Store>) -> MutexGuard<'_, Store> {
    // The store holds plain values: one left half-written by a panic is still readable.
    store
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Store {
    fn value(&self, slot: &Slot) -> Variant {
        let p = &self.published;
        match slot {
            Slot::Y(i) => Variant::Double(self.y[*i]),
            Slot::Measured(i) => Variant::Double(self.measured[*i]),
            Slot::Reference(i) => Variant::Double(p.reference[*i]),
            Slot::U(i) => Variant::Double(p.u.get(*i).copied().unwrap_or(f64::NAN)),
            Slot::Status => Variant::from(p.status.as_str()),
            Slot::Iterations => Variant::UInt32(p.iterations),
            Slot::ComputeUs => Variant::Double(p.compute_us),
            Slot::Sample => Variant::Int64(p.sample),
            Slot::NonFinite => Variant::UInt64(p.non_finite_samples),
            Slot::Unsolved => Variant::UInt64(p.unsolved_samples),
            Slot::Error => Variant::from(p.error.as_str()),
            Slot::Trigger => self.trigger.clone(),
            Slot::Diagnostic(name) => Variant::Double(
                p.diagnostics
                    .iter()
                    .find(|(n, _)| n == name)
                    .map_or(f64::NAN, |(_, v)| *v),
            ),
        }
    }
}

/// The number a client wrote: any OPC UA numeric scalar.
fn number(value: &Variant) -> Option<f64> {
    Some(match value {
        Variant::Double(v) => *v,
        Variant::Float(v) => f64::from(*v),
        Variant::SByte(v) => f64::from(*v),
        Variant::Byte(v) => f64::from(*v),
        Variant::Int16(v) => f64::from(*v),
        Variant::UInt16(v) => f64::from(*v),
        Variant::Int32(v) => f64::from(*v),
        Variant::UInt32(v) => f64::from(*v),
        Variant::Int64(v) => *v as f64,
        Variant::UInt64(v) => *v as f64,
        _ => return None,
    })
}

/// The OPC UA transport checked and bound, not yet serving.
pub(super) struct Prepared {
    settings: Settings,
    listener: std::net::TcpListener,
    local: SocketAddr,
    allow_remote: bool,
    users: Vec<(String, String)>,
    namespace: String,
    folder: String,
    outputs: Vec<String>,
    parameters: Vec<String>,
    inputs: Vec<String>,
    sample_time: f64,
    deadline: f64,
    initial_reference: Vec<f64>,
}

/// A running OPC UA transport.
pub(super) struct Running {
    thread: JoinHandle<Result<(), String>>,
    address: String,
}

impl Running {
    /// Waits until the server stops (it runs until the process is stopped).
    pub(super) fn wait(self) -> Result<(), CliError> {
        match self.thread.join() {
            Ok(Ok(())) => Ok(()),
            Ok(Err(message)) => Err(CliError::Serve {
                message: format!("--opcua {}: {message}", self.address),
            }),
            Err(_) => Err(CliError::Serve {
                message: format!("--opcua {}: the OPC UA server failed", self.address),
            }),
        }
    }
}

/// The users of `path`: one `USER:PASSWORD` per line; blank lines and `#` comments skipped.
fn read_users(path: &Path) -> Result<Vec<(String, String)>, CliError> {
    let text = super::read_small_file(path, MAX_USERS_BYTES)?;
    let bad = |line: usize, why: &str| CliError::Serve {
        message: format!(
            "--opcua-users `{}` line {line}: {why}; accepted: one USER:PASSWORD per line (a user name without `:`, a password of at least 8 characters), `#` comments, at most {MAX_USERS_BYTES} bytes",
            path.display()
        ),
    };
    if text.len() as u64 > MAX_USERS_BYTES {
        return Err(bad(0, "the file is too large"));
    }
    let mut users = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let Some((user, password)) = line.split_once(':') else {
            return Err(bad(i + 1, "no `:` between the user and the password"));
        };
        if user.is_empty() {
            return Err(bad(i + 1, "the user name is empty"));
        }
        if password.chars().count() < 8 {
            return Err(bad(i + 1, "the password is shorter than 8 characters"));
        }
        if users.iter().any(|(u, _): &(String, String)| u == user) {
            return Err(bad(i + 1, "the user is named twice"));
        }
        users.push((user.to_string(), password.to_string()));
    }
    if users.is_empty() {
        return Err(bad(0, "the file names no user"));
    }
    Ok(users)
}

impl Prepared {
    /// The PKI folder: `--opcua-pki`, or its default.
    fn pki_dir(&self) -> PathBuf {
        match (&self.settings.pki_dir, self.allow_remote) {
            (Some(dir), _) => dir.clone(),
            (None, true) => PathBuf::from("pki"),
            (None, false) => std::env::temp_dir().join("strata-serve-opcua-pki"),
        }
    }

    /// Checks the settings against the scenario and binds the address (loopback only unless
    /// `allow_remote`, which needs `--opcua-users`).
    pub(super) fn new(
        settings: &Settings,
        allow_remote: bool,
        online: &OnlineController,
    ) -> Result<Self, CliError> {
        let address = super::resolve("--opcua", &settings.address)?;
        if !address.ip().is_loopback() && !allow_remote {
            return Err(CliError::Serve {
                message: format!(
                    "--opcua {address} is not a loopback address; accepted: a loopback address (127.0.0.1:PORT), or --allow-remote with --opcua-users FILE (a Basic256Sha256 Sign&Encrypt endpoint with user names and passwords)"
                ),
            });
        }
        let users = match (&settings.users_file, allow_remote) {
            (Some(path), _) => read_users(path)?,
            (None, true) => {
                return Err(CliError::Serve {
                    message: "--allow-remote needs --opcua-users FILE with --opcua: remote OPC UA clients must log in on a Basic256Sha256 Sign&Encrypt endpoint; accepted: --allow-remote --opcua-users FILE".into(),
                });
            }
            (None, false) => Vec::new(),
        };
        let sample_time = online.sample_time();
        let deadline = settings.deadline.unwrap_or(0.5 * sample_time);
        if !(deadline.is_finite() && deadline >= 0.0 && deadline < sample_time) {
            return Err(CliError::Serve {
                message: format!(
                    "--opcua-deadline {deadline} is not accepted; accepted: seconds from 0 to less than the sample time {sample_time} s"
                ),
            });
        }
        if settings.deadline.is_some() && settings.mode != Mode::Periodic {
            return Err(CliError::Serve {
                message: "--opcua-deadline is for --opcua-mode periodic; accepted: --opcua-mode periodic --opcua-deadline SECONDS".into(),
            });
        }
        let listener = std::net::TcpListener::bind(address).map_err(|source| CliError::Listen {
            address: settings.address.clone(),
            source,
        })?;
        let local = listener.local_addr().map_err(|source| CliError::Listen {
            address: settings.address.clone(),
            source,
        })?;
        listener
            .set_nonblocking(true)
            .map_err(|source| CliError::Listen {
                address: settings.address.clone(),
                source,
            })?;
        let stem = online.scenario().name().to_string();
        Ok(Self {
            settings: settings.clone(),
            listener,
            local,
            allow_remote,
            users,
            namespace: format!("urn:strata:{stem}"),
            folder: stem,
            outputs: online.outputs().to_vec(),
            parameters: online.parameters().to_vec(),
            inputs: online.inputs().to_vec(),
            sample_time,
            deadline,
            initial_reference: online.reference().to_vec(),
        })
    }

    /// Starts the server on its own thread (and, in periodic mode, the sampling clock);
    /// returns once the namespace is built and the address printed.
    pub(super) fn start(self, plant: SharedPlant) -> Result<Running, CliError> {
        let address = self.settings.address.clone();
        let (ready, started) = mpsc::channel::<Result<(), String>>();
        let thread = std::thread::Builder::new()
            .name("strata-serve-opcua".into())
            .spawn(move || {
                let runtime = match tokio::runtime::Builder::new_multi_thread()
                    .worker_threads(2)
                    .enable_all()
                    .build()
                {
                    Ok(runtime) => runtime,
                    Err(e) => {
                        let message = format!("cannot start its runtime: {e}");
                        let _ = ready.send(Err(message.clone()));
                        return Err(message);
                    }
                };
                runtime.block_on(self.run(plant, ready))
            })
            .map_err(|e| CliError::Serve {
                message: format!("--opcua {address}: cannot start its thread: {e}"),
            })?;
        match started.recv() {
            Ok(Ok(())) => Ok(Running { thread, address }),
            Ok(Err(message)) => Err(CliError::Serve {
                message: format!("--opcua {address}: {message}"),
            }),
            Err(_) => Err(CliError::Serve {
                message: format!("--opcua {address}: the OPC UA server failed to start"),
            }),
        }
    }

    async fn run(
        self,
        plant: SharedPlant,
        ready: mpsc::Sender<Result<(), String>>,
    ) -> Result<(), String> {
        let fail = |message: String| {
            let _ = ready.send(Err(message.clone()));
            message
        };
        let listener = tokio::net::TcpListener::from_std(
            self.listener
                .try_clone()
                .map_err(|e| fail(format!("cannot use its socket: {e}")))?,
        )
        .map_err(|e| fail(format!("cannot use its socket: {e}")))?;
        let host = self.local.ip().to_string();
        let url = format!("opc.tcp://{host}:{}/", self.local.port());
        let mut builder = ServerBuilder::new()
            .application_name(format!("strata serve {}", self.folder))
            .application_uri(format!("urn:strata:serve:{}", self.folder))
            .product_uri("urn:strata")
            .host(host.clone())
            .port(self.local.port())
            .discovery_urls(vec![url.clone()])
            .pki_dir(self.pki_dir())
            .max_sessions(MAX_SESSIONS)
            .with_node_manager(simple_node_manager(
                NamespaceMetadata {
                    namespace_uri: self.namespace.clone(),
                    ..Default::default()
                },
                "strata",
            ));
        let user_ids: Vec<String> = (0..self.users.len()).map(|i| format!("user{i}")).collect();
        for ((user, password), id) in self.users.iter().zip(&user_ids) {
            builder = builder.add_user_token(
                id.clone(),
                ServerUserToken::user_pass(user.clone(), password.clone()),
            );
        }
        builder = if self.allow_remote {
            builder
                .create_sample_keypair(true)
                .certificate_path("own/cert.der")
                .private_key_path("private/private.pem")
                .trust_client_certs(false)
                .add_endpoint(
                    "basic256sha256_sign_encrypt",
                    ServerEndpoint::new_basic256sha256_sign_encrypt("/", &user_ids),
                )
                .default_endpoint("basic256sha256_sign_encrypt")
        } else {
            let mut ids = vec![ANONYMOUS_USER_TOKEN_ID.to_string()];
            ids.extend(user_ids.iter().cloned());
            builder
                .add_endpoint("none", ServerEndpoint::new_none("/", &ids))
                .default_endpoint("none")
        };
        let (server, handle) = builder
            .build()
            .map_err(|e| fail(format!("cannot build the server: {e}")))?;
        let manager = handle
            .node_managers()
            .get_of_type::<SimpleNodeManager>()
            .ok_or_else(|| fail("its node manager is missing".into()))?;
        let ns = handle
            .get_namespace_index(&self.namespace)
            .ok_or_else(|| fail(format!("namespace {} is missing", self.namespace)))?;
        let store = Arc::new(Mutex::new(Store {
            y: vec![f64::NAN; self.outputs.len()],
            measured: vec![f64::NAN; self.parameters.len()],
            reference: self.initial_reference.clone(),
            pending_measured: Vec::new(),
            pending_reference: Vec::new(),
            published: Published {
                status: "none".into(),
                sample: -1,
                reference: self.initial_reference.clone(),
                ..Published::default()
            },
            trigger: Variant::UInt32(0),
            announced: Vec::new(),
        }));
        let folder = NodeId::new(ns, self.folder.clone());
        let (diagnostics_tx, mut diagnostics_rx) =
            tokio::sync::mpsc::unbounded_channel::<&'static str>();
        {
            let space = manager.address_space();
            let mut space = space.write();
            ObjectBuilder::new(&folder, self.folder.as_str(), self.folder.as_str())
                .is_folder()
                .organized_by(NodeId::objects_folder_id())
                .insert(&mut *space);
            let mut add = |name: String, slot: Slot, writable: bool| {
                let id = NodeId::new(ns, name.clone());
                let initial = lock(&store).value(&slot);
                let data_type = match &slot {
                    Slot::Status | Slot::Error => DataTypeId::String,
                    Slot::Iterations | Slot::Trigger => DataTypeId::UInt32,
                    Slot::Sample => DataTypeId::Int64,
                    Slot::NonFinite | Slot::Unsolved => DataTypeId::UInt64,
                    _ => DataTypeId::Double,
                };
                let mut variable = VariableBuilder::new(&id, name.as_str(), name.as_str())
                    .data_type(data_type)
                    .value(initial)
                    .organized_by(folder.clone());
                if writable {
                    variable = variable.writable();
                } else {
                    variable = variable
                        .access_level(AccessLevel::CURRENT_READ)
                        .user_access_level(AccessLevel::CURRENT_READ);
                }
                variable.insert(&mut *space);
                let reader = Arc::clone(&store);
                let read_slot = slot.clone();
                manager
                    .inner()
                    .add_read_callback(id.clone(), move |_, _, _| {
                        Ok(DataValue::new_now(lock(&reader).value(&read_slot)))
                    });
                (id, slot)
            };
            let mut writable = Vec::new();
            for (i, name) in self.outputs.iter().enumerate() {
                writable.push(add(format!("y.{name}"), Slot::Y(i), true));
            }
            for (i, name) in self.parameters.iter().enumerate() {
                writable.push(add(format!("measured.{name}"), Slot::Measured(i), true));
            }
            for (i, name) in self.outputs.iter().enumerate() {
                let slot = Slot::Reference(i);
                let id = add(
                    format!("reference.{name}"),
                    slot,
                    self.settings.writable_references,
                );
                if self.settings.writable_references {
                    writable.push(id);
                }
            }
            for (i, name) in self.inputs.iter().enumerate() {
                add(format!("u.{name}"), Slot::U(i), false);
            }
            for (name, slot) in [
                ("status", Slot::Status),
                ("iterations", Slot::Iterations),
                ("compute_us", Slot::ComputeUs),
                ("sample", Slot::Sample),
                ("non_finite_samples", Slot::NonFinite),
                ("unsolved_samples", Slot::Unsolved),
                ("error", Slot::Error),
            ] {
                add(name.to_string(), slot, false);
            }
            if self.settings.mode == Mode::Triggered {
                let (id, _) = add("trigger".into(), Slot::Trigger, true);
                let (plant, store, tx) = (
                    Arc::clone(&plant),
                    Arc::clone(&store),
                    diagnostics_tx.clone(),
                );
                manager.inner().add_write_callback(id, move |value, _| {
                    let Some(written) = value.value else {
                        return StatusCode::BadTypeMismatch;
                    };
                    if !matches!(written, Variant::Boolean(_)) && number(&written).is_none() {
                        return StatusCode::BadTypeMismatch;
                    }
                    lock(&store).trigger = written;
                    let answer = compute(&plant, &store);
                    let good = answer.error.is_empty();
                    publish(&store, answer, &tx);
                    if let Some(mut plant) = super::lock(&plant) {
                        plant.prepare_after_answer();
                    }
                    if good {
                        StatusCode::Good
                    } else {
                        StatusCode::BadInvalidState
                    }
                });
            }
            for (id, slot) in writable {
                let store = Arc::clone(&store);
                manager.inner().add_write_callback(id, move |value, _| {
                    let Some(v) = value.value.as_ref().and_then(number) else {
                        return StatusCode::BadTypeMismatch;
                    };
                    let mut store = lock(&store);
                    match slot {
                        Slot::Y(i) => store.y[i] = v,
                        Slot::Measured(i) => {
                            if !v.is_finite() {
                                return StatusCode::BadOutOfRange;
                            }
                            store.measured[i] = v;
                            store.pending_measured.push((i, v));
                        }
                        Slot::Reference(i) => {
                            store.reference[i] = v;
                            store.pending_reference.push((i, v));
                        }
                        _ => return StatusCode::BadNotWritable,
                    }
                    StatusCode::Good
                });
            }
        }
        // Diagnostics get a variable the first time a step reports them, outside the
        // write that stepped (the address space is locked during a write).
        {
            let manager = Arc::clone(&manager);
            let store = Arc::clone(&store);
            let folder = folder.clone();
            tokio::spawn(async move {
                while let Some(name) = diagnostics_rx.recv().await {
                    let id = NodeId::new(ns, format!("diagnostics.{name}"));
                    let browse = format!("diagnostics.{name}");
                    {
                        let space = manager.address_space();
                        let mut space = space.write();
                        VariableBuilder::new(&id, browse.as_str(), browse.as_str())
                            .data_type(DataTypeId::Double)
                            .value(Variant::Double(f64::NAN))
                            .access_level(AccessLevel::CURRENT_READ)
                            .user_access_level(AccessLevel::CURRENT_READ)
                            .organized_by(folder.clone())
                            .insert(&mut *space);
                    }
                    let reader = Arc::clone(&store);
                    manager.inner().add_read_callback(id, move |_, _, _| {
                        Ok(DataValue::new_now(
                            lock(&reader).value(&Slot::Diagnostic(name)),
                        ))
                    });
                }
            });
        }
        if self.settings.mode == Mode::Periodic {
            let (plant, store, tx) = (Arc::clone(&plant), Arc::clone(&store), diagnostics_tx);
            let (sample_time, deadline) = (self.sample_time, self.deadline);
            std::thread::Builder::new()
                .name("strata-serve-opcua-clock".into())
                .spawn(move || periodic(&plant, &store, &tx, sample_time, deadline))
                .map_err(|e| fail(format!("cannot start its clock: {e}")))?;
        }
        crate::console::say(&format!(
            "opcua on {url}: namespace {}, mode {}, security {}",
            self.namespace,
            match self.settings.mode {
                Mode::Triggered => "triggered",
                Mode::Periodic => "periodic",
            },
            if self.allow_remote {
                "Basic256Sha256 SignAndEncrypt, user and password"
            } else {
                "None (loopback)"
            }
        ));
        let _ = ready.send(Ok(()));
        server.run_with(listener).await
    }
}

/// One step with the measurements in the store; the answer, not yet published.
fn compute(plant: &SharedPlant, store: &Mutex<Store>) -> Published {
    let (y, measured, reference) = {
        let mut store = lock(store);
        (
            store.y.clone(),
            std::mem::take(&mut store.pending_measured),
            std::mem::take(&mut store.pending_reference),
        )
    };
    let Some(mut plant) = super::lock(plant) else {
        let mut answer = lock(store).published.clone();
        answer.error =
            "the controller failed in an earlier step; restart the server or send a line-protocol {\"reset\": true}".into();
        return answer;
    };
    plant.y.copy_from_slice(&y);
    for (i, v) in reference {
        let name = plant.online.outputs()[i].clone();
        let _ = plant.online.set_reference_of(&name, v);
    }
    for (i, v) in measured {
        let name = plant.online.parameters()[i].clone();
        let _ = plant.online.set_measured(&name, v);
    }
    let stepped = plant.step(None);
    let result = plant.online.last();
    let mut answer = Published {
        u: result.input.clone(),
        status: result.status.as_str().to_string(),
        iterations: u32::try_from(result.iterations).unwrap_or(u32::MAX),
        compute_us: 0.0,
        sample: -1,
        diagnostics: result.diagnostics.clone(),
        reference: plant.online.reference().to_vec(),
        non_finite_samples: plant.non_finite_samples,
        unsolved_samples: plant.unsolved_samples,
        error: String::new(),
    };
    match stepped {
        Ok(stepped) => {
            answer.compute_us = stepped.compute_us;
            answer.sample = i64::try_from(stepped.sample).unwrap_or(i64::MAX);
        }
        Err(message) => {
            drop(plant);
            let previous = lock(store).published.clone();
            answer = Published {
                error: message,
                ..previous
            };
        }
    }
    answer
}

/// Makes `answer` what the namespace shows; announces new diagnostics.
fn publish(
    store: &Mutex<Store>,
    answer: Published,
    diagnostics: &tokio::sync::mpsc::UnboundedSender<&'static str>,
) {
    let mut store = lock(store);
    for &(name, _) in &answer.diagnostics {
        if !store.announced.contains(&name) {
            store.announced.push(name);
            let _ = diagnostics.send(name);
        }
    }
    store.published = answer;
}

/// The sampling clock of periodic mode: sample `k` starts at `k·Ts` after the start, its
/// answer is published at `k·Ts + deadline` (or when it is ready, if later); a sample whose
/// start has passed while an earlier one was computed is skipped and logged.
fn periodic(
    plant: &SharedPlant,
    store: &Mutex<Store>,
    diagnostics: &tokio::sync::mpsc::UnboundedSender<&'static str>,
    sample_time: f64,
    deadline: f64,
) {
    let start = Instant::now();
    let at = |k: u64, offset: f64| start + Duration::from_secs_f64(k as f64 * sample_time + offset);
    let mut k: u64 = 0;
    loop {
        let begin = at(k, 0.0);
        if let Some(wait) = begin.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let answer = compute(plant, store);
        let due = at(k, deadline);
        match due.checked_duration_since(Instant::now()) {
            Some(wait) => std::thread::sleep(wait),
            None => crate::console::warn(&format!(
                "strata serve: opcua periodic sample {k} published {:.0} µs past its deadline",
                Instant::now().duration_since(due).as_secs_f64() * 1e6
            )),
        }
        publish(store, answer, diagnostics);
        if let Some(mut plant) = super::lock(plant) {
            plant.prepare_after_answer();
        }
        let next = (start.elapsed().as_secs_f64() / sample_time).floor() as u64 + 1;
        if next > k + 1 {
            crate::console::warn(&format!(
                "strata serve: opcua periodic samples {} to {} skipped: sample {k} ran past their start",
                k + 1,
                next - 1
            ));
        }
        k = next.max(k + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_users_file_is_checked_line_by_line() {
        let dir = std::env::temp_dir().join(format!("strata-opcua-users-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("users");
        std::fs::write(
            &file,
            "# operators\nalice:correct horse\n\nbob:battery staple\n",
        )
        .unwrap();
        let users = read_users(&file).unwrap();
        assert_eq!(users[1], ("bob".into(), "battery staple".into()));
        for (text, why) in [
            ("alice\n", "no `:`"),
            ("alice:short\n", "shorter than 8"),
            (":password1\n", "empty"),
            ("a:password1\na:password2\n", "twice"),
            ("# none\n", "names no user"),
        ] {
            std::fs::write(&file, text).unwrap();
            let message = read_users(&file).unwrap_err().to_string();
            assert!(message.contains(why), "{text:?}: {message}");
        }
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn numbers_of_every_numeric_type_are_read_and_others_refused() {
        assert_eq!(number(&Variant::Int32(3)), Some(3.0));
        assert_eq!(number(&Variant::Float(0.5)), Some(0.5));
        assert_eq!(number(&Variant::from("3")), None);
        assert_eq!(number(&Variant::Boolean(true)), None);
    }
}
