//! Progress on standard error: a bar on a terminal, plain lines otherwise (a log, CI), so that
//! a long command is never silent.

use std::io::IsTerminal as _;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A run shorter than this shows no progress.
const QUIET_FOR: Duration = Duration::from_secs(3);
/// Time between two plain progress lines, off a terminal.
const LINE_EVERY: Duration = Duration::from_secs(10);

/// The progress bar of the project's commands (`{msg} [====>   ] pos/len (elapsed, eta)`),
/// drawn on standard error when it is a terminal.
pub fn progress_bar(total: u64, message: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if let Ok(style) =
        ProgressStyle::with_template("{msg:40!} [{bar:30}] {pos}/{len} ({elapsed}, eta {eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message.to_string());
    bar
}

/// Progress of one long loop (the samples of a run) that says nothing for the first
/// [`QUIET_FOR`]: then a bar on a terminal, or a line every [`LINE_EVERY`] on standard error
/// otherwise.
pub struct Quiet {
    bar: ProgressBar,
    terminal: bool,
    started: Instant,
    shown: bool,
    last_line: Instant,
    name: String,
    total: u64,
}

impl Quiet {
    /// Progress of `total` units of the work called `name`.
    pub fn new(total: u64, name: &str) -> Self {
        let bar = progress_bar(total, name);
        bar.set_draw_target(ProgressDrawTarget::hidden());
        let now = Instant::now();
        Self {
            bar,
            terminal: std::io::stderr().is_terminal(),
            started: now,
            shown: false,
            last_line: now,
            name: name.to_string(),
            total,
        }
    }

    /// `done` units are done.
    pub fn set(&mut self, done: u64) {
        self.bar.set_position(done);
        let elapsed = self.started.elapsed();
        if elapsed < QUIET_FOR {
            return;
        }
        if self.terminal {
            if !self.shown {
                self.bar.set_draw_target(ProgressDrawTarget::stderr());
                self.shown = true;
            }
        } else if !self.shown || self.last_line.elapsed() >= LINE_EVERY {
            self.shown = true;
            self.last_line = Instant::now();
            crate::console::warn(&format!(
                "{}: {done}/{} samples ({:.0} %), {:.1} s",
                self.name,
                self.total,
                100.0 * done as f64 / self.total.max(1) as f64,
                elapsed.as_secs_f64()
            ));
        }
    }

    /// Removes the bar; off a terminal, a run that printed progress says that it ended.
    pub fn finish(self) {
        self.bar.finish_and_clear();
        if self.shown && !self.terminal {
            crate::console::warn(&format!(
                "{}: simulation ended after {:.1} s",
                self.name,
                self.started.elapsed().as_secs_f64()
            ));
        }
    }
}

/// Progress of a list of tasks (the experiments of `reproduce`): a bar on a terminal, and one
/// line per finished task on standard error (`[3/27] nmpc-robot … 4.1 s`), on a terminal (above
/// the bar) or not.
pub struct Steps {
    bar: ProgressBar,
    terminal: bool,
    total: usize,
    done: usize,
}

impl Steps {
    /// Progress of `total` tasks.
    pub fn new(total: usize, message: &str) -> Self {
        Self {
            bar: progress_bar(total as u64, message),
            terminal: std::io::stderr().is_terminal(),
            total,
            done: 0,
        }
    }

    /// Task `name` starts.
    pub fn start(&self, name: &str) {
        self.bar
            .set_message(format!("[{}/{}] {name}", self.done + 1, self.total));
    }

    /// Task `name` ended after `seconds`.
    pub fn finish_one(&mut self, name: &str, seconds: f64) {
        self.done += 1;
        let line = format!("[{}/{}] {name} … {seconds:.1} s", self.done, self.total);
        if self.terminal {
            self.bar.println(line);
        } else {
            crate::console::warn(&line);
        }
        self.bar.inc(1);
    }

    /// Removes the bar.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}
