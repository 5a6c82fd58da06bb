//! The compiled form of a set of expressions: a straight-line list of register instructions,
//! evaluated in any [`Scalar`] type (plain `f64` for simulation, dual numbers for exact
//! Jacobians and sensitivities). There is no tree to walk at run time: one pass over the
//! instructions computes every result. No expression-evaluation crate is used: those evaluate
//! in `f64` only, and the tape must run in every [`Scalar`] type so that derivatives are exact.

use crate::model::Scalar;

/// Register index.
pub(crate) type Reg = u32;

/// Elementary one-argument functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Unary {
    Negate,
    Recip,
    Sqrt,
    Exp,
    Ln,
    Log10,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Abs,
}

/// Two-argument operations on registers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Binary {
    Add,
    Subtract,
    Multiply,
    Divide,
    Power,
    Atan2,
    Hypot,
    Min,
    Max,
    Less,
    LessEqual,
    Greater,
    GreaterEqual,
    Equal,
    NotEqual,
}

/// One operation; operands are registers (or SSA values while compiling) and inline constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    /// `x[i]`
    State(u32),
    /// `u[i]`
    Input(u32),
    /// A constant.
    Constant(f64),
    /// `f(a)`
    Unary(Unary, Reg),
    /// `a ∘ b`
    Binary(Binary, Reg, Reg),
    /// `a + c`
    AddConstant(Reg, f64),
    /// `a − c`
    SubtractConstant(Reg, f64),
    /// `c − a`
    ConstantSubtract(f64, Reg),
    /// `a · c`
    MultiplyConstant(Reg, f64),
    /// `a / c`
    DivideConstant(Reg, f64),
    /// `c / a`
    ConstantDivide(f64, Reg),
    /// `a^n` for an integer `n`
    PowerInteger(Reg, i32),
    /// `a^c` for a non-integer constant `c`
    PowerConstant(Reg, f64),
    /// `if(c ≠ 0, a, b)` (NaN when `c` is NaN)
    Select(Reg, Reg, Reg),
    // The most frequent operations as variants of their own in a finished tape (one dispatch
    // instead of two); the compiler builds `Binary` and `Unary` and `flat` converts them.
    /// `a + b`
    Add(Reg, Reg),
    /// `a − b`
    Subtract(Reg, Reg),
    /// `a · b`
    Multiply(Reg, Reg),
    /// `a / b`
    Divide(Reg, Reg),
    /// `−a`
    Negate(Reg),
    /// `1 / a`
    Recip(Reg),
    /// `√a`
    Sqrt(Reg),
    /// `exp(a)`
    Exp(Reg),
}

impl Op {
    /// The registers read.
    pub(crate) fn operands(&self) -> [Option<Reg>; 3] {
        match *self {
            Op::State(_) | Op::Input(_) | Op::Constant(_) => [None, None, None],
            Op::Unary(_, a)
            | Op::AddConstant(a, _)
            | Op::SubtractConstant(a, _)
            | Op::ConstantSubtract(_, a)
            | Op::MultiplyConstant(a, _)
            | Op::DivideConstant(a, _)
            | Op::ConstantDivide(_, a)
            | Op::PowerInteger(a, _)
            | Op::PowerConstant(a, _) => [Some(a), None, None],
            Op::Binary(_, a, b)
            | Op::Add(a, b)
            | Op::Subtract(a, b)
            | Op::Multiply(a, b)
            | Op::Divide(a, b) => [Some(a), Some(b), None],
            Op::Negate(a) | Op::Recip(a) | Op::Sqrt(a) | Op::Exp(a) => [Some(a), None, None],
            Op::Select(c, a, b) => [Some(c), Some(a), Some(b)],
        }
    }

    /// The finished-tape form: frequent operations as variants of their own.
    pub(crate) fn flat(self) -> Op {
        match self {
            Op::Binary(Binary::Add, a, b) => Op::Add(a, b),
            Op::Binary(Binary::Subtract, a, b) => Op::Subtract(a, b),
            Op::Binary(Binary::Multiply, a, b) => Op::Multiply(a, b),
            Op::Binary(Binary::Divide, a, b) => Op::Divide(a, b),
            Op::Unary(Unary::Negate, a) => Op::Negate(a),
            Op::Unary(Unary::Recip, a) => Op::Recip(a),
            Op::Unary(Unary::Sqrt, a) => Op::Sqrt(a),
            Op::Unary(Unary::Exp, a) => Op::Exp(a),
            other => other,
        }
    }

    /// The same operation reading other registers.
    pub(crate) fn map_operands(self, f: impl Fn(Reg) -> Reg) -> Op {
        match self {
            Op::State(_) | Op::Input(_) | Op::Constant(_) => self,
            Op::Unary(g, a) => Op::Unary(g, f(a)),
            Op::Binary(g, a, b) => Op::Binary(g, f(a), f(b)),
            Op::AddConstant(a, c) => Op::AddConstant(f(a), c),
            Op::SubtractConstant(a, c) => Op::SubtractConstant(f(a), c),
            Op::ConstantSubtract(c, a) => Op::ConstantSubtract(c, f(a)),
            Op::MultiplyConstant(a, c) => Op::MultiplyConstant(f(a), c),
            Op::DivideConstant(a, c) => Op::DivideConstant(f(a), c),
            Op::ConstantDivide(c, a) => Op::ConstantDivide(c, f(a)),
            Op::PowerInteger(a, n) => Op::PowerInteger(f(a), n),
            Op::PowerConstant(a, c) => Op::PowerConstant(f(a), c),
            Op::Select(c, a, b) => Op::Select(f(c), f(a), f(b)),
            Op::Add(a, b) => Op::Add(f(a), f(b)),
            Op::Subtract(a, b) => Op::Subtract(f(a), f(b)),
            Op::Multiply(a, b) => Op::Multiply(f(a), f(b)),
            Op::Divide(a, b) => Op::Divide(f(a), f(b)),
            Op::Negate(a) => Op::Negate(f(a)),
            Op::Recip(a) => Op::Recip(f(a)),
            Op::Sqrt(a) => Op::Sqrt(f(a)),
            Op::Exp(a) => Op::Exp(f(a)),
        }
    }
}

/// `f(a)` in any scalar type (also used to fold constants while compiling, so that a folded
/// constant is exactly what the run time would compute).
#[inline]
pub(crate) fn unary<S: Scalar>(f: Unary, a: S) -> S {
    match f {
        Unary::Negate => -a,
        Unary::Recip => a.recip(),
        Unary::Sqrt => a.sqrt(),
        Unary::Exp => a.exp(),
        Unary::Ln => a.ln(),
        Unary::Log10 => a.log10(),
        Unary::Sin => a.sin(),
        Unary::Cos => a.cos(),
        Unary::Tan => a.tan(),
        Unary::Asin => a.asin(),
        Unary::Acos => a.acos(),
        Unary::Atan => a.atan(),
        Unary::Sinh => a.sinh(),
        Unary::Cosh => a.cosh(),
        Unary::Tanh => a.tanh(),
        Unary::Abs => a.abs(),
    }
}

/// The smaller (`smaller = true`) or larger argument by value, NaN if either is NaN (so that a
/// non-finite value is never hidden).
fn pick<S: Scalar>(a: S, b: S, smaller: bool) -> S {
    let (x, y) = (a.value(), b.value());
    if x.is_nan() || y.is_nan() {
        return a + b;
    }
    if (x <= y) == smaller { a } else { b }
}

/// `a ∘ b` in any scalar type.
#[inline]
pub(crate) fn binary<S: Scalar>(f: Binary, a: S, b: S) -> S {
    match f {
        Binary::Add => a + b,
        Binary::Subtract => a - b,
        Binary::Multiply => a * b,
        Binary::Divide => a / b,
        Binary::Power => a.powd(b),
        Binary::Atan2 => a.atan2(b),
        Binary::Hypot => (a * a + b * b).sqrt(),
        Binary::Min => pick(a, b, true),
        Binary::Max => pick(a, b, false),
        _ => S::from(compare(f, a.value(), b.value())),
    }
}

/// A comparison: 1 or 0, NaN if an operand is NaN (so that if() never hides a non-finite
/// value).
#[inline(never)]
fn compare(f: Binary, a: f64, b: f64) -> f64 {
    use std::cmp::Ordering::{Equal, Greater, Less};
    let Some(order) = a.partial_cmp(&b) else {
        return f64::NAN;
    };
    let holds = match f {
        Binary::Less => order == Less,
        Binary::LessEqual => order != Greater,
        Binary::Greater => order == Greater,
        Binary::GreaterEqual => order != Less,
        Binary::Equal => order == Equal,
        _ => order != Equal,
    };
    if holds { 1.0 } else { 0.0 }
}

/// Registers up to this count live on the stack; more use one allocation per evaluation.
const SMALL: usize = 16;
/// The second stack tier.
const MEDIUM: usize = 64;

/// A compiled list of instructions and the registers holding the results.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tape {
    /// `(destination, operation)` in execution order (no `State`/`Input` loads: registers
    /// `0..states` and `states..states + inputs` are filled before the instructions run).
    pub code: Vec<(Reg, Op)>,
    /// Number of states copied into the first registers.
    pub states: usize,
    /// Number of inputs copied into the registers after the states.
    pub inputs: usize,
    /// Number of registers used.
    pub registers: usize,
    /// Register of each result, in result order.
    pub results: Vec<Reg>,
}

impl Tape {
    /// Evaluates every result: `out[i]` = result `i` at states `x`, inputs `u`.
    #[inline]
    pub(crate) fn evaluate<S: Scalar>(&self, x: &[S], u: &[S], out: &mut [S]) {
        // The model layer's vector dual numbers take a path of their own (`tangents` says
        // why); the test is on the type, so each instantiation compiles one path.
        if super::tangents::evaluate::<S, 8>(self, x, u, out)
            || super::tangents::evaluate::<S, 6>(self, x, u, out)
            || super::tangents::evaluate::<S, 4>(self, x, u, out)
            || super::tangents::evaluate::<S, 2>(self, x, u, out)
            || super::tangents::evaluate::<S, 1>(self, x, u, out)
        {
            return;
        }
        self.evaluate_generic(x, u, out);
    }

    /// [`evaluate`](Self::evaluate) through the scalar type's own arithmetic only.
    #[inline]
    pub(crate) fn evaluate_generic<S: Scalar>(&self, x: &[S], u: &[S], out: &mut [S]) {
        // Plain f64 runs fastest with the masked indices; for the larger dual numbers the
        // plain loop is faster (measured: the masked loop makes the CSTR's Jacobian 3× slower).
        // The size is a constant of each instantiation, so only one branch is compiled.
        let plain_f64 = std::mem::size_of::<S>() == std::mem::size_of::<f64>();
        if self.registers <= SMALL {
            if plain_f64 {
                self.run_small(x, u, out);
            } else {
                let mut registers = [S::from(0.0); SMALL];
                self.run(&mut registers, x, u, out);
            }
        } else if self.registers <= MEDIUM {
            let mut registers = [S::from(0.0); MEDIUM];
            self.run(&mut registers, x, u, out);
        } else {
            let mut registers = vec![S::from(0.0); self.registers];
            self.run(&mut registers, x, u, out);
        }
    }

    /// Up to [`SMALL`] registers on the stack; masking an index with `SMALL − 1` changes
    /// nothing (every register is below `SMALL`) but lets the compiler drop the bounds checks.
    #[inline]
    fn run_small<S: Scalar>(&self, x: &[S], u: &[S], out: &mut [S]) {
        const M: usize = SMALL - 1;
        let r = &mut [S::from(0.0); SMALL];
        r[..self.states].copy_from_slice(&x[..self.states]);
        r[self.states..self.states + self.inputs].copy_from_slice(&u[..self.inputs]);
        for &(dst, op) in &self.code {
            let d = dst as usize & M;
            match op {
                Op::State(i) => r[d] = x[i as usize],
                Op::Input(i) => r[d] = u[i as usize],
                Op::Constant(c) => r[d] = S::from(c),
                Op::Add(a, b) => r[d] = r[a as usize & M] + r[b as usize & M],
                Op::Subtract(a, b) => r[d] = r[a as usize & M] - r[b as usize & M],
                Op::Multiply(a, b) => r[d] = r[a as usize & M] * r[b as usize & M],
                Op::Divide(a, b) => r[d] = r[a as usize & M] / r[b as usize & M],
                Op::Negate(a) => r[d] = -r[a as usize & M],
                Op::Recip(a) => r[d] = r[a as usize & M].recip(),
                Op::Sqrt(a) => r[d] = r[a as usize & M].sqrt(),
                Op::Exp(a) => r[d] = r[a as usize & M].exp(),
                Op::Unary(f, a) => r[d] = unary(f, r[a as usize & M]),
                Op::Binary(f, a, b) => r[d] = binary(f, r[a as usize & M], r[b as usize & M]),
                Op::AddConstant(a, c) => r[d] = r[a as usize & M] + c,
                Op::SubtractConstant(a, c) => r[d] = r[a as usize & M] - c,
                Op::ConstantSubtract(c, a) => r[d] = S::from(c) - r[a as usize & M],
                Op::MultiplyConstant(a, c) => r[d] = r[a as usize & M] * c,
                Op::DivideConstant(a, c) => r[d] = r[a as usize & M] / c,
                Op::ConstantDivide(c, a) => r[d] = S::from(c) / r[a as usize & M],
                Op::PowerInteger(a, n) => r[d] = r[a as usize & M].powi(n),
                Op::PowerConstant(a, c) => r[d] = r[a as usize & M].powf(c),
                Op::Select(c, a, b) => {
                    let condition = r[c as usize & M];
                    r[d] = if condition.value().is_nan() {
                        condition
                    } else if condition.value() == 0.0 {
                        r[b as usize & M]
                    } else {
                        r[a as usize & M]
                    };
                }
            }
        }
        for (o, &reg) in out.iter_mut().zip(&self.results) {
            *o = r[reg as usize & M];
        }
    }

    #[inline]
    fn run<S: Scalar>(&self, r: &mut [S], x: &[S], u: &[S], out: &mut [S]) {
        r[..self.states].copy_from_slice(&x[..self.states]);
        r[self.states..self.states + self.inputs].copy_from_slice(&u[..self.inputs]);
        for &(dst, op) in &self.code {
            let d = dst as usize;
            match op {
                Op::State(i) => r[d] = x[i as usize],
                Op::Input(i) => r[d] = u[i as usize],
                Op::Constant(c) => r[d] = S::from(c),
                Op::Add(a, b) => r[d] = r[a as usize] + r[b as usize],
                Op::Subtract(a, b) => r[d] = r[a as usize] - r[b as usize],
                Op::Multiply(a, b) => r[d] = r[a as usize] * r[b as usize],
                Op::Divide(a, b) => r[d] = r[a as usize] / r[b as usize],
                Op::Negate(a) => r[d] = -r[a as usize],
                Op::Recip(a) => r[d] = r[a as usize].recip(),
                Op::Sqrt(a) => r[d] = r[a as usize].sqrt(),
                Op::Exp(a) => r[d] = r[a as usize].exp(),
                Op::Unary(f, a) => r[d] = unary(f, r[a as usize]),
                Op::Binary(f, a, b) => r[d] = binary(f, r[a as usize], r[b as usize]),
                Op::AddConstant(a, c) => r[d] = r[a as usize] + c,
                Op::SubtractConstant(a, c) => r[d] = r[a as usize] - c,
                Op::ConstantSubtract(c, a) => r[d] = S::from(c) - r[a as usize],
                Op::MultiplyConstant(a, c) => r[d] = r[a as usize] * c,
                Op::DivideConstant(a, c) => r[d] = r[a as usize] / c,
                Op::ConstantDivide(c, a) => r[d] = S::from(c) / r[a as usize],
                Op::PowerInteger(a, n) => r[d] = r[a as usize].powi(n),
                Op::PowerConstant(a, c) => r[d] = r[a as usize].powf(c),
                Op::Select(c, a, b) => {
                    let condition = r[c as usize];
                    r[d] = if condition.value().is_nan() {
                        condition
                    } else if condition.value() == 0.0 {
                        r[b as usize]
                    } else {
                        r[a as usize]
                    };
                }
            }
        }
        for (o, &reg) in out.iter_mut().zip(&self.results) {
            *o = r[reg as usize];
        }
    }
}
