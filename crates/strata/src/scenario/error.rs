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
    },
}

impl ScenarioError {
    /// Shorthand for [`ScenarioError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        problem: impl Into<String>,
        accepted: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            field: field.into(),
            problem: problem.into(),
            accepted: accepted.into(),
        }
    }
}
