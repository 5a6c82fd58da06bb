//! Errors of the command-line tool, with their exit codes.

use std::path::PathBuf;

use thiserror::Error;

/// What went wrong, for the one-paragraph message and the exit code.
#[derive(Debug, Error)]
pub enum CliError {
    /// The scenario file could not be read.
    #[error("cannot read scenario file `{}`: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The scenario file is malformed or inconsistent.
    #[error("{}: {source}", path.display())]
    Scenario {
        path: PathBuf,
        source: strata::scenario::ScenarioError,
    },
    /// An output could not be written.
    #[error("cannot write `{}`: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error("cannot draw `{}`: {message}", path.display())]
    Plot { path: PathBuf, message: String },
    /// The simulation stopped early; the outputs hold what was simulated.
    #[error("{}: the simulation stopped early: {source}; the {steps} samples simulated until then are written to `{}`", scenario.display(), out.display())]
    Simulation {
        scenario: PathBuf,
        out: PathBuf,
        steps: usize,
        source: Box<strata::SimError>,
    },
    /// An experiment failed to run.
    #[error("experiment `{id}` failed to run: {message}")]
    Experiment { id: String, message: String },
}

impl CliError {
    /// 2 for bad input and I/O, 3 for a simulation that stopped early.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Simulation { .. } => 3,
            Self::Experiment { .. } => 1,
            _ => 2,
        }
    }
}
