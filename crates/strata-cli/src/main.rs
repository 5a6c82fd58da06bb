//! `strata`: run scenario files, reproduce the published experiments, list the plants.
//!
//! Exit status: 0 success; 1 a reproduction check failed; 2 bad input (the message names the
//! file, the field and what is accepted; nothing is written); 3 a simulation stopped early
//! (what was simulated is written); 4 `run --strict` and a step did not end `solved` or `open`
//! (everything is written).

mod bench;
mod compare;
mod console;
mod error;
mod output;
mod plants_cmd;
mod progress;
mod report_intro;
mod reproduce;
mod run;
mod serve;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Nonlinear model predictive control: prioritised goals, GA-based NMPC, stair-like control and
/// nonlinear EPSAC, in closed-loop simulation.
#[derive(Debug, Parser)]
#[command(name = "strata", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one scenario file and write trajectory.csv, summary.json and plot.svg.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Set a scalar key of the scenario file by its dotted path, as a [sweep] does
        /// (repeatable): --set problem.prediction_horizon=20 --set controller.kind=nmpc.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Exit with status 4 when a step did not end `solved` or `open` (the outputs are
        /// written all the same).
        #[arg(long)]
        strict: bool,
        /// Accept a run whose estimated work is above the limit of 10^10 model steps (the
        /// size limits stay; memory stays bounded: the run is streamed).
        #[arg(long)]
        allow_large: bool,
    },
    /// Run a scenario's controller and estimator on a live plant: answer measurements with
    /// inputs over a line protocol (newline-delimited JSON over TCP) and/or OPC UA
    /// (docs/online.md).
    Serve {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Line protocol: address to listen on (port 0: any free port; the address is
        /// printed). Default 127.0.0.1:7700 when --opcua is not given.
        #[arg(long)]
        listen: Option<String>,
        /// OPC UA: address to listen on, HOST:PORT (port 0: any free port; the endpoint URL
        /// is printed).
        #[arg(long, value_name = "ADDR")]
        opcua: Option<String>,
        /// OPC UA timing: triggered (the client writes the measurements, then `trigger`) or
        /// periodic (the server steps at the sample time on its own clock).
        #[arg(long, value_enum, default_value = "triggered")]
        opcua_mode: serve::OpcuaMode,
        /// OPC UA, periodic mode: seconds after each sample's start at which its answer is
        /// published (default: half the sample time).
        #[arg(long, value_name = "SECONDS")]
        opcua_deadline: Option<f64>,
        /// OPC UA: clients may write the references.
        #[arg(long)]
        writable_references: bool,
        /// OPC UA: a file of USER:PASSWORD lines (needed with --allow-remote).
        #[arg(long, value_name = "FILE")]
        opcua_users: Option<PathBuf>,
        /// OPC UA: the PKI folder (the server's certificate and key, created if missing with
        /// --allow-remote; trusted/ and rejected/ client certificates). Default: `pki` with
        /// --allow-remote, a folder in the system's temporary directory otherwise.
        #[arg(long, value_name = "DIR")]
        opcua_pki: Option<PathBuf>,
        /// Set a scalar key of the scenario file by its dotted path (repeatable), as for
        /// `run`: --set controller.max_duration=0.05.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Accept addresses other than loopback (needs --token-file for the line protocol,
        /// --opcua-users for OPC UA).
        #[arg(long)]
        allow_remote: bool,
        /// A file holding the token every line-protocol connection must present (needed with
        /// --allow-remote).
        #[arg(long)]
        token_file: Option<PathBuf>,
        /// Largest request line, bytes.
        #[arg(long, default_value_t = 65536)]
        max_message_bytes: usize,
        /// Connections served at once; more are refused with an answer.
        #[arg(long, default_value_t = 16)]
        max_connections: usize,
        /// Requests per second per connection.
        #[arg(long, default_value_t = 1000.0)]
        max_rate: f64,
        /// Seconds a connection may stay silent before it is closed.
        #[arg(long, default_value_t = 300.0)]
        idle_timeout: f64,
        /// Pin the server (the controller, every connection and the OPC UA runtime) to this
        /// CPU, as real-time deployments do; a local client pinned to the same CPU gets the
        /// shortest round trip (docs/online.md, "Latency").
        #[arg(long, value_name = "N")]
        cpu: Option<usize>,
    },
    /// Rerun every published experiment, compare with the papers, write report.md and
    /// checks.json; exit status 1 if any check fails, 2 if `--only` matches no experiment id.
    Reproduce {
        /// Output directory (created if missing).
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Run only the experiments whose id contains this text.
        #[arg(long)]
        only: Option<String>,
    },
    /// Run scenarios of one plant (different controllers or settings) and write compare.md,
    /// compare.json and compare.svg: closed-loop cost with the first scenario's weights, IAE,
    /// violations, statuses and per-step times with their ratio to the first run.
    Compare {
        /// Two or more scenario files (TOML) of one plant.
        #[arg(required = true, num_args = 1..)]
        scenarios: Vec<PathBuf>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "compare")]
        out: PathBuf,
        /// Set a scalar key by its dotted path in every scenario (repeatable), as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run every variant of a scenario's [sweep] section (plant parameters, noise seeds, any
    /// scalar key) in parallel and write sweep.csv, sweep.json and sweep.svg; or, with
    /// --emit, one scenario file per variant and manifest.json.
    Sweep {
        /// Scenario file (TOML) with a [sweep] section.
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, default_value = "sweep")]
        out: PathBuf,
        /// Threads (0: one per core). The results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Keep the runs already in OUT/sweep.csv and run only the others.
        #[arg(long)]
        resume: bool,
        /// Write one scenario file per variant and manifest.json to this directory instead of
        /// running them.
        #[arg(long, conflicts_with_all = ["collect", "resume"])]
        emit: Option<PathBuf>,
        /// Build sweep.csv, sweep.json and sweep.svg from the run folders in this directory
        /// (DIR/variant_NNNNN/, written by `strata run` on the files of --emit) instead of
        /// running.
        #[arg(long, conflicts_with = "resume")]
        collect: Option<PathBuf>,
    },
    /// Measure every controller on the benchmark problems (per-step time median / p95 / max,
    /// model evaluations per step, the bare cost of that model work) and the per-step time
    /// against the prediction horizon; print the table and write bench.md, bench.json and
    /// bench.svg.
    Bench {
        /// Output directory (created if missing).
        #[arg(long, default_value = "bench-results")]
        out: PathBuf,
        /// One closed loop per case and a shorter scaling curve, without the slowest case
        /// (a few seconds instead of about a minute).
        #[arg(long)]
        quick: bool,
        /// Measure only the cases whose id contains this text (and no scaling curve unless
        /// it contains `scaling`).
        #[arg(long)]
        only: Option<String>,
    },
    /// List the built-in plants with their signals and parameters, or the plant of a scenario
    /// file (`--file`), built-in or written as equations.
    Plants {
        /// Scenario file whose plant to list.
        #[arg(long)]
        file: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    // `strata help --help` (and `strata help -h`): the help of the help command itself.
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 3 && args[1] == "help" && (args[2] == "--help" || args[2] == "-h") {
        crate::console::say(
            "Print the help of strata or of one of its commands.\n\nUsage: strata help [COMMAND]\n\nCommands: run, serve, reproduce, compare, sweep, bench, plants, help",
        );
        return ExitCode::SUCCESS;
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            scenario,
            out,
            set,
            strict,
            allow_large,
        } => run::run(&scenario, &out, &set, strict, allow_large),
        Command::Serve {
            scenario,
            listen,
            opcua,
            opcua_mode,
            opcua_deadline,
            writable_references,
            opcua_users,
            opcua_pki,
            set,
            allow_remote,
            token_file,
            max_message_bytes,
            max_connections,
            max_rate,
            idle_timeout,
            cpu,
        } => run::parse_settings(&set).and_then(|set| {
            serve::serve(
                &scenario,
                &set,
                serve::Settings {
                    line: serve::LineSettings {
                        listen,
                        token_file,
                        max_message_bytes,
                        max_connections,
                        max_rate,
                        idle_timeout,
                    },
                    opcua: opcua.map(|address| serve::OpcuaSettings {
                        address,
                        mode: opcua_mode,
                        writable_references,
                        users_file: opcua_users,
                        pki_dir: opcua_pki,
                        deadline: opcua_deadline,
                    }),
                    allow_remote,
                    cpu,
                },
            )
        }),
        Command::Reproduce { out, only } => reproduce::reproduce(&out, only.as_deref()),
        Command::Bench { out, quick, only } => bench::bench(&out, quick, only.as_deref()),
        Command::Plants { file } => plants_cmd::plants(file.as_deref()),
        Command::Compare {
            scenarios,
            out,
            set,
        } => compare::compare(&scenarios, &out, &set),
        Command::Sweep {
            scenario,
            out,
            threads,
            resume,
            emit,
            collect,
        } => sweep::sweep(
            &scenario,
            &out,
            &sweep::Mode {
                threads,
                resume,
                emit: emit.as_deref(),
                collect: collect.as_deref(),
            },
        ),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            crate::console::warn(&format!("error: {error}"));
            ExitCode::from(error.exit_code())
        }
    }
}
