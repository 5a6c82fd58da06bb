//! The line protocol of `strata serve` (`--listen ADDR`): newline-delimited JSON over TCP
//! (docs/online.md).
//!
//! A thread per connection, their number bounded, all stepping the one shared plant. Each
//! request is one line, each answer one line; an error is answered
//! `{"error": {"code": …, "message": …}}` and the connection kept. A client that sends
//! garbage, too much, too fast or disconnects mid-message only loses its own answers.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, ErrorKind, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use serde::Deserialize;
use serde_json::{Map, Value, json};
use strata::online::OnlineController;

use super::{Plant, SharedPlant};
use crate::error::CliError;

/// The settings of the line protocol, each with its command-line flag.
#[derive(Debug, Clone)]
pub struct Settings {
    /// `--listen`: address to bind; `None`: no line protocol (only OPC UA).
    pub listen: Option<String>,
    /// `--token-file`: a file whose text (trimmed) every connection must present.
    pub token_file: Option<PathBuf>,
    /// `--max-message-bytes`: the largest request line, bytes.
    pub max_message_bytes: usize,
    /// `--max-connections`: connections served at once; more are refused with an answer.
    pub max_connections: usize,
    /// `--max-rate`: requests per second per connection (a burst of one second's worth is
    /// allowed); more are answered `rate_limited` without reaching the controller.
    pub max_rate: f64,
    /// `--idle-timeout`: seconds a connection may stay silent (or not read its answers)
    /// before it is closed.
    pub idle_timeout: f64,
}

impl Settings {
    /// Checks every setting, naming the flag and what is accepted.
    pub(super) fn validate(&self, allow_remote: bool) -> Result<(), CliError> {
        let bad = |flag: &str, value: String, accepted: &str| CliError::Serve {
            message: format!("{flag} {value} is not accepted; accepted: {accepted}"),
        };
        if !(64..=16 * 1024 * 1024).contains(&self.max_message_bytes) {
            return Err(bad(
                "--max-message-bytes",
                self.max_message_bytes.to_string(),
                "64 to 16777216 bytes",
            ));
        }
        if !(1..=4096).contains(&self.max_connections) {
            return Err(bad(
                "--max-connections",
                self.max_connections.to_string(),
                "1 to 4096",
            ));
        }
        if !(self.max_rate.is_finite() && self.max_rate > 0.0) {
            return Err(bad(
                "--max-rate",
                self.max_rate.to_string(),
                "a positive number of requests per second",
            ));
        }
        if !(self.idle_timeout.is_finite() && self.idle_timeout > 0.0) {
            return Err(bad(
                "--idle-timeout",
                self.idle_timeout.to_string(),
                "a positive number of seconds",
            ));
        }
        if allow_remote && self.token_file.is_none() {
            return Err(CliError::Serve {
                message: "--allow-remote needs --token-file FILE: remote clients of the line protocol must present its token; accepted: --allow-remote --token-file FILE".into(),
            });
        }
        Ok(())
    }
}

/// Largest token file read, bytes.
const MAX_TOKEN_BYTES: u64 = 4096;

/// What every connection thread shares.
struct Shared {
    plant: SharedPlant,
    token: Option<String>,
    settings: Settings,
    connections: AtomicUsize,
}

/// The line protocol bound to its address, not yet serving.
pub(super) struct Prepared {
    listener: TcpListener,
    token: Option<String>,
    settings: Settings,
}

impl Prepared {
    /// Binds the address (loopback only unless `allow_remote`) and prints
    /// `listening on ADDRESS: …`.
    pub(super) fn new(
        settings: &Settings,
        allow_remote: bool,
        online: &OnlineController,
        scenario: &Path,
    ) -> Result<Self, CliError> {
        let listen = settings
            .listen
            .clone()
            .unwrap_or_else(|| super::DEFAULT_LISTEN.to_string());
        let address = super::resolve("--listen", &listen)?;
        if !address.ip().is_loopback() && !allow_remote {
            return Err(CliError::Serve {
                message: format!(
                    "--listen {address} is not a loopback address; accepted: a loopback address (127.0.0.1:PORT, [::1]:PORT), or --allow-remote with --token-file to accept remote clients"
                ),
            });
        }
        let token = settings.token_file.as_deref().map(read_token).transpose()?;
        let listener = TcpListener::bind(address).map_err(|source| CliError::Listen {
            address: listen.clone(),
            source,
        })?;
        let local = listener.local_addr().map_err(|source| CliError::Listen {
            address: listen.clone(),
            source,
        })?;
        crate::console::say(&format!(
            "listening on {local}: controller {} of `{}`, outputs {}, inputs {}, sample time {} s",
            online.name(),
            scenario.display(),
            online.outputs().join(", "),
            online.inputs().join(", "),
            online.sample_time()
        ));
        Ok(Self {
            listener,
            token,
            settings: settings.clone(),
        })
    }

    /// Serves until the process is stopped.
    pub(super) fn run(self, plant: SharedPlant) {
        let shared = Arc::new(Shared {
            plant,
            token: self.token,
            settings: self.settings,
            connections: AtomicUsize::new(0),
        });
        for stream in self.listener.incoming() {
            let Ok(mut stream) = stream else {
                // A connection reset before it was accepted, or out of descriptors: the
                // others go on; a short pause keeps a descriptor shortage from spinning.
                std::thread::sleep(Duration::from_millis(5));
                continue;
            };
            let active = shared.connections.fetch_add(1, Ordering::SeqCst);
            if active >= shared.settings.max_connections {
                shared.connections.fetch_sub(1, Ordering::SeqCst);
                let _ = stream.set_write_timeout(Some(Duration::from_millis(100)));
                let _ = stream.write_all(
                    error_line(
                        "too_many_connections",
                        &format!(
                            "the server serves at most {} connections at once (--max-connections); try again later",
                            shared.settings.max_connections
                        ),
                    )
                    .as_bytes(),
                );
                continue;
            }
            let spawned = std::thread::Builder::new()
                .name("strata-serve-connection".into())
                .spawn({
                    let shared = Arc::clone(&shared);
                    move || {
                        connection(stream, &shared);
                        shared.connections.fetch_sub(1, Ordering::SeqCst);
                    }
                });
            if spawned.is_err() {
                shared.connections.fetch_sub(1, Ordering::SeqCst);
            }
        }
    }
}

/// The token of `path`: its text without surrounding white space, not empty.
fn read_token(path: &Path) -> Result<String, CliError> {
    let text = super::read_small_file(path, MAX_TOKEN_BYTES)?;
    let token = text.trim();
    if token.is_empty() || text.len() as u64 > MAX_TOKEN_BYTES {
        return Err(CliError::Serve {
            message: format!(
                "--token-file `{}`: accepted: a file holding one token of 1 to {MAX_TOKEN_BYTES} bytes (for example 32 random bytes in hex)",
                path.display()
            ),
        });
    }
    Ok(token.to_string())
}

/// `a == b` in a time that does not depend on where they differ.
fn same_token(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    let mut differ = a.len() ^ b.len();
    for i in 0..a.len().max(b.len()) {
        let x = a.get(i).copied().unwrap_or(0);
        let y = b.get(i).copied().unwrap_or(0);
        differ |= usize::from(x ^ y);
    }
    differ == 0
}

/// The answer line `{"error": {"code": code, "message": message}}`.
fn error_line(code: &str, message: &str) -> String {
    let mut line = json!({"error": {"code": code, "message": message}}).to_string();
    line.push('\n');
    line
}

/// A request line, every field optional.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    token: Option<String>,
    ping: Option<bool>,
    reset: Option<bool>,
    y: Option<BTreeMap<String, Option<f64>>>,
    reference: Option<BTreeMap<String, Option<f64>>>,
    measured: Option<BTreeMap<String, f64>>,
    state: Option<BTreeMap<String, f64>>,
    /// The inputs actually applied at the last sample, where they were not the answer.
    applied: Option<BTreeMap<String, f64>>,
}

/// An error answer.
struct Failure {
    code: &'static str,
    message: String,
}

fn failure(code: &'static str, message: impl Into<String>) -> Failure {
    Failure {
        code,
        message: message.into(),
    }
}

/// A per-connection token bucket: `rate` requests per second, a burst of `rate`.
struct Bucket {
    rate: f64,
    tokens: f64,
    last: Instant,
}

impl Bucket {
    fn new(rate: f64) -> Self {
        Self {
            rate,
            tokens: rate.max(1.0),
            last: Instant::now(),
        }
    }

    fn take(&mut self) -> bool {
        let now = Instant::now();
        let refill = now.duration_since(self.last).as_secs_f64() * self.rate;
        self.tokens = (self.tokens + refill).min(self.rate.max(1.0));
        self.last = now;
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

/// How reading one line ended.
enum Line {
    /// A complete line (without its newline) in the buffer.
    Complete,
    /// A line longer than the limit, skipped up to its newline.
    TooLong,
    /// The client closed the connection (a partial line is dropped) or went silent.
    Closed,
}

/// Reads one line of at most `limit` bytes into `line`; a longer one is skipped to its end.
fn read_line(reader: &mut impl BufRead, line: &mut Vec<u8>, limit: usize) -> Line {
    line.clear();
    let mut too_long = false;
    loop {
        let available = match reader.fill_buf() {
            Ok([]) => return Line::Closed,
            Ok(bytes) => bytes,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(_) => return Line::Closed,
        };
        let (chunk, found) = match available.iter().position(|&b| b == b'\n') {
            Some(i) => (&available[..i], Some(i)),
            None => (available, None),
        };
        if !too_long {
            if line.len() + chunk.len() > limit {
                too_long = true;
                line.clear();
            } else {
                line.extend_from_slice(chunk);
            }
        }
        let used = found.map_or(available.len(), |i| i + 1);
        reader.consume(used);
        if found.is_some() {
            return if too_long {
                Line::TooLong
            } else {
                Line::Complete
            };
        }
    }
}

/// Serves one connection until the client closes it, goes silent past the idle timeout or
/// stops reading its answers.
fn connection(stream: TcpStream, shared: &Shared) {
    let idle = Duration::from_secs_f64(shared.settings.idle_timeout);
    let _ = stream.set_read_timeout(Some(idle));
    let _ = stream.set_write_timeout(Some(idle));
    let _ = stream.set_nodelay(true);
    let Ok(mut writer) = stream.try_clone() else {
        return;
    };
    let mut reader = BufReader::with_capacity(8192, stream);
    let mut line = Vec::with_capacity(1024);
    let mut bucket = Bucket::new(shared.settings.max_rate);
    let mut authenticated = shared.token.is_none();
    let limit = shared.settings.max_message_bytes;
    loop {
        let answer = match read_line(&mut reader, &mut line, limit) {
            Line::Closed => return,
            Line::TooLong => error_line(
                "message_too_large",
                &format!(
                    "a request is one line of at most {limit} bytes (--max-message-bytes); the line was skipped"
                ),
            ),
            Line::Complete if line.iter().all(u8::is_ascii_whitespace) => continue,
            Line::Complete if !bucket.take() => error_line(
                "rate_limited",
                &format!(
                    "at most {} requests per second on a connection (--max-rate); the request was not served",
                    shared.settings.max_rate
                ),
            ),
            Line::Complete => match answer(&line, shared, &mut authenticated) {
                Ok(mut text) => {
                    text.push('\n');
                    text
                }
                Err(f) => error_line(f.code, &f.message),
            },
        };
        if writer.write_all(answer.as_bytes()).is_err() {
            return;
        }
        if let Some(mut plant) = super::lock(&shared.plant) {
            plant.prepare_after_answer();
        }
    }
}

/// The answer to one request line (without its newline).
fn answer(line: &[u8], shared: &Shared, authenticated: &mut bool) -> Result<String, Failure> {
    let request: Request = serde_json::from_slice(line).map_err(|e| {
        failure(
            "malformed",
            format!(
                "the request is not accepted: {e}; accepted: one JSON object per line, such as {{\"y\": {{\"OUTPUT\": 1.0}}, \"reference\": {{\"OUTPUT\": 2.0}}, \"measured\": {{\"PARAMETER\": 3.0}}}}, {{\"reset\": true}}, {{\"ping\": true}} or {{\"token\": \"…\"}}"
            ),
        )
    })?;
    if let (Some(expected), Some(given)) = (&shared.token, &request.token) {
        if !same_token(expected, given) {
            return Err(failure("unauthorized", "the token is not the server's"));
        }
        *authenticated = true;
    }
    if !*authenticated {
        return Err(failure(
            "unauthorized",
            "this server needs a token: send {\"token\": \"…\"} first, or a \"token\" in every request",
        ));
    }
    let mut plant = match shared.plant.lock() {
        Ok(plant) => plant,
        Err(poisoned) if request.reset == Some(true) => {
            shared.plant.clear_poison();
            poisoned.into_inner()
        }
        Err(_) => {
            return Err(failure(
                "controller_failed",
                "the controller failed in an earlier step; send {\"reset\": true}",
            ));
        }
    };
    if request.reset == Some(true) {
        plant.online.reset().map_err(|e| {
            failure(
                "controller_failed",
                format!("the controller could not be built again: {e}"),
            )
        })?;
        return Ok(json!({"reset": true, "sample": 0}).to_string());
    }
    if request.y.is_none() {
        if request.reference.is_some()
            || request.measured.is_some()
            || request.state.is_some()
            || request.applied.is_some()
        {
            return Err(failure(
                "bad_request",
                "references, measured disturbances, a state and applied inputs come with the measurements `y` of a sample; accepted: {\"y\": {…}, \"reference\": {…}, \"measured\": {…}, \"applied\": {…}}",
            ));
        }
        return match (request.ping, request.token) {
            (Some(true), _) => Ok(json!({
                "pong": true,
                "sample": plant.online.steps(),
                "non_finite_samples": plant.non_finite_samples,
                "unsolved_samples": plant.unsolved_samples,
            })
            .to_string()),
            (None, Some(_)) => Ok(json!({"authenticated": true}).to_string()),
            _ => Err(failure(
                "bad_request",
                "nothing to do; accepted: {\"y\": {…}}, {\"reset\": true}, {\"ping\": true} or {\"token\": \"…\"}",
            )),
        };
    }
    step(&mut plant, &request)
}

/// `names` of `what` that are not in `known`, as an error naming the first.
fn check_names<'a>(
    what: &str,
    mut names: impl Iterator<Item = &'a String>,
    known: &[String],
    kind: &str,
) -> Result<(), Failure> {
    match names.find(|n| !known.contains(n)) {
        None => Ok(()),
        Some(name) => Err(failure(
            "unknown_name",
            format!(
                "`{what}` names `{name}`; accepted: one of the {kind} {}",
                known.join(", ")
            ),
        )),
    }
}

/// One sample: every name is checked before anything is set, so that a refused request
/// changes nothing.
fn step(plant: &mut Plant, request: &Request) -> Result<String, Failure> {
    let online = &plant.online;
    let empty = BTreeMap::new();
    let y = request.y.as_ref().unwrap_or(&empty);
    check_names("y", y.keys(), online.outputs(), "outputs")?;
    if let Some(reference) = &request.reference {
        check_names("reference", reference.keys(), online.outputs(), "outputs")?;
    }
    if let Some(measured) = &request.measured {
        check_names(
            "measured",
            measured.keys(),
            online.parameters(),
            "plant parameters",
        )?;
        if let Some((name, _)) = measured.iter().find(|(_, v)| !v.is_finite()) {
            return Err(failure(
                "bad_request",
                format!("`measured.{name}` is not a finite number; accepted: a number"),
            ));
        }
    }
    let applied = match &request.applied {
        None => None,
        Some(by_name) => {
            check_names("applied", by_name.keys(), online.inputs(), "inputs")?;
            let mut applied = Vec::with_capacity(online.inputs().len());
            for name in online.inputs() {
                match by_name.get(name) {
                    Some(v) if v.is_finite() => applied.push(*v),
                    Some(_) => {
                        return Err(failure(
                            "bad_request",
                            format!("`applied.{name}` is not a finite number; accepted: a number"),
                        ));
                    }
                    None => {
                        return Err(failure(
                            "bad_request",
                            format!(
                                "`applied` has no `{name}`; accepted: every input ({})",
                                online.inputs().join(", ")
                            ),
                        ));
                    }
                }
            }
            Some(applied)
        }
    };
    let state = match &request.state {
        None => None,
        Some(by_name) => {
            check_names("state", by_name.keys(), online.states(), "states")?;
            let state: Vec<f64> = online
                .states()
                .iter()
                .map(|n| by_name.get(n).copied().unwrap_or(f64::NAN))
                .collect();
            Some(state)
        }
    };
    for (i, name) in online.outputs().iter().enumerate() {
        plant.y[i] = y.get(name).copied().flatten().unwrap_or(f64::NAN);
    }
    let online = &mut plant.online;
    for (name, value) in request.reference.iter().flatten() {
        let _ = online.set_reference_of(name, value.unwrap_or(f64::NAN));
    }
    for (name, value) in request.measured.iter().flatten() {
        let _ = online.set_measured(name, *value);
    }
    if let Some(applied) = &applied {
        online
            .set_applied_input(applied)
            .map_err(|e| failure("bad_request", e.to_string()))?;
    }
    let super::Stepped { sample, compute_us } = plant
        .step(state.as_deref())
        .map_err(|message| failure("controller_error", message))?;
    let online = &plant.online;
    let result = online.last();
    let number = |v: f64| serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number);
    let u: Map<String, Value> = online
        .inputs()
        .iter()
        .zip(&result.input)
        .map(|(n, v)| (n.clone(), number(*v)))
        .collect();
    let diagnostics: Map<String, Value> = result
        .diagnostics
        .iter()
        .map(|(n, v)| ((*n).to_string(), number(*v)))
        .collect();
    Ok(json!({
        "u": u,
        "status": result.status.as_str(),
        "iterations": result.iterations,
        "compute_us": compute_us,
        "sample": sample,
        "diagnostics": diagnostics,
    })
    .to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_longer_than_the_limit_is_skipped_to_its_end() {
        let text = b"{\"ping\": true}\n0123456789abcdef\n{}\npartial";
        let mut reader = BufReader::with_capacity(4, &text[..]);
        let mut line = Vec::new();
        assert!(matches!(
            read_line(&mut reader, &mut line, 14),
            Line::Complete
        ));
        assert_eq!(line, b"{\"ping\": true}");
        assert!(matches!(
            read_line(&mut reader, &mut line, 14),
            Line::TooLong
        ));
        assert!(matches!(
            read_line(&mut reader, &mut line, 14),
            Line::Complete
        ));
        assert_eq!(line, b"{}");
        assert!(matches!(
            read_line(&mut reader, &mut line, 14),
            Line::Closed
        ));
    }

    #[test]
    fn tokens_compare_whole() {
        assert!(same_token("abc", "abc"));
        assert!(!same_token("abc", "abd"));
        assert!(!same_token("abc", "abcd"));
        assert!(!same_token("", "a"));
    }

    #[test]
    fn the_bucket_refuses_past_its_burst() {
        let mut bucket = Bucket::new(3.0);
        assert!((0..3).all(|_| bucket.take()));
        assert!(!bucket.take());
    }
}
