//! The OPC UA transport's own latency in triggered mode: one Write of the measurements and
//! `trigger` plus one Read of the input, `compute_us` and `sample`, over loopback to
//! `strata serve --opcua` (the async-opcua client, None security), minus the controller's
//! compute time (`compute_us`), on the two-tank open-loop scenario (a schedule: the
//! controller's own time is about a microsecond). Criterion times the transport cost per
//! sample; the median and the 99th percentile of 5 000 samples are printed after it.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use opcua::client::{ClientBuilder, IdentityToken, Session};
use opcua::types::{
    AttributeId, DataValue, EndpointDescription, MessageSecurityMode, NodeId, ReadValueId,
    TimestampsToReturn, UserTokenPolicy, Variant, WriteValue,
};

struct Server(std::process::Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The requests of one sample, built once.
struct Sample {
    writes: Vec<WriteValue>,
    reads: Vec<ReadValueId>,
}

/// One sample: (round trip, compute time reported by the server).
async fn round_trip(session: &Session, sample: &mut Sample, k: u32) -> (Duration, Duration) {
    if let Some(trigger) = sample.writes.last_mut() {
        trigger.value = DataValue::value_only(Variant::UInt32(k));
    }
    let started = Instant::now();
    let written = session.write(&sample.writes).await.expect("write");
    let read = session
        .read(&sample.reads, TimestampsToReturn::Neither, 0.0)
        .await
        .expect("read");
    let elapsed = started.elapsed();
    assert!(written.iter().all(|s| s.is_good()), "{written:?}");
    let compute = match read[1].value {
        Some(Variant::Double(us)) => us,
        ref other => panic!("compute_us: {other:?}"),
    };
    (elapsed, Duration::from_secs_f64(compute * 1e-6))
}

fn bench(c: &mut Criterion) {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/two_tank/open_loop.toml"
    );
    let pki = std::env::temp_dir().join(format!("strata-opcua-bench-{}", std::process::id()));
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["serve", scenario, "--opcua", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("strata serve starts");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("the endpoint");
    let _server = Server(child);
    let rest = first.strip_prefix("opcua on ").expect("opcua on URL: …");
    let (url, rest) = rest.split_once(": ").expect("opcua on URL: …");
    let namespace = rest
        .strip_prefix("namespace ")
        .and_then(|r| r.split(", ").next())
        .expect("namespace …")
        .to_string();
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a runtime");
    let (session, mut sample) = runtime.block_on(async {
        let mut client = ClientBuilder::new()
            .application_name("strata bench client")
            .application_uri("urn:strata:bench-client")
            .pki_dir(&pki)
            .create_sample_keypair(false)
            .trust_server_certs(true)
            .client()
            .expect("a client");
        let endpoint: EndpointDescription = (
            url,
            "None",
            MessageSecurityMode::None,
            UserTokenPolicy::anonymous(),
        )
            .into();
        let (session, event_loop) = client
            .connect_to_matching_endpoint(endpoint, IdentityToken::Anonymous)
            .await
            .expect("connect");
        event_loop.spawn();
        session.wait_for_connection().await;
        let ns = session
            .get_namespace_index(&namespace)
            .await
            .expect("the namespace");
        let write = |name: &str, value: Variant| WriteValue {
            node_id: NodeId::new(ns, name.to_string()),
            attribute_id: AttributeId::Value as u32,
            index_range: Default::default(),
            value: DataValue::value_only(value),
        };
        let sample = Sample {
            writes: vec![
                write("y.y1", Variant::Double(80.0)),
                write("y.y2", Variant::Double(0.0)),
                write("trigger", Variant::UInt32(0)),
            ],
            reads: ["u.u", "compute_us", "sample"]
                .iter()
                .map(|n| NodeId::new(ns, (*n).to_string()).into())
                .collect(),
        };
        (session, sample)
    });
    let mut k = 0u32;
    c.bench_function("opcua triggered round trip minus compute", |b| {
        b.iter_custom(|iterations| {
            runtime.block_on(async {
                let mut total = Duration::ZERO;
                for _ in 0..iterations {
                    k = k.wrapping_add(1);
                    let (rtt, compute) = round_trip(&session, &mut sample, k).await;
                    total += rtt.saturating_sub(compute);
                }
                total
            })
        });
    });
    let mut samples: Vec<f64> = runtime.block_on(async {
        let mut samples = Vec::with_capacity(5000);
        for _ in 0..5000 {
            k = k.wrapping_add(1);
            let (rtt, compute) = round_trip(&session, &mut sample, k).await;
            samples.push(rtt.saturating_sub(compute).as_secs_f64() * 1e6);
        }
        samples
    });
    samples.sort_by(f64::total_cmp);
    let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
    println!(
        "opcua triggered, round trip minus compute over loopback: median {:.1} µs, p99 {:.1} µs, max {:.1} µs ({} samples)",
        at(0.5),
        at(0.99),
        at(1.0),
        samples.len()
    );
    let _ = std::fs::remove_dir_all(pki);
}

criterion_group!(benches, bench);
criterion_main!(benches);
