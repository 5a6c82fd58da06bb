//! Files of a run: trajectory CSV, summary JSON and SVG plots, produced by the library's
//! writers ([`strata::io`]); every file is written to a temporary name and renamed, so a reader
//! never sees a half-written file.

use std::path::Path;

use strata::figure::Figure;
use strata::io::{figure_svg, trajectory_csv};
use strata::sim::Trajectory;

use crate::error::CliError;

/// Writes `contents` to `path` through a temporary file in the same directory.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), CliError> {
    let tmp = path.with_extension("tmp-write");
    let wrap = |source| CliError::Write {
        path: path.to_path_buf(),
        source,
    };
    std::fs::write(&tmp, contents).map_err(wrap)?;
    std::fs::rename(&tmp, path).map_err(wrap)
}

/// Writes `trajectory.csv`-style output to `path`.
pub fn write_trajectory(path: &Path, trajectory: &Trajectory) -> Result<(), CliError> {
    write_atomic(path, trajectory_csv(trajectory).as_bytes())
}

/// Renders a figure to `path`.
pub fn write_figure(path: &Path, figure: &Figure) -> Result<(), CliError> {
    let svg = figure_svg(figure).map_err(|e| CliError::Plot {
        path: path.to_path_buf(),
        message: match e {
            strata::io::OutputError::Plot(message) => message,
            other => other.to_string(),
        },
    })?;
    write_atomic(path, svg.as_bytes())
}
