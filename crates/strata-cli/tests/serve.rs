//! `strata serve` over its line protocol: a client fed the measurements of a recorded
//! `strata run` gets that run's inputs and statuses bit for bit, and the faults of a live
//! plant (garbage, a disconnect mid-message, floods, NaN, an exceeded budget, a restart)
//! each get an answer while the others are served.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use serde_json::{Value, json};

fn repo_file(relative: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
        .display()
        .to_string()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("strata-serve-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary directory");
    dir
}

/// A running `strata serve`, stopped when dropped.
struct Server {
    child: Child,
    address: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `strata serve SCENARIO --listen 127.0.0.1:PORT` with `args`; port 0 for any.
fn serve_on(scenario: &str, port: u16, args: &[&str]) -> Server {
    let listen = format!("127.0.0.1:{port}");
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["serve", &repo_file(scenario), "--listen", &listen])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("strata serve starts");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("the server prints its address");
    let address = first
        .strip_prefix("listening on ")
        .and_then(|rest| rest.split(": ").next())
        .map(str::to_string)
        .unwrap_or_else(|| panic!("unexpected first line: {first}"));
    Server { child, address }
}

fn serve(scenario: &str, args: &[&str]) -> Server {
    serve_on(scenario, 0, args)
}

/// A line-protocol client.
struct Client {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
}

impl Client {
    fn connect(address: &str) -> Self {
        let stream = TcpStream::connect(address).expect("connect");
        stream
            .set_read_timeout(Some(Duration::from_secs(20)))
            .unwrap();
        Self {
            writer: stream.try_clone().unwrap(),
            reader: BufReader::new(stream),
        }
    }

    fn send_raw(&mut self, bytes: &[u8]) -> Value {
        self.writer.write_all(bytes).expect("send");
        let mut line = String::new();
        self.reader.read_line(&mut line).expect("answer");
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line:?}"))
    }

    fn send(&mut self, request: &Value) -> Value {
        self.send_raw(format!("{request}\n").as_bytes())
    }
}

fn error_code(answer: &Value) -> &str {
    answer["error"]["code"].as_str().unwrap_or("")
}

/// The columns of a `trajectory.csv` (empty cells are NaN) and its statuses.
struct Recorded {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Recorded {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).expect("trajectory.csv");
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        Self { header, rows }
    }

    /// `(name without prefix, column)` of every column starting with `prefix.`.
    fn signals(&self, prefix: &str) -> Vec<(String, usize)> {
        let p = format!("{prefix}.");
        self.header
            .iter()
            .enumerate()
            .filter_map(|(i, h)| h.strip_prefix(&p).map(|n| (n.to_string(), i)))
            .collect()
    }

    fn column(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap()
    }
}

fn number(cell: &str) -> Option<f64> {
    (!cell.is_empty()).then(|| cell.parse().expect("a number"))
}

/// Runs `scenario` shortened to `duration`, then drives `strata serve` with the run's
/// measurements and references and compares the inputs and statuses bit for bit.
fn replay(scenario: &str, duration: &str) {
    let out = temp_dir(&scenario.replace('/', "_"));
    let set = format!("duration={duration}");
    let run = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["run", &repo_file(scenario), "--out"])
        .arg(&out)
        .args(["--set", &set])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let recorded = Recorded::read(&out.join("trajectory.csv"));
    let (outputs, inputs, references) = (
        recorded.signals("y"),
        recorded.signals("u"),
        recorded.signals("ref"),
    );
    let status = recorded.column("status");
    assert!(recorded.rows.len() >= 10, "{} rows", recorded.rows.len());
    let server = serve(scenario, &["--set", &set]);
    let mut client = Client::connect(&server.address);
    for (k, row) in recorded.rows.iter().enumerate() {
        let y: serde_json::Map<String, Value> = outputs
            .iter()
            .map(|(n, i)| (n.clone(), json!(number(&row[*i]))))
            .collect();
        let reference: serde_json::Map<String, Value> = references
            .iter()
            .map(|(n, i)| (n.clone(), json!(number(&row[*i]))))
            .collect();
        let answer = client.send(&json!({"y": y, "reference": reference}));
        assert_eq!(answer["sample"], k, "{answer}");
        assert_eq!(
            answer["status"],
            row[status].as_str(),
            "sample {k}: {answer}"
        );
        for (name, i) in &inputs {
            let served = answer["u"][name].as_f64().expect("a number");
            let recorded = number(&row[*i]).unwrap();
            assert_eq!(
                served.to_bits(),
                recorded.to_bits(),
                "sample {k}, input {name}: served {served}, recorded {recorded}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn serving_an_epsac_run_gives_its_inputs_bit_for_bit() {
    replay("scenarios/robot/epsac_setpoint.toml", "3.0");
}

#[test]
fn serving_an_nmpc_run_gives_its_inputs_bit_for_bit() {
    replay("scenarios/robot/nmpc_setpoint.toml", "2.0");
}

#[test]
fn serving_an_lmga_run_gives_its_inputs_bit_for_bit() {
    replay("scenarios/two_tank/fig06.toml", "20.0");
}

const ROBOT: &str = "scenarios/robot/epsac_setpoint.toml";

fn step_request() -> Value {
    json!({"y": {"phi": 0.0, "r": 0.5}})
}

#[test]
fn garbage_unknown_names_and_oversized_lines_are_answered_and_the_connection_kept() {
    let server = serve(ROBOT, &["--max-message-bytes", "256"]);
    let mut client = Client::connect(&server.address);
    let answer = client.send_raw(b"this is not json\n");
    assert_eq!(error_code(&answer), "malformed", "{answer}");
    let answer = client.send(&json!({"y": {"phi": 0.0}, "speed": 1}));
    assert_eq!(error_code(&answer), "malformed", "{answer}");
    let answer = client.send(&json!({"y": {"nope": 1.0}}));
    assert_eq!(error_code(&answer), "unknown_name");
    assert!(
        answer["error"]["message"]
            .as_str()
            .unwrap()
            .contains("accepted: one of the outputs phi, r")
    );
    let answer = client.send(&json!({"y": {"phi": 0.0, "r": 0.5}, "measured": {"nope": 1.0}}));
    assert_eq!(error_code(&answer), "unknown_name");
    let long = format!("{{\"y\": {{\"phi\": 0.{}}}}}\n", "1".repeat(1000));
    let answer = client.send_raw(long.as_bytes());
    assert_eq!(error_code(&answer), "message_too_large", "{answer}");
    // Nothing refused reached the controller: the first step is sample 0.
    let answer = client.send(&step_request());
    assert_eq!(answer["sample"], 0, "{answer}");
    assert_eq!(answer["status"], "solved");
    let answer = client.send(&json!({"ping": true}));
    assert_eq!(answer["pong"], true);
    assert_eq!(answer["sample"], 1);
}

/// `applied` names the inputs actually applied at the last sample where they were not the
/// answer (manual mode, a clipping actuator): the next step starts from them. Every input must
/// be given, each a finite number; a refused request changes nothing.
#[test]
fn an_applied_input_other_than_the_answer_is_the_next_steps_previous_input() {
    let server = serve(ROBOT, &[]);
    let mut client = Client::connect(&server.address);
    let second = |client: &mut Client, applied: Option<Value>| {
        assert_eq!(client.send(&json!({"reset": true}))["reset"], true);
        let first = client.send(&step_request());
        assert_eq!(first["status"], "solved", "{first}");
        let mut request = json!({"y": {"phi": 0.01, "r": 0.5}});
        if let Some(applied) = applied {
            request["applied"] = applied;
        }
        client.send(&request)
    };
    let answered = second(&mut client, None);
    let manual = second(&mut client, Some(json!({"T1": 3.0, "T2": -2.0})));
    assert_eq!(manual["status"], "solved", "{manual}");
    assert_ne!(manual["u"], answered["u"]);
    let missing = second(&mut client, Some(json!({"T1": 3.0})));
    assert_eq!(error_code(&missing), "bad_request", "{missing}");
    let unknown = second(&mut client, Some(json!({"T1": 3.0, "T3": 1.0})));
    assert_eq!(error_code(&unknown), "unknown_name", "{unknown}");
    let alone = client.send(&json!({"applied": {"T1": 3.0, "T2": -2.0}}));
    assert_eq!(error_code(&alone), "bad_request", "{alone}");
}

#[test]
fn a_client_that_disconnects_mid_message_does_not_stop_the_others() {
    let server = serve(ROBOT, &[]);
    let mut other = Client::connect(&server.address);
    {
        let mut gone = TcpStream::connect(&server.address).unwrap();
        gone.write_all(b"{\"y\": {\"phi\": 0.0, \"r\"").unwrap();
    }
    std::thread::sleep(Duration::from_millis(50));
    let answer = other.send(&step_request());
    assert_eq!(answer["status"], "solved", "{answer}");
    assert_eq!(answer["sample"], 0);
}

#[test]
fn connections_beyond_the_bound_are_refused_politely_and_the_others_served() {
    let server = serve(ROBOT, &["--max-connections", "16"]);
    let mut first = Client::connect(&server.address);
    assert_eq!(first.send(&json!({"ping": true}))["pong"], true);
    let mut streams: Vec<TcpStream> = (0..100)
        .map(|_| TcpStream::connect(&server.address).expect("the kernel accepts"))
        .collect();
    // Those past the bound get one error line and are closed.
    let mut refused = 0;
    for stream in &mut streams {
        stream
            .set_read_timeout(Some(Duration::from_millis(300)))
            .unwrap();
        let mut text = String::new();
        if stream.read_to_string(&mut text).is_ok() && text.contains("too_many_connections") {
            refused += 1;
        }
    }
    assert!(refused >= 100 - 15, "{refused} refused of 100");
    let answer = first.send(&step_request());
    assert_eq!(answer["status"], "solved", "{answer}");
    drop(streams);
    std::thread::sleep(Duration::from_millis(100));
    let mut later = Client::connect(&server.address);
    assert_eq!(later.send(&json!({"ping": true}))["pong"], true);
}

#[test]
fn a_flood_is_rate_limited_without_reaching_the_controller() {
    let server = serve(ROBOT, &["--max-rate", "5"]);
    let mut flood = Client::connect(&server.address);
    let answers: Vec<Value> = (0..20)
        .map(|_| flood.send(&json!({"ping": true})))
        .collect();
    let limited = answers
        .iter()
        .filter(|a| error_code(a) == "rate_limited")
        .count();
    assert!(limited >= 10, "{limited} of 20 limited");
    let mut calm = Client::connect(&server.address);
    assert_eq!(calm.send(&step_request())["sample"], 0);
}

#[test]
fn nan_and_missing_measurements_get_a_status_and_a_finite_input_and_are_counted() {
    let server = serve(ROBOT, &[]);
    let mut client = Client::connect(&server.address);
    client.send(&step_request());
    for request in [
        json!({"y": {"phi": null, "r": 0.5}}),
        json!({"y": {"r": 0.5}}),
    ] {
        let answer = client.send(&request);
        assert!(answer["status"].is_string(), "{answer}");
        for input in ["T1", "T2"] {
            assert!(
                answer["u"][input].as_f64().is_some_and(f64::is_finite),
                "{answer}"
            );
        }
    }
    let answer = client.send(&json!({"ping": true}));
    assert_eq!(answer["non_finite_samples"], 2, "{answer}");
    assert_eq!(answer["sample"], 3);
}

#[test]
fn a_step_past_its_budget_answers_out_of_time_with_a_finite_input() {
    let server = serve(
        "scenarios/robot/nmpc_setpoint.toml",
        &["--set", "controller.max_duration=1e-7"],
    );
    let mut client = Client::connect(&server.address);
    let answer = client.send(&step_request());
    assert_eq!(answer["status"], "out_of_time", "{answer}");
    for input in ["T1", "T2"] {
        assert!(
            answer["u"][input].as_f64().is_some_and(f64::is_finite),
            "{answer}"
        );
    }
}

/// The CSTR with N2 = 200: an NMPC step takes about 2 to 6 ms here (README, Performance).
const SLOW: &str = "scenarios/cstr/nmpc_setpoint_n200.toml";

#[test]
fn a_step_past_its_budget_answers_near_its_deadline_with_out_of_time() {
    let budget = 0.0005;
    let server = serve(
        SLOW,
        &["--set", &format!("controller.max_duration={budget}")],
    );
    let mut client = Client::connect(&server.address);
    let request = json!({"y": {
        "c_A": 2.140210530131945, "c_B": 1.0903043613295518,
        "theta": 114.1910844205971, "theta_K": 112.90659291081488,
    }});
    // Past the budget, in ms: the client's round trip and the server's compute time. Each
    // sample starts over (`reset`) from the setpoint change, which takes several iterations:
    // a step that converges in its first iteration is `solved` even past the budget (the
    // budget is checked between iterations), as the inputs pinned at their bounds after some
    // samples of this request do.
    let (mut round_trip, mut compute) = (Vec::new(), Vec::new());
    for _ in 0..8 {
        assert_eq!(client.send(&json!({"reset": true}))["sample"], 0);
        let started = std::time::Instant::now();
        let answer = client.send(&request);
        let elapsed = started.elapsed().as_secs_f64();
        assert_eq!(answer["status"], "out_of_time", "{answer}");
        for input in ["dilution", "Q_K"] {
            assert!(
                answer["u"][input].as_f64().is_some_and(f64::is_finite),
                "{answer}"
            );
        }
        round_trip.push((elapsed - budget) * 1e3);
        compute.push((answer["compute_us"].as_f64().unwrap() * 1e-6 - budget) * 1e3);
    }
    round_trip.sort_by(f64::total_cmp);
    compute.sort_by(f64::total_cmp);
    eprintln!("past the {budget} s budget, ms: round trip {round_trip:.2?}, compute {compute:.2?}");
    // The budget is checked between iterations, so an answer comes after the deadline by at
    // most one iteration, plus the transport and the scheduling of a loaded machine. The
    // deadline + 1 ms bound is not robust on a shared 2-core machine, nor in the test profile
    // where an iteration is slower (release, load 8: the server's own time 0.3-0.8 ms past
    // the deadline, the round trip 0.6-6.4 ms past): the bounds here are 20 ms past the
    // deadline for the server's time and 100 ms for the round trip.
    assert!(
        compute.iter().all(|&t| t <= 20.0),
        "{compute:?} ms past the deadline"
    );
    assert!(
        round_trip.iter().all(|&t| t <= 100.0),
        "{round_trip:?} ms past the deadline"
    );
}

#[test]
fn a_client_reconnects_after_a_server_restart() {
    let mut server = serve(ROBOT, &[]);
    let address = server.address.clone();
    let port: u16 = address.rsplit(':').next().unwrap().parse().unwrap();
    let mut client = Client::connect(&address);
    assert_eq!(client.send(&step_request())["sample"], 0);
    let _ = server.child.kill();
    let _ = server.child.wait();
    // The old connection is gone: the next request gets no answer.
    let _ = client.writer.write_all(b"{\"ping\": true}\n");
    let mut line = String::new();
    assert!(matches!(client.reader.read_line(&mut line), Ok(0) | Err(_)));
    let server = serve_on(ROBOT, port, &[]);
    let mut client = Client::connect(&server.address);
    let answer = client.send(&step_request());
    assert_eq!(answer["sample"], 0, "a fresh controller: {answer}");
    assert_eq!(answer["status"], "solved");
}

#[test]
fn reset_starts_the_controller_over() {
    let server = serve(ROBOT, &[]);
    let mut client = Client::connect(&server.address);
    let first = client.send(&step_request());
    client.send(&step_request());
    assert_eq!(client.send(&json!({"reset": true}))["sample"], 0);
    let again = client.send(&step_request());
    assert_eq!(again["sample"], 0);
    assert_eq!(first["u"], again["u"]);
}

#[test]
fn a_token_is_required_when_a_token_file_is_given() {
    let dir = temp_dir("token");
    let token = dir.join("token");
    std::fs::write(&token, "s3cret\n").unwrap();
    let server = serve(ROBOT, &["--token-file", token.to_str().unwrap()]);
    let mut client = Client::connect(&server.address);
    assert_eq!(error_code(&client.send(&step_request())), "unauthorized");
    assert_eq!(
        error_code(&client.send(&json!({"token": "wrong"}))),
        "unauthorized"
    );
    assert_eq!(
        client.send(&json!({"token": "s3cret"}))["authenticated"],
        true
    );
    assert_eq!(client.send(&step_request())["sample"], 0);
    let mut other = Client::connect(&server.address);
    let answer = other.send(&json!({"token": "s3cret", "y": {"phi": 0.0, "r": 0.5}}));
    assert_eq!(answer["sample"], 1, "{answer}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn remote_addresses_need_allow_remote_and_a_token_file() {
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_strata"))
            .args(["serve", &repo_file(ROBOT)])
            .args(args)
            .output()
            .unwrap()
    };
    let output = run(&["--listen", "0.0.0.0:0"]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("not a loopback address"), "{stderr}");
    let output = run(&["--listen", "0.0.0.0:0", "--allow-remote"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--token-file"));
}

/// A build without the `opcua` feature refuses `--opcua` before it binds anything, saying how
/// to get it (exit 2, as any bad setting).
#[cfg(not(feature = "opcua"))]
#[test]
fn without_the_opcua_feature_opcua_is_refused_with_how_to_get_it() {
    let output = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["serve", &repo_file("scenarios/two_tank/open_loop.toml")])
        .args(["--opcua", "127.0.0.1:0"])
        .output()
        .expect("strata runs");
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("built without OPC UA") && stderr.contains("--features opcua"),
        "{stderr}"
    );
}

#[test]
fn a_server_pinned_to_a_cpu_answers_and_an_unknown_cpu_is_refused() {
    let server = serve(ROBOT, &["--cpu", "0"]);
    let answer = Client::connect(&server.address).send(&step_request());
    assert_eq!(answer["status"], "solved", "{answer}");
    let output = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["serve", &repo_file(ROBOT), "--listen", "127.0.0.1:0"])
        .args(["--cpu", "100000"])
        .output()
        .expect("strata runs");
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("--cpu 100000: no such CPU; accepted: one of 0"),
        "{stderr}"
    );
}
