//! The settings of the OPC UA transport of `strata serve`, read from the command line whether
//! or not this build serves OPC UA (the `opcua` feature of strata-cli).

use std::path::PathBuf;

/// How the server is timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// The client writes the measurements, then `trigger`; the server steps and publishes.
    Triggered,
    /// The server steps at the sample time on its own clock with the measurements present.
    Periodic,
}

/// The settings of the OPC UA transport, each with its command-line flag (read by the server
/// only: a build without it reads the address for its refusal).
#[derive(Debug, Clone)]
#[cfg_attr(not(feature = "opcua"), allow(dead_code))]
pub struct Settings {
    /// `--opcua`: address to bind, HOST:PORT (port 0: any free port, printed).
    pub address: String,
    /// `--opcua-mode`: triggered (default) or periodic.
    pub mode: Mode,
    /// `--writable-references`: the client may write `reference.NAME`.
    pub writable_references: bool,
    /// `--opcua-users`: a file of `USER:PASSWORD` lines (needed with `--allow-remote`).
    pub users_file: Option<PathBuf>,
    /// `--opcua-pki`: the server's PKI folder (its certificate, its key, trusted and
    /// rejected client certificates); `None`: `pki` with `--allow-remote`, else a folder in
    /// the system's temporary directory (a None-security endpoint needs no certificate, but
    /// the server keeps the folder's layout).
    pub pki_dir: Option<PathBuf>,
    /// `--opcua-deadline`: in periodic mode, seconds after each sample's start at which its
    /// answer is published; `None`: half the sample time.
    pub deadline: Option<f64>,
}
