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
    #[error("{}", scenario_message(path, source))]
    Scenario {
        path: PathBuf,
        source: strata::scenario::ScenarioError,
    },
    /// A `--set` key or value that the scenario does not accept (the key path, the value or
    /// what the built scenario says of it).
    #[error("{}: --set {settings}: {}{}", path.display(), first_line(source), keys_hint(source))]
    Setting {
        path: PathBuf,
        settings: String,
        source: Box<strata::scenario::ScenarioError>,
    },
    /// A `--set` argument that is not `KEY=VALUE`.
    #[error(
        "--set `{setting}`: not KEY=VALUE; accepted: a dotted key of the scenario file and a value, such as --set problem.prediction_horizon=20 or --set controller.kind=nmpc"
    )]
    SettingSyntax { setting: String },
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
    /// `compare` was given scenarios it cannot compare.
    #[error("compare: {message}")]
    Compare { message: String },
    /// Another strata command is writing to the output folder.
    #[error("`{}` is being written by another strata command (it holds the lock on `{}/.strata.lock`); wait for it to finish or choose another --out", path.display(), path.display())]
    Busy { path: PathBuf },
    /// `reproduce --only` matched no registered experiment.
    #[error("no registered experiment id contains `{only}`; the ids are: {}", ids.join(", "))]
    UnknownExperiment { only: String, ids: Vec<String> },
    /// `serve` was given settings it cannot use.
    #[error("serve: {message}")]
    Serve { message: String },
    /// `serve` could not listen on its address.
    #[error("serve: cannot listen on `{address}`: {source}")]
    Listen {
        address: String,
        source: std::io::Error,
    },
    /// `bench --only` matched no benchmark case.
    #[error("no benchmark case id contains `{only}`; the ids are: {}", ids.join(", "))]
    UnknownBenchCase { only: String, ids: Vec<String> },
}

/// `:line:column` of the offending value, when the error knows it (`file:line:column: …`).
fn at(error: &strata::scenario::ScenarioError) -> String {
    error
        .location()
        .map_or_else(String::new, |(line, column)| format!(":{line}:{column}"))
}

/// The first line of an error's message: what is wrong, without the quoted line of the
/// scenario text with the settings applied (which is not the user's file).
fn first_line(error: &strata::scenario::ScenarioError) -> String {
    error.to_string().lines().next().unwrap_or("").to_string()
}

/// One line per error of the file, each `file:line:column: …`, then where the keys are listed
/// (once per section named).
fn scenario_message(path: &std::path::Path, error: &strata::scenario::ScenarioError) -> String {
    let mut lines = Vec::new();
    let mut hints: Vec<String> = Vec::new();
    for e in error.errors() {
        lines.push(format!("{}{}: {e}", path.display(), at(e)));
        let hint = keys_hint(e);
        if !hint.is_empty() && !hints.contains(&hint) {
            hints.push(hint);
        }
    }
    if let strata::scenario::ScenarioError::Several { omitted, .. } = error
        && *omitted > 0
    {
        lines.push(format!(
            "{}: … and {omitted} more errors not shown",
            path.display()
        ));
    }
    // A single error keeps its hint on its line.
    match (lines.len(), hints.len()) {
        (1, _) => format!("{}{}", lines[0], hints.concat()),
        _ => {
            let hints: Vec<&str> = hints.iter().map(|h| h.trim_start()).collect();
            let mut text = lines.join("\n");
            for hint in hints {
                text.push('\n');
                text.push_str(hint);
            }
            text
        }
    }
}

/// Where the keys of the section an error is in are listed, when the message does not say it
/// already: `[problem]` in docs/problem.md, the GA's `[controller]` keys in
/// docs/goals-and-priorities.md, EPSAC's in docs/epsac.md.
fn keys_hint(error: &strata::scenario::ScenarioError) -> String {
    let text = error.to_string();
    if text.contains("docs/") {
        return String::new();
    }
    let field = match error {
        strata::scenario::ScenarioError::Invalid { field, .. } => field.as_str(),
        _ => return String::new(),
    };
    let section = field.split(['.', '[']).next().unwrap_or("");
    match section {
        "problem" | "bounds" | "estimator" => {
            " (the keys and what they accept: docs/problem.md)".to_string()
        }
        "controller" => " (the keys of [controller]: docs/goals-and-priorities.md for lmga and psmga, docs/epsac.md for epsac, docs/problem.md for all)"
            .to_string(),
        _ => String::new(),
    }
}

impl CliError {
    /// The error of `--set` `settings` on the scenario file `path`.
    pub fn setting(
        path: &std::path::Path,
        settings: &[(String, String)],
        source: strata::scenario::ScenarioError,
    ) -> Self {
        Self::Setting {
            path: path.to_path_buf(),
            settings: settings
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" --set "),
            source: Box::new(source),
        }
    }

    /// 2 for bad input and I/O (an unknown experiment id included), 3 for a simulation that
    /// stopped early.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Simulation { .. } => 3,
            _ => 2,
        }
    }
}
