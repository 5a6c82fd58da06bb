//! `strata serve --opcua` driven by an independent OPC UA client (the async-opcua client, over
//! loopback): a client fed the measurements of a recorded `strata run` gets that run's inputs
//! and statuses bit for bit in triggered mode; periodic mode advances its sample counter on
//! its own clock; both transports at once share one controller; the settings are checked.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::Duration;

use opcua::client::{ClientBuilder, IdentityToken, Session};
use opcua::types::{
    AttributeId, DataValue, EndpointDescription, MessageSecurityMode, NodeId, ReadValueId,
    StatusCode, TimestampsToReturn, UserTokenPolicy, Variant, WriteValue,
};

fn repo_file(relative: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
        .display()
        .to_string()
}

fn temp_dir(name: &str) -> PathBuf {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!(
        "strata-opcua-test-{}-{n}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary directory");
    dir
}

/// A running `strata serve`, stopped when dropped.
struct Server {
    child: Child,
    /// The OPC UA endpoint URL.
    url: String,
    /// The namespace URI.
    namespace: String,
    /// The line protocol's address, if served.
    listen: Option<String>,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `strata serve SCENARIO --opcua 127.0.0.1:0` with `args` and reads its address lines.
fn serve(scenario: &str, args: &[&str]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["serve", &repo_file(scenario), "--opcua", "127.0.0.1:0"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("strata serve starts");
    let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
    let expected = 1 + usize::from(args.contains(&"--listen"));
    let (mut url, mut namespace, mut listen) = (None, None, None);
    for _ in 0..expected {
        let line = lines.next().expect("a line").expect("text");
        if let Some(rest) = line.strip_prefix("opcua on ") {
            let (address, rest) = rest.split_once(": ").expect("opcua on URL: …");
            url = Some(address.to_string());
            namespace = rest
                .strip_prefix("namespace ")
                .and_then(|r| r.split(", ").next())
                .map(str::to_string);
        } else if let Some(rest) = line.strip_prefix("listening on ") {
            listen = rest.split(": ").next().map(str::to_string);
        } else {
            panic!("unexpected line: {line}");
        }
    }
    Server {
        child,
        url: url.expect("an OPC UA endpoint"),
        namespace: namespace.expect("a namespace"),
        listen,
    }
}

/// An OPC UA session on the server's None endpoint, and the namespace index.
struct Client {
    session: Arc<Session>,
    ns: u16,
    _event_loop: tokio::task::JoinHandle<StatusCode>,
    pki: PathBuf,
}

impl Drop for Client {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.pki);
    }
}

async fn connect(server: &Server) -> Client {
    let pki = temp_dir("client-pki");
    let mut client = ClientBuilder::new()
        .application_name("strata test client")
        .application_uri("urn:strata:test-client")
        .pki_dir(&pki)
        .create_sample_keypair(false)
        .trust_server_certs(true)
        .session_retry_limit(3)
        .client()
        .expect("a client");
    let endpoint: EndpointDescription = (
        server.url.as_str(),
        "None",
        MessageSecurityMode::None,
        UserTokenPolicy::anonymous(),
    )
        .into();
    let (session, event_loop) = client
        .connect_to_matching_endpoint(endpoint, IdentityToken::Anonymous)
        .await
        .expect("connect");
    let event_loop = event_loop.spawn();
    tokio::time::timeout(Duration::from_secs(20), session.wait_for_connection())
        .await
        .expect("connected in time");
    let ns = session
        .get_namespace_index(&server.namespace)
        .await
        .expect("the namespace");
    Client {
        session,
        ns,
        _event_loop: event_loop,
        pki,
    }
}

impl Client {
    fn node(&self, name: &str) -> NodeId {
        NodeId::new(self.ns, name.to_string())
    }

    async fn write(&self, values: &[(&str, Variant)]) -> Vec<StatusCode> {
        let writes: Vec<WriteValue> = values
            .iter()
            .map(|(name, value)| WriteValue {
                node_id: self.node(name),
                attribute_id: AttributeId::Value as u32,
                index_range: Default::default(),
                value: DataValue::value_only(value.clone()),
            })
            .collect();
        self.session.write(&writes).await.expect("write")
    }

    async fn read(&self, names: &[&str]) -> Vec<DataValue> {
        let reads: Vec<ReadValueId> = names.iter().map(|n| self.node(n).into()).collect();
        self.session
            .read(&reads, TimestampsToReturn::Neither, 0.0)
            .await
            .expect("read")
    }
}

fn double(value: &DataValue) -> f64 {
    match value.value {
        Some(Variant::Double(v)) => v,
        ref other => panic!("not a double: {other:?} ({:?})", value.status),
    }
}

fn text(value: &DataValue) -> String {
    match &value.value {
        Some(Variant::String(s)) => s.to_string(),
        other => panic!("not a string: {other:?} ({:?})", value.status),
    }
}

fn int(value: &DataValue) -> i64 {
    match value.value {
        Some(Variant::Int64(v)) => v,
        ref other => panic!("not an Int64: {other:?} ({:?})", value.status),
    }
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("a runtime")
}

/// The columns of a `trajectory.csv` and its rows.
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

/// An empty cell is NaN (no value), as `strata run` writes it.
fn cell(text: &str) -> f64 {
    if text.is_empty() {
        f64::NAN
    } else {
        text.parse().expect("a number")
    }
}

/// Runs `scenario` shortened to `duration`, then drives `strata serve --opcua` in triggered
/// mode with the run's measurements and references: one Write of every `y.NAME`,
/// `reference.NAME` and `trigger`, one Read of the inputs, the status and the sample.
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
    let server = serve(scenario, &["--set", &set, "--writable-references"]);
    runtime().block_on(async {
        let client = connect(&server).await;
        let y_names: Vec<String> = outputs.iter().map(|(n, _)| format!("y.{n}")).collect();
        let ref_names: Vec<String> = references
            .iter()
            .map(|(n, _)| format!("reference.{n}"))
            .collect();
        let u_names: Vec<String> = inputs.iter().map(|(n, _)| format!("u.{n}")).collect();
        let mut to_read: Vec<&str> = u_names.iter().map(String::as_str).collect();
        to_read.extend(["status", "sample", "error"]);
        for (k, row) in recorded.rows.iter().enumerate() {
            let mut writes: Vec<(&str, Variant)> = Vec::new();
            for ((_, i), name) in outputs.iter().zip(&y_names) {
                writes.push((name, Variant::Double(cell(&row[*i]))));
            }
            for ((_, i), name) in references.iter().zip(&ref_names) {
                writes.push((name, Variant::Double(cell(&row[*i]))));
            }
            writes.push(("trigger", Variant::UInt32(k as u32 + 1)));
            let written = client.write(&writes).await;
            assert!(
                written.iter().all(|s| s.is_good()),
                "sample {k}: {written:?}"
            );
            let answer = client.read(&to_read).await;
            let n = u_names.len();
            assert_eq!(int(&answer[n + 1]), k as i64, "sample {k}");
            assert_eq!(text(&answer[n + 2]), "", "sample {k}");
            assert_eq!(text(&answer[n]), row[status], "sample {k}");
            for (j, (name, i)) in inputs.iter().enumerate() {
                let served = double(&answer[j]);
                let recorded = cell(&row[*i]);
                assert_eq!(
                    served.to_bits(),
                    recorded.to_bits(),
                    "sample {k}, input {name}: served {served}, recorded {recorded}"
                );
            }
        }
    });
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn an_opcua_client_replaying_an_epsac_run_gets_its_inputs_bit_for_bit() {
    replay("scenarios/robot/epsac_setpoint.toml", "3.0");
}

#[test]
fn an_opcua_client_replaying_an_nmpc_run_gets_its_inputs_bit_for_bit() {
    replay("scenarios/robot/nmpc_setpoint.toml", "2.0");
}

#[test]
fn an_opcua_client_replaying_an_lmga_run_gets_its_inputs_bit_for_bit() {
    replay("scenarios/two_tank/fig06.toml", "20.0");
}

const ROBOT: &str = "scenarios/robot/epsac_setpoint.toml";

#[test]
fn inputs_and_status_are_read_only_and_references_need_the_flag() {
    let server = serve(ROBOT, &[]);
    runtime().block_on(async {
        let client = connect(&server).await;
        let written = client
            .write(&[
                ("u.T1", Variant::Double(1.0)),
                ("status", Variant::from("solved")),
                ("reference.phi", Variant::Double(1.0)),
                ("y.phi", Variant::from("a string")),
                ("y.r", Variant::Double(0.5)),
            ])
            .await;
        assert_eq!(written[0], StatusCode::BadUserAccessDenied, "{written:?}");
        assert_eq!(written[1], StatusCode::BadUserAccessDenied, "{written:?}");
        assert_eq!(written[2], StatusCode::BadUserAccessDenied, "{written:?}");
        assert_eq!(written[3], StatusCode::BadTypeMismatch, "{written:?}");
        assert!(written[4].is_good(), "{written:?}");
        let read = client.read(&["y.r", "status", "sample"]).await;
        assert_eq!(double(&read[0]).to_bits(), 0.5f64.to_bits());
        assert_eq!(text(&read[1]), "none");
        assert_eq!(int(&read[2]), -1);
    });
}

#[test]
fn a_nan_measurement_gets_a_status_a_finite_input_and_is_counted() {
    let server = serve(ROBOT, &[]);
    runtime().block_on(async {
        let client = connect(&server).await;
        let written = client
            .write(&[
                ("y.phi", Variant::Double(f64::NAN)),
                ("y.r", Variant::Double(0.5)),
                ("trigger", Variant::Boolean(true)),
            ])
            .await;
        assert!(written.iter().all(|s| s.is_good()), "{written:?}");
        let read = client
            .read(&["status", "u.T1", "u.T2", "non_finite_samples", "sample"])
            .await;
        assert!(!text(&read[0]).is_empty());
        assert!(double(&read[1]).is_finite() && double(&read[2]).is_finite());
        assert_eq!(read[3].value, Some(Variant::UInt64(1)));
        assert_eq!(int(&read[4]), 0);
    });
}

#[test]
fn both_transports_step_one_controller() {
    use std::io::Write as _;
    let server = serve(ROBOT, &["--listen", "127.0.0.1:0"]);
    let listen = server.listen.clone().expect("the line protocol's address");
    runtime().block_on(async {
        let client = connect(&server).await;
        let written = client
            .write(&[
                ("y.phi", Variant::Double(0.0)),
                ("y.r", Variant::Double(0.5)),
                ("trigger", Variant::UInt32(1)),
            ])
            .await;
        assert!(written.iter().all(|s| s.is_good()), "{written:?}");
        let stream = std::net::TcpStream::connect(&listen).expect("connect");
        let mut writer = stream.try_clone().unwrap();
        writer
            .write_all(b"{\"y\": {\"phi\": 0.0, \"r\": 0.5}}\n")
            .unwrap();
        let mut line = String::new();
        BufReader::new(stream).read_line(&mut line).unwrap();
        assert!(line.contains("\"sample\":1"), "{line}");
        client.write(&[("trigger", Variant::UInt32(2))]).await;
        let read = client.read(&["sample"]).await;
        assert_eq!(int(&read[0]), 2);
    });
}

#[test]
fn periodic_mode_advances_the_sample_counter_on_its_own_clock() {
    // The robot's sample time is 0.1 s.
    let server = serve(ROBOT, &["--opcua-mode", "periodic"]);
    runtime().block_on(async {
        let client = connect(&server).await;
        let written = client
            .write(&[
                ("y.phi", Variant::Double(0.0)),
                ("y.r", Variant::Double(0.5)),
            ])
            .await;
        assert!(written.iter().all(|s| s.is_good()), "{written:?}");
        let trigger = client.write(&[("trigger", Variant::UInt32(1))]).await;
        assert_eq!(trigger[0], StatusCode::BadNodeIdUnknown, "{trigger:?}");
        let first = int(&client.read(&["sample"]).await[0]);
        let wall = std::time::Instant::now();
        tokio::time::sleep(Duration::from_millis(1500)).await;
        let second = int(&client.read(&["sample"]).await[0]);
        let elapsed = wall.elapsed().as_secs_f64();
        // About 15 samples in 1.5 s; coarse bounds only, the machine is shared (a late sample
        // is skipped, never run twice).
        let advanced = (second - first) as f64;
        assert!(
            advanced >= 0.3 * elapsed / 0.1 && advanced <= elapsed / 0.1 + 2.0,
            "{advanced} samples in {elapsed} s"
        );
        let status = text(&client.read(&["status"]).await[0]);
        assert!(!status.is_empty() && status != "none", "{status}");
    });
}

#[test]
fn remote_opcua_needs_allow_remote_and_a_users_file() {
    let refused = |args: &[&str], expected: &str| {
        let output = Command::new(env!("CARGO_BIN_EXE_strata"))
            .args(["serve", &repo_file(ROBOT)])
            .args(args)
            .output()
            .unwrap();
        assert!(!output.status.success());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    };
    refused(&["--opcua", "0.0.0.0:0"], "not a loopback address");
    refused(
        &["--opcua", "0.0.0.0:0", "--allow-remote"],
        "--allow-remote needs --opcua-users",
    );
    refused(
        &["--opcua", "127.0.0.1:0", "--opcua-deadline", "0.001"],
        "--opcua-deadline is for --opcua-mode periodic",
    );
    refused(
        &[
            "--opcua",
            "127.0.0.1:0",
            "--opcua-mode",
            "periodic",
            "--opcua-deadline",
            "1",
        ],
        "less than the sample time",
    );
}

#[test]
fn with_allow_remote_only_sign_and_encrypt_with_a_user_and_a_trusted_certificate_connects() {
    use opcua::client::Password;
    let dir = temp_dir("remote");
    let (server_pki, client_pki, users) =
        (dir.join("server"), dir.join("client"), dir.join("users"));
    std::fs::write(&users, "operator:correct horse\n").unwrap();
    // On a loopback address, --allow-remote gives the remote configuration.
    let server = serve(
        ROBOT,
        &[
            "--allow-remote",
            "--opcua-users",
            users.to_str().unwrap(),
            "--opcua-pki",
            server_pki.to_str().unwrap(),
        ],
    );
    assert!(
        server_pki.join("own/cert.der").exists(),
        "a self-signed pair is created"
    );
    assert!(server_pki.join("private/private.pem").exists());
    runtime().block_on(async {
        let build = || {
            ClientBuilder::new()
                .application_name("strata test client")
                .application_uri("urn:strata:test-client")
                .pki_dir(&client_pki)
                .create_sample_keypair(true)
                .trust_server_certs(true)
                .session_retry_limit(0)
                .client()
                .expect("a client")
        };
        let (url, namespace) = (server.url.clone(), server.namespace.clone());
        let url = url.as_str();
        let none: EndpointDescription = (
            url,
            "None",
            MessageSecurityMode::None,
            UserTokenPolicy::anonymous(),
        )
            .into();
        assert!(
            build()
                .connect_to_matching_endpoint(none, IdentityToken::Anonymous)
                .await
                .is_err(),
            "no None endpoint"
        );
        let secure = || -> EndpointDescription {
            (
                url,
                "Basic256Sha256",
                MessageSecurityMode::SignAndEncrypt,
                UserTokenPolicy::anonymous(),
            )
                .into()
        };
        // A refused session ends its event loop or times out; a good one connects in far
        // less than the 10 s given to it.
        let attempt = |password: &'static str, wait: u64| {
            let mut client = build();
            let endpoint = secure();
            let namespace = namespace.clone();
            async move {
                let (session, event_loop) = client
                    .connect_to_matching_endpoint(
                        endpoint,
                        IdentityToken::UserName("operator".into(), Password::new(password)),
                    )
                    .await
                    .expect("a Sign&Encrypt endpoint");
                let handle = event_loop.spawn();
                let connected =
                    tokio::time::timeout(Duration::from_secs(wait), session.wait_for_connection())
                        .await
                        .unwrap_or(false);
                let namespace = if connected {
                    session.get_namespace_index(&namespace).await.ok()
                } else {
                    None
                };
                handle.abort();
                namespace
            }
        };
        // The client's certificate is not trusted yet: refused, and copied to rejected/.
        assert_eq!(attempt("correct horse", 3).await, None);
        let rejected: Vec<_> = std::fs::read_dir(server_pki.join("rejected"))
            .unwrap()
            .flatten()
            .collect();
        assert_eq!(rejected.len(), 1, "the refused certificate is kept");
        std::fs::rename(
            rejected[0].path(),
            server_pki.join("trusted").join(rejected[0].file_name()),
        )
        .unwrap();
        assert_eq!(attempt("wrong password", 3).await, None);
        assert!(attempt("correct horse", 10).await.is_some());
    });
    drop(server);
    let _ = std::fs::remove_dir_all(dir);
}
