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
    // Fused pairs (and one triple) in a finished tape, chosen by the compiler where the inner
    // value has no other use: one dispatch and no register round trip for the inner value.
    // Each computes its operations one after the other, in the order written and rounding in
    // between (no hardware fused multiply-add), so results are bit-identical to the unfused
    // instructions in every scalar type.
    /// `1 / (a + c)`
    RecipAddConstant(Reg, f64),
    /// `exp(a · c)`
    ExpScale(Reg, f64),
    /// `exp(a · c) · k`
    ScaledExpScale(Reg, f64, f64),
    /// `a · b + c`
    MultiplyAdd(Reg, Reg, Reg),
    /// `a · b − c`
    MultiplySubtract(Reg, Reg, Reg),
    /// `a − b · c`
    SubtractMultiply(Reg, Reg, Reg),
    /// `(a · b) · c`
    MultiplyMultiply(Reg, Reg, Reg),
    /// `a · c + b`
    ScaleAdd(Reg, f64, Reg),
    /// `(a − b) · c`
    SubtractScale(Reg, Reg, f64),
    /// `a · (c − b)`
    MultiplyConstantMinus(Reg, f64, Reg),
    /// `(−a) · b`
    NegateMultiply(Reg, Reg),
    /// `(a + b) + c`
    AddAdd(Reg, Reg, Reg),
    /// `(a + b) − c`
    AddSubtract(Reg, Reg, Reg),
    /// `(a − b) + c`
    SubtractAdd(Reg, Reg, Reg),
    /// `(a − b) − c`
    SubtractSubtract(Reg, Reg, Reg),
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
            Op::RecipAddConstant(a, _) | Op::ExpScale(a, _) | Op::ScaledExpScale(a, _, _) => {
                [Some(a), None, None]
            }
            Op::ScaleAdd(a, _, b)
            | Op::SubtractScale(a, b, _)
            | Op::MultiplyConstantMinus(a, _, b)
            | Op::NegateMultiply(a, b) => [Some(a), Some(b), None],
            Op::Select(c, a, b)
            | Op::MultiplyAdd(c, a, b)
            | Op::MultiplySubtract(c, a, b)
            | Op::SubtractMultiply(c, a, b)
            | Op::MultiplyMultiply(c, a, b)
            | Op::AddAdd(c, a, b)
            | Op::AddSubtract(c, a, b)
            | Op::SubtractAdd(c, a, b)
            | Op::SubtractSubtract(c, a, b) => [Some(c), Some(a), Some(b)],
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
            Op::RecipAddConstant(a, c) => Op::RecipAddConstant(f(a), c),
            Op::ExpScale(a, c) => Op::ExpScale(f(a), c),
            Op::ScaledExpScale(a, c, k) => Op::ScaledExpScale(f(a), c, k),
            Op::MultiplyAdd(a, b, c) => Op::MultiplyAdd(f(a), f(b), f(c)),
            Op::MultiplySubtract(a, b, c) => Op::MultiplySubtract(f(a), f(b), f(c)),
            Op::SubtractMultiply(a, b, c) => Op::SubtractMultiply(f(a), f(b), f(c)),
            Op::MultiplyMultiply(a, b, c) => Op::MultiplyMultiply(f(a), f(b), f(c)),
            Op::ScaleAdd(a, c, b) => Op::ScaleAdd(f(a), c, f(b)),
            Op::SubtractScale(a, b, c) => Op::SubtractScale(f(a), f(b), c),
            Op::MultiplyConstantMinus(a, c, b) => Op::MultiplyConstantMinus(f(a), c, f(b)),
            Op::NegateMultiply(a, b) => Op::NegateMultiply(f(a), f(b)),
            Op::AddAdd(a, b, c) => Op::AddAdd(f(a), f(b), f(c)),
            Op::AddSubtract(a, b, c) => Op::AddSubtract(f(a), f(b), f(c)),
            Op::SubtractAdd(a, b, c) => Op::SubtractAdd(f(a), f(b), f(c)),
            Op::SubtractSubtract(a, b, c) => Op::SubtractSubtract(f(a), f(b), f(c)),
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
        let r = &mut [S::from(0.0); SMALL];
        self.execute::<S, { SMALL - 1 }>(r, x, u, out);
    }

    #[inline]
    fn run<S: Scalar>(&self, r: &mut [S], x: &[S], u: &[S], out: &mut [S]) {
        self.execute::<S, { usize::MAX }>(r, x, u, out);
    }

    /// Runs the instructions on the registers `r`, every register index masked with `MASK`
    /// (`usize::MAX` to leave indices as they are).
    #[inline(always)]
    fn execute<S: Scalar, const MASK: usize>(&self, r: &mut [S], x: &[S], u: &[S], out: &mut [S]) {
        // Element by element: a slice copy of this runtime length is a call to `memmove`
        // (measured: 5 % of a CSTR step).
        let arguments = x[..self.states].iter().chain(&u[..self.inputs]);
        for (i, &value) in arguments.enumerate() {
            r[i & MASK] = value;
        }
        for &(dst, op) in &self.code {
            let g = |a: Reg| r[a as usize & MASK];
            let value = match op {
                Op::State(i) => x[i as usize],
                Op::Input(i) => u[i as usize],
                Op::Constant(c) => S::from(c),
                Op::Add(a, b) => g(a) + g(b),
                Op::Subtract(a, b) => g(a) - g(b),
                Op::Multiply(a, b) => g(a) * g(b),
                Op::Divide(a, b) => g(a) / g(b),
                Op::Negate(a) => -g(a),
                Op::Recip(a) => g(a).recip(),
                Op::Sqrt(a) => g(a).sqrt(),
                Op::Exp(a) => g(a).exp(),
                Op::Unary(f, a) => unary(f, g(a)),
                Op::Binary(f, a, b) => binary(f, g(a), g(b)),
                Op::AddConstant(a, c) => g(a) + c,
                Op::SubtractConstant(a, c) => g(a) - c,
                Op::ConstantSubtract(c, a) => S::from(c) - g(a),
                Op::MultiplyConstant(a, c) => g(a) * c,
                Op::DivideConstant(a, c) => g(a) / c,
                Op::ConstantDivide(c, a) => S::from(c) / g(a),
                Op::PowerInteger(a, n) => g(a).powi(n),
                Op::PowerConstant(a, c) => g(a).powf(c),
                Op::Select(c, a, b) => {
                    let condition = g(c);
                    if condition.value().is_nan() {
                        condition
                    } else if condition.value() == 0.0 {
                        g(b)
                    } else {
                        g(a)
                    }
                }
                Op::RecipAddConstant(a, c) => (g(a) + c).recip(),
                Op::ExpScale(a, c) => (g(a) * c).exp(),
                Op::ScaledExpScale(a, c, k) => (g(a) * c).exp() * k,
                Op::MultiplyAdd(a, b, c) => g(a) * g(b) + g(c),
                Op::MultiplySubtract(a, b, c) => g(a) * g(b) - g(c),
                Op::SubtractMultiply(a, b, c) => g(a) - g(b) * g(c),
                Op::MultiplyMultiply(a, b, c) => g(a) * g(b) * g(c),
                Op::ScaleAdd(a, c, b) => g(a) * c + g(b),
                Op::SubtractScale(a, b, c) => (g(a) - g(b)) * c,
                Op::MultiplyConstantMinus(a, c, b) => g(a) * (S::from(c) - g(b)),
                Op::NegateMultiply(a, b) => -g(a) * g(b),
                Op::AddAdd(a, b, c) => g(a) + g(b) + g(c),
                Op::AddSubtract(a, b, c) => g(a) + g(b) - g(c),
                Op::SubtractAdd(a, b, c) => g(a) - g(b) + g(c),
                Op::SubtractSubtract(a, b, c) => g(a) - g(b) - g(c),
            };
            r[dst as usize & MASK] = value;
        }
        for (o, &reg) in out.iter_mut().zip(&self.results) {
            *o = r[reg as usize & MASK];
        }
    }
}
