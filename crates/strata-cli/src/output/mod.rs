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

/// A folder inside an output folder (`DIR/.staging-PID`) where a command writes all its files
/// before any of them is moved into `DIR` ([`publish`](Self::publish)): a command that fails
/// (exit 2) or is interrupted leaves `DIR` as it was. Dropped unpublished, it is removed with
/// what it holds.
#[derive(Debug)]
pub struct Staging {
    dir: PathBuf,
    out: PathBuf,
    published: bool,
}

impl Staging {
    /// Creates the staging folder of `out` (claimed by this process).
    pub fn create(out: &Path) -> Result<Self, CliError> {
        let dir = out.join(format!(".staging-{}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|source| CliError::Write {
            path: dir.clone(),
            source,
        })?;
        Ok(Self {
            dir,
            out: out.to_path_buf(),
            published: false,
        })
    }

    /// Where the output `name` is written until it is published.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// On Ctrl-C: remove the staging folder and the lock, say `message` and exit with status
    /// 130. (Without a handler — one is installed already — Ctrl-C ends the process as
    /// usual, and the next command in the folder removes nothing of the previous output.)
    pub fn remove_on_interrupt(&self, message: String) {
        let (dir, out) = (self.dir.clone(), self.out.clone());
        let _ = ctrlc::set_handler(move || {
            let _ = std::fs::remove_dir_all(&dir);
            let _ = std::fs::remove_file(out.join(LOCK));
            crate::console::warn(&message);
            std::process::exit(130);
        });
    }

    /// Removes the files of `DIR` that `stale` says belong to the previous output, moves every
    /// staged file into `DIR` and removes the staging folder.
    pub fn publish(mut self, stale: &dyn Fn(&Path) -> bool) -> Result<(), CliError> {
        let error = |path: &Path| {
            let path = path.to_path_buf();
            move |source| CliError::Write { path, source }
        };
        if let Ok(entries) = std::fs::read_dir(&self.out) {
            for entry in entries.flatten() {
                let path = entry.path();
                if path.is_file() && stale(&path) {
                    std::fs::remove_file(&path).map_err(error(&path))?;
                }
            }
        }
        for entry in std::fs::read_dir(&self.dir)
            .map_err(error(&self.dir))?
            .flatten()
        {
            let to = self.out.join(entry.file_name());
            std::fs::rename(entry.path(), &to).map_err(error(&to))?;
        }
        self.published = true;
        std::fs::remove_dir(&self.dir).map_err(error(&self.dir))
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.published {
            let _removed_if_possible = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// Writes `contents` to `path` through a temporary file in the same directory, named uniquely
/// for this process and write.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), CliError> {
    write_atomic_with(path, |w| w.write_all(contents))
}

/// Writes what `write` writes to `path` through a temporary file in the same directory (named
/// uniquely for this process and write), renamed into place when it is complete; on an error
/// the temporary file is removed and `path` is left as it was.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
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
