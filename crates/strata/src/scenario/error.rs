//! Errors of scenario files: each names the field and what is accepted.

use thiserror::Error;

/// A scenario that cannot be parsed or built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ScenarioError {
    /// The TOML could not be parsed (syntax, unknown field, wrong type); the message carries the
    /// line and column.
    #[error("{message}")]
    Parse {
        /// The parser's message, with line and column.
        message: String,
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

    /// Line and column of the offending value in the file, when known.
    pub fn location(&self) -> Option<(usize, usize)> {
        match self {
            Self::Invalid { location, .. } => *location,
            Self::Parse { .. } => None,
        }
    }

    /// The error with the location of its field in `text` (the scenario file's text).
    pub(crate) fn located_in(self, text: &str) -> Self {
        match self {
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
