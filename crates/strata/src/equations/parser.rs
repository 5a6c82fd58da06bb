//! A hand-written precedence-climbing parser for model expressions.
//!
//! The grammar is small (numbers, names, five arithmetic operators, comparisons, calls), and a
//! hand-written parser gives errors that point at the exact column in the user's terms, caps
//! the nesting depth before it can exhaust the stack, and adds no dependency; a parser
//! generator would need adapters for all three.
//!
//! ```text
//! expression := sum (("<" | "<=" | ">" | ">=" | "==" | "!=") sum)?
//! sum        := product (("+" | "-") product)*
//! product    := unary (("*" | "/") unary)*
//! unary      := ("-" | "+") unary | power
//! power      := primary ("^" unary)?            # right-associative; -x^2 = -(x^2)
//! primary    := number | name | name "(" expression ("," expression)* ")" | "(" expression ")"
//! ```

use super::error::{EquationError, Limits};
use super::lexer::{Token, TokenKind, tokens};
use super::syntax::{BinaryOp, Expr, ExprKind, Function, function_names};

/// Parses one expression.
pub(crate) fn parse(text: &str) -> Result<Expr, EquationError> {
    let tokens = tokens(text)?;
    let end = text.chars().count();
    let mut parser = Parser {
        tokens,
        position: 0,
        depth: 0,
        end,
    };
    if parser.tokens.is_empty() {
        return Err(EquationError::at(
            0,
            "the expression is empty",
            "an expression such as -k*x + u",
        ));
    }
    let expr = parser.expression()?;
    if let Some(token) = parser.peek() {
        let column = token.column;
        let hint = match token.kind {
            TokenKind::Close => "a `)` without a matching `(`",
            TokenKind::Comma => "a `,` outside a function call",
            TokenKind::Less
            | TokenKind::LessEqual
            | TokenKind::Greater
            | TokenKind::GreaterEqual
            | TokenKind::Equal
            | TokenKind::NotEqual => "comparisons do not chain (write a < b, not a < b < c)",
            _ => "an operator is missing before this",
        };
        return Err(EquationError::at(
            column,
            format!("unexpected {}: {hint}", describe(&token.kind)),
            "one expression; operators + - * / ^ between operands",
        ));
    }
    Ok(expr)
}

struct Parser {
    tokens: Vec<Token>,
    position: usize,
    depth: usize,
    end: usize,
}

fn describe(kind: &TokenKind) -> String {
    match kind {
        TokenKind::Number(v) => format!("number {v}"),
        TokenKind::Name(n) => format!("name `{n}`"),
        TokenKind::Plus => "`+`".into(),
        TokenKind::Minus => "`-`".into(),
        TokenKind::Star => "`*`".into(),
        TokenKind::Slash => "`/`".into(),
        TokenKind::Caret => "`^`".into(),
        TokenKind::Open => "`(`".into(),
        TokenKind::Close => "`)`".into(),
        TokenKind::Comma => "`,`".into(),
        TokenKind::Less => "`<`".into(),
        TokenKind::LessEqual => "`<=`".into(),
        TokenKind::Greater => "`>`".into(),
        TokenKind::GreaterEqual => "`>=`".into(),
        TokenKind::Equal => "`==`".into(),
        TokenKind::NotEqual => "`!=`".into(),
    }
}

impl Parser {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.position)
    }

    fn peek_kind(&self) -> Option<&TokenKind> {
        self.peek().map(|t| &t.kind)
    }

    fn column(&self) -> usize {
        self.peek().map_or(self.end, |t| t.column)
    }

    fn enter(&mut self) -> Result<(), EquationError> {
        self.depth += 1;
        if self.depth > Limits::NESTING {
            return Err(EquationError::at(
                self.column(),
                format!(
                    "the expression is nested more than {} levels deep",
                    Limits::NESTING
                ),
                "flatter expressions; name parts of it in [plant.let]",
            ));
        }
        Ok(())
    }

    fn combine(&self, kind: ExprKind, column: usize) -> Result<Expr, EquationError> {
        let expr = Expr::node(kind, column);
        if expr.height > Limits::TREE_HEIGHT {
            return Err(EquationError::at(
                column,
                format!(
                    "the expression has more than {} operations in a chain",
                    Limits::TREE_HEIGHT
                ),
                "shorter chains; name parts of it in [plant.let]",
            ));
        }
        Ok(expr)
    }

    fn expression(&mut self) -> Result<Expr, EquationError> {
        self.enter()?;
        let left = self.sum()?;
        let op = match self.peek_kind() {
            Some(TokenKind::Less) => Some(BinaryOp::Less),
            Some(TokenKind::LessEqual) => Some(BinaryOp::LessEqual),
            Some(TokenKind::Greater) => Some(BinaryOp::Greater),
            Some(TokenKind::GreaterEqual) => Some(BinaryOp::GreaterEqual),
            Some(TokenKind::Equal) => Some(BinaryOp::Equal),
            Some(TokenKind::NotEqual) => Some(BinaryOp::NotEqual),
            _ => None,
        };
        let result = match op {
            None => left,
            Some(op) => {
                let column = self.column();
                self.position += 1;
                let right = self.sum()?;
                self.combine(
                    ExprKind::Binary(op, Box::new(left), Box::new(right)),
                    column,
                )?
            }
        };
        self.depth -= 1;
        Ok(result)
    }

    fn sum(&mut self) -> Result<Expr, EquationError> {
        let mut left = self.product()?;
        loop {
            let op = match self.peek_kind() {
                Some(TokenKind::Plus) => BinaryOp::Add,
                Some(TokenKind::Minus) => BinaryOp::Subtract,
                _ => return Ok(left),
            };
            let column = self.column();
            self.position += 1;
            let right = self.product()?;
            left = self.combine(
                ExprKind::Binary(op, Box::new(left), Box::new(right)),
                column,
            )?;
        }
    }

    fn product(&mut self) -> Result<Expr, EquationError> {
        let mut left = self.unary()?;
        loop {
            let op = match self.peek_kind() {
                Some(TokenKind::Star) => BinaryOp::Multiply,
                Some(TokenKind::Slash) => BinaryOp::Divide,
                _ => return Ok(left),
            };
            let column = self.column();
            self.position += 1;
            let right = self.unary()?;
            left = self.combine(
                ExprKind::Binary(op, Box::new(left), Box::new(right)),
                column,
            )?;
        }
    }

    fn unary(&mut self) -> Result<Expr, EquationError> {
        self.enter()?;
        let result = match self.peek_kind() {
            Some(TokenKind::Minus) => {
                let column = self.column();
                self.position += 1;
                let operand = self.unary()?;
                self.combine(ExprKind::Negate(Box::new(operand)), column)?
            }
            Some(TokenKind::Plus) => {
                self.position += 1;
                self.unary()?
            }
            _ => self.power()?,
        };
        self.depth -= 1;
        Ok(result)
    }

    fn power(&mut self) -> Result<Expr, EquationError> {
        let base = self.primary()?;
        if self.peek_kind() == Some(&TokenKind::Caret) {
            let column = self.column();
            self.position += 1;
            let exponent = self.unary()?;
            return self.combine(
                ExprKind::Binary(BinaryOp::Power, Box::new(base), Box::new(exponent)),
                column,
            );
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Expr, EquationError> {
        let column = self.column();
        let Some(token) = self.peek().cloned() else {
            return Err(EquationError::at(
                column,
                "the expression ends where an operand is expected",
                "a number, a name, a function call or a parenthesised expression",
            ));
        };
        self.position += 1;
        match token.kind {
            TokenKind::Number(v) => Ok(Expr::leaf(ExprKind::Number(v), column)),
            TokenKind::Name(name) => {
                if self.peek_kind() == Some(&TokenKind::Open) {
                    self.call(name, column)
                } else {
                    Ok(Expr::leaf(ExprKind::Name(name), column))
                }
            }
            TokenKind::Open => {
                let inner = self.expression()?;
                self.expect_close(column)?;
                Ok(inner)
            }
            other => Err(EquationError::at(
                column,
                format!(
                    "unexpected {} where an operand is expected",
                    describe(&other)
                ),
                "a number, a name, a function call or a parenthesised expression",
            )),
        }
    }

    fn expect_close(&mut self, open_column: usize) -> Result<(), EquationError> {
        if self.peek_kind() == Some(&TokenKind::Close) {
            self.position += 1;
            return Ok(());
        }
        let found = self
            .peek()
            .map_or("the end of the expression".to_string(), |t| {
                describe(&t.kind)
            });
        Err(EquationError::at(
            self.column(),
            format!(
                "expected `)` to close the `(` at column {}, found {found}",
                open_column + 1
            ),
            "balanced parentheses",
        ))
    }

    fn call(&mut self, name: String, column: usize) -> Result<Expr, EquationError> {
        let Some(function) = Function::from_name(&name) else {
            return Err(EquationError::at(
                column,
                format!("`{name}` is not a function"),
                format!("functions: {}", function_names()),
            ));
        };
        self.enter()?;
        let open = self.column();
        self.position += 1;
        let mut args = Vec::new();
        if self.peek_kind() != Some(&TokenKind::Close) {
            loop {
                args.push(self.expression()?);
                if self.peek_kind() == Some(&TokenKind::Comma) {
                    self.position += 1;
                } else {
                    break;
                }
            }
        }
        self.expect_close(open)?;
        if args.len() != function.arity() {
            return Err(EquationError::at(
                column,
                format!(
                    "`{name}` takes {} argument{}, found {}",
                    function.arity(),
                    if function.arity() == 1 { "" } else { "s" },
                    args.len()
                ),
                function.signature(),
            ));
        }
        self.depth -= 1;
        self.combine(ExprKind::Call(function, args), column)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn render(e: &Expr) -> String {
        match &e.kind {
            ExprKind::Number(v) => format!("{v}"),
            ExprKind::Name(n) => n.clone(),
            ExprKind::Negate(a) => format!("(-{})", render(a)),
            ExprKind::Binary(op, a, b) => format!("({} {op:?} {})", render(a), render(b)),
            ExprKind::Call(f, args) => format!(
                "{}({})",
                f.name(),
                args.iter().map(render).collect::<Vec<_>>().join(", ")
            ),
        }
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(
            render(&parse("a - b - c * d / e").unwrap()),
            "((a Subtract b) Subtract ((c Multiply d) Divide e))"
        );
        assert_eq!(render(&parse("-x^2").unwrap()), "(-(x Power 2))");
        assert_eq!(render(&parse("2^3^2").unwrap()), "(2 Power (3 Power 2))");
        assert_eq!(render(&parse("x^-1").unwrap()), "(x Power (-1))");
        assert_eq!(
            render(&parse("if(a < b + 1, min(a, b), 0)").unwrap()),
            "if((a Less (b Add 1)), min(a, b), 0)"
        );
    }

    #[test]
    fn syntax_errors_point_at_the_column() {
        assert_eq!(parse("a + * b").unwrap_err().column, Some(4));
        assert_eq!(parse("(a + b").unwrap_err().column, Some(6));
        assert_eq!(parse("a b").unwrap_err().column, Some(2));
        assert_eq!(parse("a < b < c").unwrap_err().column, Some(6));
        assert_eq!(parse("sqrt(a, b)").unwrap_err().column, Some(0));
        assert_eq!(parse("foo(a)").unwrap_err().column, Some(0));
        assert_eq!(parse("a +").unwrap_err().column, Some(3));
        assert!(parse("   ").unwrap_err().problem.contains("empty"));
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        // 10 000 deep is longer than the length limit, which answers first.
        let text = format!("{}x{}", "(".repeat(10_000), ")".repeat(10_000));
        assert!(parse(&text).unwrap_err().problem.contains("limit"));
        let text = format!("{}x{}", "(".repeat(4_000), ")".repeat(4_000));
        assert!(parse(&text).unwrap_err().problem.contains("nested"));
        let text = format!("{}x", "sqrt(".repeat(1_000));
        assert!(parse(&text).unwrap_err().problem.contains("nested"));
        let text = format!("{}x", "-".repeat(5_000));
        assert!(parse(&text).unwrap_err().problem.contains("nested"));
        let text = format!("x{}", "+x".repeat(4_999));
        assert!(parse(&text).unwrap_err().problem.contains("chain"));
    }
}
