//! Files of a run: trajectory CSV, summary JSON and SVG plots, produced by the library's
//! writers ([`strata::io`]); every file is written to a temporary name (unique to the process)
//! and renamed, so a reader never sees a half-written file, and an output folder is claimed
//! with a lock for the whole command ([`OutputDir`]), so that two commands never mix their
//! files in one folder.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use strata::figure::Figure;
use strata::io::figure_svg;

use crate::error::CliError;

/// Name of the lock file of an output folder.
const LOCK: &str = ".strata.lock";

/// An output folder claimed by this process: created if missing, checked writable before any
/// work, and locked (an advisory lock on `DIR/.strata.lock`, released when the process ends,
/// however it ends) so that a second command writing to the same folder is refused instead
/// of mixing files. Dropping it removes the lock file.
#[derive(Debug)]
pub struct OutputDir {
    lock_path: PathBuf,
    lock: std::fs::File,
}

impl OutputDir {
    /// Claims `dir` for writing the files `outputs` (names inside it): refused before any
    /// work when one of them exists and is not a regular file (a folder called `plot.svg`).
    pub fn claim_for(dir: &Path, outputs: &[&str]) -> Result<Self, CliError> {
        for name in outputs {
            let path = dir.join(name);
            if let Ok(meta) = std::fs::symlink_metadata(&path)
                && !meta.is_file()
            {
                return Err(CliError::Write {
                    path,
                    source: std::io::Error::other(
                        "it exists and is not a regular file; accepted: an output folder whose output names are free or regular files",
                    ),
                });
            }
        }
        Self::claim(dir)
    }

    /// Claims `dir`.
    pub fn claim(dir: &Path) -> Result<Self, CliError> {
        let wrap = |source| CliError::Write {
            path: dir.to_path_buf(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(wrap)?;
        let lock_path = dir.join(LOCK);
        let lock = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(wrap)?;
        match lock.try_lock() {
            Ok(()) => Ok(Self { lock_path, lock }),
            Err(std::fs::TryLockError::WouldBlock) => Err(CliError::Busy {
                path: dir.to_path_buf(),
            }),
            Err(std::fs::TryLockError::Error(source)) => Err(wrap(source)),
        }
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        let _removed_if_possible = std::fs::remove_file(&self.lock_path);
        let _released_anyway_at_exit = self.lock.unlock();
    }
}

/// Writes `contents` to `path` through a temporary file in the same directory, named uniquely
/// for this process and write.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), CliError> {
    write_atomic_with(path, &mut |w| w.write_all(contents))
}

/// Writes what `write` writes to `path` through a temporary file in the same directory (named
/// uniquely for this process and write), renamed into place when it is complete; on an error
/// the temporary file is removed and `path` is left as it was.
pub fn write_atomic_with(
    path: &Path,
    write: &mut dyn FnMut(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(), CliError> {
    static WRITES: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(
        ".{name}.tmp-{}-{}",
        std::process::id(),
        WRITES.fetch_add(1, Ordering::Relaxed)
    ));
    let wrap = |source| CliError::Write {
        path: path.to_path_buf(),
        source,
    };
    let written = std::fs::File::create(&tmp).and_then(|file| {
        let mut w = std::io::BufWriter::new(file);
        write(&mut w)?;
        std::io::Write::flush(&mut w)
    });
    if let Err(source) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(wrap(source));
    }
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        wrap(source)
    })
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
