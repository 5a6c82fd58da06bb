//! The line protocol's own latency: the round trip of one step request over loopback to
//! `strata serve` minus the controller's compute time (`compute_us` of the answer), on the
//! two-tank open-loop scenario (a schedule: the controller's own time is about a
//! microsecond). Criterion times the protocol cost per request; the median and the 99th
//! percentile of 20 000 round trips are printed after it.
//!
//! Two placements, each beside the floor of the machine's loopback in the same run (a
//! trivial echo thread in this process answering a line of the same size, so that what
//! `strata serve` adds is the difference):
//! - across CPUs: the server and this client wherever the system schedules them; each
//!   round trip then wakes a thread on the other CPU twice;
//! - on one CPU: `strata serve --cpu N` and this client pinned to the same CPU, as a local
//!   client (a soft PLC, a gateway) placed beside the controller.

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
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

/// One connection of a client.
struct Connection {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
    line: String,
}

impl Connection {
    fn to(address: &str) -> Self {
        let stream = TcpStream::connect(address).expect("connect");
        stream.set_nodelay(true).expect("nodelay");
        Self {
            writer: stream.try_clone().expect("clone"),
            reader: BufReader::new(stream),
            line: String::new(),
        }
    }

    /// One request and its answer: the round trip less the compute time the server reports.
    fn round_trip(&mut self) -> Duration {
        let started = Instant::now();
        self.writer
            .write_all(b"{\"y\": {\"y1\": 80.0, \"y2\": 0.0}}\n")
            .expect("send");
        self.line.clear();
        self.reader.read_line(&mut self.line).expect("answer");
        let elapsed = started.elapsed();
        let answer: serde_json::Value = serde_json::from_str(&self.line).expect("JSON");
        let compute = answer["compute_us"].as_f64().expect("compute_us");
        elapsed.saturating_sub(Duration::from_secs_f64(compute * 1e-6))
    }

    /// Median, 99th percentile and largest of `count` round trips, µs.
    fn quantiles(&mut self, count: usize) -> (f64, f64, f64) {
        for _ in 0..count / 10 {
            self.round_trip();
        }
        let mut samples: Vec<f64> = (0..count)
            .map(|_| self.round_trip().as_secs_f64() * 1e6)
            .collect();
        samples.sort_by(f64::total_cmp);
        let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
        (at(0.5), at(0.99), at(1.0))
    }
}

/// Starts `strata serve` on the two-tank schedule with `args`; its address.
fn start_server(args: &[&str]) -> (Server, String) {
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
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("strata serve starts");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("the address");
    let address = first
        .strip_prefix("listening on ")
        .and_then(|r| r.split(": ").next())
        .expect("listening on ADDRESS: …")
        .to_string();
    (Server(child), address)
}

/// A thread of this process that answers every line with a fixed answer of the size of
/// `strata serve`'s: the loopback's own round trip. Its address.
fn start_echo() -> String {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let address = listener.local_addr().expect("address").to_string();
    std::thread::spawn(move || {
        let Ok((stream, _)) = listener.accept() else {
            return;
        };
        let _ = stream.set_nodelay(true);
        let mut writer = stream.try_clone().expect("clone");
        let mut reader = BufReader::new(stream);
        let mut line = String::new();
        let answer = b"{\"u\": {\"u1\": 66.6, \"u2\": 0.0}, \"status\": \"open\", \"iterations\": 0, \"compute_us\": 0.0, \"sample\": 12345, \"diagnostics\": {\"non_finite_samples\": 0, \"unsolved_samples\": 0}}\n";
        loop {
            line.clear();
            match reader.read_line(&mut line) {
                Ok(0) | Err(_) => return,
                Ok(_) => {
                    if writer.write_all(answer).is_err() {
                        return;
                    }
                }
            }
        }
    });
    address
}

fn report(placement: &str, strata: (f64, f64, f64), floor: (f64, f64, f64)) {
    println!(
        "line protocol, round trip minus compute over loopback, {placement}: median {:.1} µs, p99 {:.1} µs, max {:.1} µs (20000 requests); the loopback alone (an echo thread): median {:.1} µs, p99 {:.1} µs; strata serve adds {:.1} µs at the median",
        strata.0,
        strata.1,
        strata.2,
        floor.0,
        floor.1,
        strata.0 - floor.0
    );
}

fn bench(c: &mut Criterion) {
    const COUNT: usize = 20_000;
    let (server, address) = start_server(&[]);
    let mut connection = Connection::to(&address);
    c.bench_function("line protocol round trip minus compute", |b| {
        b.iter_custom(|iterations| (0..iterations).map(|_| connection.round_trip()).sum());
    });
    let strata = connection.quantiles(COUNT);
    let floor = Connection::to(&start_echo()).quantiles(COUNT);
    report("across CPUs", strata, floor);
    drop(connection);
    drop(server);

    let Some(core) = core_affinity::get_core_ids().and_then(|cores| cores.first().copied()) else {
        println!("line protocol, one CPU: this system does not let a process choose its CPUs");
        return;
    };
    assert!(core_affinity::set_for_current(core), "pin the client");
    let (_server, address) = start_server(&["--cpu", &core.id.to_string()]);
    let mut connection = Connection::to(&address);
    c.bench_function("line protocol round trip minus compute, one CPU", |b| {
        b.iter_custom(|iterations| (0..iterations).map(|_| connection.round_trip()).sum());
    });
    let strata = connection.quantiles(COUNT);
    let floor = Connection::to(&start_echo()).quantiles(COUNT);
    report(
        &format!("client and server on CPU {}", core.id),
        strata,
        floor,
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
