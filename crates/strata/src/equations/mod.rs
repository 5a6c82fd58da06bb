//! Plants written as equations: `der.NAME = "expression"` (continuous) or
//! `next.NAME = "expression"` (difference equations), with parameters, named intermediate
//! expressions and output expressions.
//!
//! An expression is parsed once into a tree, then compiled to a straight-line tape of
//! register instructions (parameters folded in, common subexpressions shared) and evaluated
//! generically over [`Scalar`](crate::model::Scalar), so that Jacobians and sensitivities are
//! exact dual-number derivatives, as for the built-in plants.
//!
//! Expressions: numbers, names, `+ - * / ^` (right-associative, `-x^2 = -(x^2)`), unary minus,
//! parentheses, comparisons `< <= > >= == !=` (1 or 0; NaN if an operand is NaN), the functions
//! `sqrt exp ln log10 sin cos tan asin acos atan atan2 sinh cosh tanh abs min max pow hypot`
//! and `if(c, a, b)` (`a` where `c ≠ 0`, NaN where `c` is NaN), the constants `pi` and `e`.
//! Sizes are capped by [`Limits`].

mod compile;
mod error;
mod lexer;
mod model;
mod parser;
mod plant;
mod syntax;
mod system;
mod tangents;
mod tape;

pub use error::{EquationError, Limits};
pub use model::EquationModel;
pub use plant::{ContinuousEquations, DifferenceEquations};
pub use system::{EquationForm, EquationSystem, ParameterDefinition, Uncertainty};
