//! Errors of the output writers.

use thiserror::Error;

/// An output could not be produced or written.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The writer failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// A figure could not be drawn (for example a panel names an unknown signal).
    #[error("cannot draw the figure: {0}")]
    Plot(String),
    /// A file read back (a `trajectory.csv`) is not what the writer writes.
    #[error("line {line}: {message}")]
    Malformed {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}
