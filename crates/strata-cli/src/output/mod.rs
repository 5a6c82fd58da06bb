//! File formats: trajectory CSV, summary JSON, SVG plots; every file is written to a temporary
//! name and renamed, so a reader never sees a half-written file.

mod csv;
mod plot;
mod summary;

pub use csv::write_trajectory;
pub use plot::write_figure;
pub use summary::summary_json;

use std::path::Path;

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
