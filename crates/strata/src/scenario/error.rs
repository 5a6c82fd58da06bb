//! Errors of scenario files: each names the field and what is accepted.

use thiserror::Error;

/// A scenario that cannot be parsed or built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ScenarioError {
    /// The TOML could not be parsed (syntax, unknown field, wrong type).
    #[error("{message}")]
    Parse {
        /// The parser's message: what is wrong, under the quoted line with a caret.
        message: String,
        /// Line and column (1-based) where the parser stopped.
        location: Option<(usize, usize)>,
    },
    /// A field has a value that is not accepted.
    #[error("field `{field}`: {problem}; accepted: {accepted}")]
    Invalid {
        /// Dotted path of the field (for example `bounds.input.u`).
        field: String,
        /// What is wrong.
        problem: String,
        /// What would be accepted.
        accepted: String,
        /// Line and column (1-based) of the field's value in the file, where the file writes
        /// it (or the deepest part of its path); set by [`Scenario::build`](super::Scenario::build).
        location: Option<(usize, usize)>,
    },
    /// Several errors of one file, each with its own field and location, in the order of the
    /// file's sections; at most [`MAX_REPORTED_ERRORS`](super::limits::MAX_REPORTED_ERRORS).
    #[error("{}", several(errors, *omitted))]
    Several {
        /// The errors, none of them `Several`.
        errors: Vec<ScenarioError>,
        /// How many more the file has beyond those (not shown).
        omitted: usize,
    },
}

/// The first error as it is (its location is the whole error's), then one line per further
/// error, `LINE:COLUMN: message` where its location is known.
fn several(errors: &[ScenarioError], omitted: usize) -> String {
    let mut lines: Vec<String> = errors
        .iter()
        .enumerate()
        .map(|(i, e)| match e.location() {
            Some((line, column)) if i > 0 => format!("{line}:{column}: {e}"),
            _ => e.to_string(),
        })
        .collect();
    if omitted > 0 {
        lines.push(format!("… and {omitted} more errors not shown"));
    }
    lines.join("\n")
}

/// The errors found while reading a file, for reporting them all at once.
#[derive(Debug, Default)]
pub(crate) struct Problems {
    errors: Vec<ScenarioError>,
}

impl Problems {
    /// Adds `error` (each of a [`ScenarioError::Several`]).
    pub fn push(&mut self, error: ScenarioError) {
        self.errors.extend(error.into_errors());
    }

    /// The value of `result`, or `None` with its error kept.
    pub fn keep<T>(&mut self, result: Result<T, ScenarioError>) -> Option<T> {
        result.map_err(|e| self.push(e)).ok()
    }

    /// `Ok` without errors, else the one error or [`ScenarioError::Several`].
    pub fn into_result(self) -> Result<(), ScenarioError> {
        match ScenarioError::from_errors(self.errors) {
            None => Ok(()),
            Some(error) => Err(error),
        }
    }
}

impl ScenarioError {
    /// Shorthand for [`ScenarioError::Invalid`]; a field, problem or accepted text longer than
    /// twice [`MAX_QUOTED_CHARS`](super::limits::MAX_QUOTED_CHARS) (a quoted user value) is cut
    /// to that many characters.
    pub fn invalid(
        field: impl Into<String>,
        problem: impl Into<String>,
        accepted: impl Into<String>,
    ) -> Self {
        let cap = |text: String| {
            if text.chars().count() > 2 * super::limits::MAX_QUOTED_CHARS {
                super::limits::quote(&text)
            } else {
                text
            }
        };
        Self::Invalid {
            field: cap(field.into()),
            problem: cap(problem.into()),
            accepted: cap(accepted.into()),
            location: None,
        }
    }

    /// Line and column of the offending value in the file, when known (of the first error of
    /// [`ScenarioError::Several`]).
    pub fn location(&self) -> Option<(usize, usize)> {
        match self {
            Self::Invalid { location, .. } | Self::Parse { location, .. } => *location,
            Self::Several { errors, .. } => errors.first().and_then(Self::location),
        }
    }

    /// The errors this one stands for: those of [`ScenarioError::Several`], else itself.
    pub fn errors(&self) -> Vec<&ScenarioError> {
        match self {
            Self::Several { errors, .. } => errors.iter().collect(),
            other => vec![other],
        }
    }

    /// [`errors`](Self::errors), owned.
    pub fn into_errors(self) -> Vec<ScenarioError> {
        match self {
            Self::Several { errors, .. } => errors,
            other => vec![other],
        }
    }

    /// The one error of `errors`, [`ScenarioError::Several`] for more (the first
    /// [`MAX_REPORTED_ERRORS`](super::limits::MAX_REPORTED_ERRORS) of them), `None` for none.
    pub fn from_errors(errors: Vec<ScenarioError>) -> Option<Self> {
        let mut errors: Vec<Self> = errors.into_iter().flat_map(Self::into_errors).collect();
        match errors.len() {
            0 => None,
            1 => errors.pop(),
            n => {
                let max = super::limits::MAX_REPORTED_ERRORS;
                errors.truncate(max);
                Some(Self::Several {
                    errors,
                    omitted: n.saturating_sub(max),
                })
            }
        }
    }

    /// The parser's error `error` on `text`: its message (every line cut to
    /// [`MAX_QUOTED_CHARS`](super::limits::MAX_QUOTED_CHARS) around the column, internal names
    /// said in the file's terms) without the parser's "at line L, column C" heading, which
    /// [`location`](Self::location) carries.
    pub(crate) fn parse(text: &str, error: &toml::de::Error) -> Self {
        let start = error.span().map(|span| span.start.min(text.len()));
        let location = start.map(|offset| super::locate::line_column(text, offset));
        let column = location.map_or(0, |(_, column)| column - 1);
        let raw = error.to_string();
        let raw = raw.trim_end();
        let body = match raw.split_once('\n') {
            Some((heading, rest)) if heading.starts_with("TOML parse error at line") => rest,
            _ => raw,
        };
        // What is wrong first (after `file:line:column:`), then the quoted line and its caret.
        let is_quote = |line: &str| {
            let t = line.trim_start();
            t.starts_with('|')
                || t.split_once(" |")
                    .is_some_and(|(n, _)| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()))
        };
        let (quote, problem): (Vec<&str>, Vec<&str>) = body.lines().partition(|l| is_quote(l));
        let ordered = problem
            .into_iter()
            .chain(quote)
            .collect::<Vec<_>>()
            .join("\n");
        Self::Parse {
            message: super::limits::parse_message(&ordered, column),
            location,
        }
    }

    /// The error with the location of its field in `text` (the scenario file's text).
    pub(crate) fn located_in(self, text: &str) -> Self {
        match self {
            Self::Several { errors, omitted } => Self::Several {
                errors: errors.into_iter().map(|e| e.located_in(text)).collect(),
                omitted,
            },
            Self::Invalid {
                field,
                problem,
                accepted,
                location: None,
            } => {
                let location = super::locate::locate(text, &field);
                Self::Invalid {
                    field,
                    problem,
                    accepted,
                    location,
                }
            }
            other => other,
        }
    }
}
