//! The line protocol's own latency: the round trip of one step request over loopback to
//! `strata serve` minus the controller's compute time (`compute_us` of the answer), on the
//! two-tank open-loop scenario (a schedule: the controller's own time is about a
//! microsecond). Criterion times the protocol cost per request; the median and the 99th
//! percentile of 20 000 round trips are printed after it.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};

struct Server(std::process::Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// One request and its answer: (round trip, compute time reported by the server).
fn round_trip(
    reader: &mut BufReader<TcpStream>,
    writer: &mut TcpStream,
    line: &mut String,
) -> (Duration, Duration) {
    let started = Instant::now();
    writer
        .write_all(b"{\"y\": {\"y1\": 80.0, \"y2\": 0.0}}\n")
        .expect("send");
    line.clear();
    reader.read_line(line).expect("answer");
    let elapsed = started.elapsed();
    let answer: serde_json::Value = serde_json::from_str(line).expect("JSON");
    let compute = answer["compute_us"].as_f64().expect("compute_us");
    (elapsed, Duration::from_secs_f64(compute * 1e-6))
}

fn bench(c: &mut Criterion) {
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/two_tank/open_loop.toml"
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args([
            "serve",
            scenario,
            "--listen",
            "127.0.0.1:0",
            "--max-rate",
            "1e9",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("strata serve starts");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("the address");
    let _server = Server(child);
    let address = first
        .strip_prefix("listening on ")
        .and_then(|r| r.split(": ").next())
        .expect("listening on ADDRESS: …")
        .to_string();
    let stream = TcpStream::connect(&address).expect("connect");
    stream.set_nodelay(true).expect("nodelay");
    let mut writer = stream.try_clone().expect("clone");
    let mut reader = BufReader::new(stream);
    let mut line = String::new();
    c.bench_function("line protocol round trip minus compute", |b| {
        b.iter_custom(|iterations| {
            let mut total = Duration::ZERO;
            for _ in 0..iterations {
                let (rtt, compute) = round_trip(&mut reader, &mut writer, &mut line);
                total += rtt.saturating_sub(compute);
            }
            total
        });
    });
    let mut samples: Vec<f64> = (0..20_000)
        .map(|_| {
            let (rtt, compute) = round_trip(&mut reader, &mut writer, &mut line);
            rtt.saturating_sub(compute).as_secs_f64() * 1e6
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
    println!(
        "line protocol, round trip minus compute over loopback: median {:.1} µs, p99 {:.1} µs, max {:.1} µs ({} requests)",
        at(0.5),
        at(0.99),
        at(1.0),
        samples.len()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
