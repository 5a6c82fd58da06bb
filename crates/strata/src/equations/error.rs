//! Errors of equation models: the field, the column in the expression, what is accepted.

use thiserror::Error;

/// The documented size limits of an equation model. Each exists so that a typo or a generated
/// file cannot exhaust the stack or the memory; all are far above hand-written models.
#[derive(Debug, Clone, Copy)]
pub struct Limits;

impl Limits {
    /// Longest expression, in characters.
    pub const EXPRESSION_CHARS: usize = 10_000;
    /// Deepest nesting of one expression (parentheses, function calls, operators): the parser
    /// and the compiler recurse once per level, so this bounds their stack use.
    pub const NESTING: usize = 256;
    /// Longest chain of operations in one expression (`a + b + c + …` counts one per `+`): the
    /// compiler recurses once per link.
    pub const TREE_HEIGHT: usize = 2_000;
    /// Most states (and most inputs, and most outputs).
    pub const SIGNALS: usize = 1_000;
    /// Most parameters, and most named intermediate expressions (`let`).
    pub const NAMES: usize = 10_000;
    /// Most instructions of one compiled tape.
    pub const INSTRUCTIONS: usize = 1_000_000;
}

/// Characters of the expression quoted on each side of the column in a message.
const QUOTE_RADIUS: usize = 30;

/// An equation model that cannot be built: which field, where in its expression, what is wrong
/// and what would be accepted.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{}", self.message())]
pub struct EquationError {
    /// Dotted path of the field relative to the plant (for example `der.h1`, `let.k1`,
    /// `parameters.A1`); empty while the error travels up from the lexer.
    pub field: String,
    /// 0-based character column in the expression, when the error is inside one.
    pub column: Option<usize>,
    /// The expression, quoted around the column in the message.
    pub expression: Option<String>,
    /// What is wrong.
    pub problem: String,
    /// What would be accepted.
    pub accepted: String,
}

impl EquationError {
    /// An error at `column` of the expression being read.
    pub(crate) fn at(
        column: usize,
        problem: impl Into<String>,
        accepted: impl Into<String>,
    ) -> Self {
        Self {
            field: String::new(),
            column: Some(column),
            expression: None,
            problem: problem.into(),
            accepted: accepted.into(),
        }
    }

    /// An error of a whole field (no column).
    pub(crate) fn field(
        field: impl Into<String>,
        problem: impl Into<String>,
        accepted: impl Into<String>,
    ) -> Self {
        Self {
            field: field.into(),
            column: None,
            expression: None,
            problem: problem.into(),
            accepted: accepted.into(),
        }
    }

    /// Attaches the field and the expression the column refers to.
    pub(crate) fn in_expression(mut self, field: &str, expression: &str) -> Self {
        self.field = field.to_string();
        self.expression = Some(expression.to_string());
        self
    }

    /// The problem with the column and a quote of at most about 60 characters around it,
    /// the column marked with `⟨here⟩`.
    pub fn located_problem(&self) -> String {
        match (self.column, &self.expression) {
            (Some(column), Some(text)) => {
                let chars: Vec<char> = text.chars().collect();
                let column = column.min(chars.len());
                let from = column.saturating_sub(QUOTE_RADIUS);
                let to = (column + QUOTE_RADIUS).min(chars.len());
                let clean = |s: &[char]| -> String {
                    s.iter()
                        .map(|c| if c.is_control() { ' ' } else { *c })
                        .collect()
                };
                format!(
                    "column {}: {} in \"{}{}⟨here⟩{}{}\"",
                    column + 1,
                    self.problem,
                    if from > 0 { "…" } else { "" },
                    clean(&chars[from..column]),
                    clean(&chars[column..to]),
                    if to < chars.len() { "…" } else { "" },
                )
            }
            (Some(column), None) => format!("column {}: {}", column + 1, self.problem),
            _ => self.problem.clone(),
        }
    }

    fn message(&self) -> String {
        format!(
            "field `{}`: {}; accepted: {}",
            self.field,
            self.located_problem(),
            self.accepted
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_at_most_sixty_characters_around_the_column() {
        let text = format!("{}BAD{}", "a+".repeat(100), "+b".repeat(100));
        let e = EquationError::at(200, "unknown name `BAD`", "known names")
            .in_expression("der.x", &text);
        let message = e.to_string();
        assert!(message.contains("column 201"));
        assert!(message.contains("⟨here⟩BAD"));
        let quoted = message.split('"').nth(1).unwrap();
        assert!(quoted.chars().count() <= 2 * QUOTE_RADIUS + 8, "{quoted}");
    }
}
