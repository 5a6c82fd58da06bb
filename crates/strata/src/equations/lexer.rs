//! Splits an expression into tokens, each with the column where it starts. Hand-written with
//! the parser (see there why no parser crate is used): sixteen token kinds, and the column of
//! each is what the error messages need.

use super::error::{EquationError, Limits};

/// One token of an expression.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum TokenKind {
    /// A number literal (`2`, `0.5`, `1.287e12`).
    Number(f64),
    /// A name: a state, input, parameter, `let`, constant or function.
    Name(String),
    /// `+`
    Plus,
    /// `-`
    Minus,
    /// `*`
    Star,
    /// `/`
    Slash,
    /// `^`
    Caret,
    /// `(`
    Open,
    /// `)`
    Close,
    /// `,`
    Comma,
    /// `<`
    Less,
    /// `<=`
    LessEqual,
    /// `>`
    Greater,
    /// `>=`
    GreaterEqual,
    /// `==`
    Equal,
    /// `!=`
    NotEqual,
}

/// A token and the 0-based character column where it starts.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Token {
    pub kind: TokenKind,
    pub column: usize,
}

/// Whether `c` may start a name.
pub(crate) fn name_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

/// Whether `c` may continue a name.
pub(crate) fn name_continue(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Tokens of `text`. Errors carry the column of the offending character.
pub(crate) fn tokens(text: &str) -> Result<Vec<Token>, EquationError> {
    let chars: Vec<char> = text.chars().collect();
    if chars.len() > Limits::EXPRESSION_CHARS {
        return Err(EquationError::at(
            0,
            format!(
                "the expression has {} characters, more than the limit of {}",
                chars.len(),
                Limits::EXPRESSION_CHARS
            ),
            "split it into named intermediate expressions in [plant.let]",
        ));
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let column = i;
        let single = |kind| Token { kind, column };
        match c {
            ' ' | '\t' | '\n' | '\r' => {
                i += 1;
                continue;
            }
            '+' => out.push(single(TokenKind::Plus)),
            '-' => out.push(single(TokenKind::Minus)),
            '*' => out.push(single(TokenKind::Star)),
            '/' => out.push(single(TokenKind::Slash)),
            '^' => out.push(single(TokenKind::Caret)),
            '(' => out.push(single(TokenKind::Open)),
            ')' => out.push(single(TokenKind::Close)),
            ',' => out.push(single(TokenKind::Comma)),
            '<' | '>' | '=' | '!' => {
                let next_is_equal = chars.get(i + 1) == Some(&'=');
                let kind = match (c, next_is_equal) {
                    ('<', false) => TokenKind::Less,
                    ('<', true) => TokenKind::LessEqual,
                    ('>', false) => TokenKind::Greater,
                    ('>', true) => TokenKind::GreaterEqual,
                    ('=', true) => TokenKind::Equal,
                    ('!', true) => TokenKind::NotEqual,
                    _ => {
                        return Err(EquationError::at(
                            column,
                            format!("`{c}` alone is not an operator"),
                            "comparisons < <= > >= == != (inside if(condition, a, b))",
                        ));
                    }
                };
                out.push(single(kind));
                if next_is_equal {
                    i += 1;
                }
            }
            c if c.is_ascii_digit() || c == '.' => {
                let (value, end) = number(&chars, i)?;
                out.push(Token {
                    kind: TokenKind::Number(value),
                    column,
                });
                i = end;
                continue;
            }
            c if name_start(c) => {
                let mut end = i;
                while end < chars.len() && name_continue(chars[end]) {
                    end += 1;
                }
                out.push(Token {
                    kind: TokenKind::Name(chars[i..end].iter().collect()),
                    column,
                });
                i = end;
                continue;
            }
            c => {
                let shown = if c.is_control() {
                    format!("the control character U+{:04X}", c as u32)
                } else {
                    format!("`{c}`")
                };
                return Err(EquationError::at(
                    column,
                    format!("{shown} cannot appear in an expression"),
                    "numbers, names, + - * / ^, parentheses, commas and comparisons < <= > >= == !=",
                ));
            }
        }
        i += 1;
    }
    Ok(out)
}

/// Reads a number literal starting at `start`: digits, an optional fraction and an optional
/// exponent (`1`, `2.5`, `.5`, `1e-3`, `6.02E23`).
fn number(chars: &[char], start: usize) -> Result<(f64, usize), EquationError> {
    let mut end = start;
    let digits = |end: &mut usize| {
        while *end < chars.len() && chars[*end].is_ascii_digit() {
            *end += 1;
        }
    };
    digits(&mut end);
    if end < chars.len() && chars[end] == '.' {
        end += 1;
        digits(&mut end);
    }
    if end < chars.len() && matches!(chars[end], 'e' | 'E') {
        let mut exponent = end + 1;
        if exponent < chars.len() && matches!(chars[exponent], '+' | '-') {
            exponent += 1;
        }
        if exponent < chars.len() && chars[exponent].is_ascii_digit() {
            end = exponent;
            digits(&mut end);
        }
    }
    let text: String = chars[start..end].iter().collect();
    let bad = || {
        EquationError::at(
            start,
            format!("`{text}` is not a number"),
            "a decimal number such as 2, 0.5, .5 or 1.287e12",
        )
    };
    if end < chars.len() && name_continue(chars[end]) {
        return Err(EquationError::at(
            end,
            format!("a number may not run into a name (`{text}{}`)", chars[end]),
            "an operator between them, for example 2*x",
        ));
    }
    let value: f64 = text.parse().map_err(|_| bad())?;
    if !value.is_finite() {
        return Err(EquationError::at(
            start,
            format!("`{text}` overflows to infinity"),
            "a finite number (at most about 1.8e308)",
        ));
    }
    Ok((value, end))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_names_and_operators() {
        let t = tokens("2.5e-1*x_1 <= .5").unwrap();
        assert_eq!(t[0].kind, TokenKind::Number(0.25));
        assert_eq!(t[1].kind, TokenKind::Star);
        assert_eq!(t[2].kind, TokenKind::Name("x_1".into()));
        assert_eq!(t[3].kind, TokenKind::LessEqual);
        assert_eq!(t[3].column, 11);
        assert_eq!(t[4].kind, TokenKind::Number(0.5));
    }

    #[test]
    fn bad_characters_point_at_the_column() {
        let e = tokens("x + y $ 2").unwrap_err();
        assert_eq!(e.column, Some(6));
        let e = tokens("x = y").unwrap_err();
        assert_eq!(e.column, Some(2));
        let e = tokens("2x").unwrap_err();
        assert_eq!(e.column, Some(1));
    }

    #[test]
    fn overlong_expressions_are_refused() {
        let text = "x+".repeat(60_000);
        assert!(tokens(&text).unwrap_err().problem.contains("limit"));
    }
}
