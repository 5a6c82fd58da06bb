//! Lowers expression trees to a [`Tape`]: constants folded (parameters are constants of the
//! tape), common subexpressions shared, unused values dropped, registers reused. Hand-written
//! because the tape is ([`tape`](super::tape) says why): a few passes over straight-line code.

use std::collections::HashMap;

use super::error::{EquationError, Limits};
use super::syntax::{BinaryOp, Expr, ExprKind, Function};
use super::tape::{Binary, Op, Reg, Tape, Unary, binary, unary};

/// A value while compiling: a known constant or the result of an instruction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Value {
    Constant(f64),
    Node(Reg),
}

/// What a name means where it is used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Resolved {
    /// A value already computed (a parameter, a constant, an earlier `let`).
    Value(Value),
    /// State `i`.
    State(u32),
    /// Input `i`.
    Input(u32),
}

/// Largest integer exponent compiled to repeated multiplication (`powi`).
const MAX_INTEGER_EXPONENT: f64 = 1024.0;

/// Builds one tape in SSA form: instruction `i` defines value `i`.
#[derive(Debug, Default)]
pub(crate) struct TapeBuilder {
    ops: Vec<Op>,
    shared: HashMap<(u8, u64, u64, u64), Reg>,
    /// Leave every instruction as it is (to compare fused tapes with unfused ones).
    unfused: bool,
}

fn key(op: &Op) -> (u8, u64, u64, u64) {
    let r = |a: Reg| u64::from(a);
    match *op {
        Op::State(i) => (0, u64::from(i), 0, 0),
        Op::Input(i) => (1, u64::from(i), 0, 0),
        Op::Constant(c) => (2, c.to_bits(), 0, 0),
        Op::Unary(f, a) => (3, f as u64, r(a), 0),
        Op::Binary(f, a, b) => (4, f as u64, r(a), r(b)),
        Op::AddConstant(a, c) => (5, r(a), c.to_bits(), 0),
        Op::SubtractConstant(a, c) => (6, r(a), c.to_bits(), 0),
        Op::ConstantSubtract(c, a) => (7, r(a), c.to_bits(), 0),
        Op::MultiplyConstant(a, c) => (8, r(a), c.to_bits(), 0),
        Op::DivideConstant(a, c) => (9, r(a), c.to_bits(), 0),
        Op::ConstantDivide(c, a) => (10, r(a), c.to_bits(), 0),
        Op::PowerInteger(a, n) => (11, r(a), u64::from(n as u32), 0),
        Op::PowerConstant(a, c) => (12, r(a), c.to_bits(), 0),
        Op::Select(c, a, b) => (13, r(c), r(a), r(b)),
        // Finished-tape forms, never built before `finish`; keyed as what they stand for.
        Op::Add(a, b) => key(&Op::Binary(Binary::Add, a, b)),
        Op::Subtract(a, b) => key(&Op::Binary(Binary::Subtract, a, b)),
        Op::Multiply(a, b) => key(&Op::Binary(Binary::Multiply, a, b)),
        Op::Divide(a, b) => key(&Op::Binary(Binary::Divide, a, b)),
        Op::Negate(a) => key(&Op::Unary(Unary::Negate, a)),
        Op::Recip(a) => key(&Op::Unary(Unary::Recip, a)),
        Op::Sqrt(a) => key(&Op::Unary(Unary::Sqrt, a)),
        Op::Exp(a) => key(&Op::Unary(Unary::Exp, a)),
        // Fused forms, built only by `finish` after every value is shared: never looked up.
        Op::RecipAddConstant(..)
        | Op::ExpScale(..)
        | Op::ScaledExpScale(..)
        | Op::MultiplyAdd(..)
        | Op::MultiplySubtract(..)
        | Op::SubtractMultiply(..)
        | Op::MultiplyMultiply(..)
        | Op::ScaleAdd(..)
        | Op::SubtractScale(..)
        | Op::MultiplyConstantMinus(..)
        | Op::NegateMultiply(..)
        | Op::AddAdd(..)
        | Op::AddSubtract(..)
        | Op::SubtractAdd(..)
        | Op::SubtractSubtract(..) => (u8::MAX, 0, 0, 0),
    }
}

/// The fused instruction computing `op` with the operand `t` replaced by the instruction
/// `inner` that defines it, if there is one (see the fused forms of [`Op`]). Addition is
/// commuted (it is commutative bit for bit in every scalar type: componentwise sums), a
/// product of two registers never.
fn fused(op: Op, t: Reg, inner: Op) -> Option<Op> {
    use Op::*;
    Some(match (op, inner) {
        (Recip(_), AddConstant(a, c)) => RecipAddConstant(a, c),
        (Exp(_), MultiplyConstant(a, c)) => ExpScale(a, c),
        (MultiplyConstant(_, k), ExpScale(a, c)) => ScaledExpScale(a, c, k),
        (Add(x, y), Multiply(a, b)) if x != y => MultiplyAdd(a, b, if x == t { y } else { x }),
        (Add(x, y), MultiplyConstant(a, c)) if x != y => ScaleAdd(a, c, if x == t { y } else { x }),
        (Add(x, y), Add(a, b)) if x != y => AddAdd(a, b, if x == t { y } else { x }),
        (Add(x, y), Subtract(a, b)) if x != y => SubtractAdd(a, b, if x == t { y } else { x }),
        (Subtract(x, y), Multiply(a, b)) if x == t && y != t => MultiplySubtract(a, b, y),
        (Subtract(x, y), Multiply(a, b)) if y == t && x != t => SubtractMultiply(x, a, b),
        (Subtract(x, y), Add(a, b)) if x == t && y != t => AddSubtract(a, b, y),
        (Subtract(x, y), Subtract(a, b)) if x == t && y != t => SubtractSubtract(a, b, y),
        (Multiply(x, y), Multiply(a, b)) if x == t && y != t => MultiplyMultiply(a, b, y),
        (Multiply(x, y), ConstantSubtract(c, b)) if y == t && x != t => {
            MultiplyConstantMinus(x, c, b)
        }
        (Multiply(x, y), Negate(a)) if x == t && y != t => NegateMultiply(a, y),
        (MultiplyConstant(_, c), Subtract(a, b)) => SubtractScale(a, b, c),
        _ => return None,
    })
}

impl TapeBuilder {
    /// An empty tape; `unfused`: [`finish`](Self::finish) fuses no instructions.
    pub(crate) fn new(unfused: bool) -> Self {
        Self {
            unfused,
            ..Self::default()
        }
    }

    fn push(&mut self, op: Op) -> Result<Value, EquationError> {
        let k = key(&op);
        if let Some(&existing) = self.shared.get(&k) {
            return Ok(Value::Node(existing));
        }
        if self.ops.len() >= Limits::INSTRUCTIONS {
            return Err(EquationError::field(
                "",
                format!(
                    "the model compiles to more than {} instructions",
                    Limits::INSTRUCTIONS
                ),
                "a smaller model",
            ));
        }
        let id = self.ops.len() as Reg;
        self.ops.push(op);
        self.shared.insert(k, id);
        Ok(Value::Node(id))
    }

    fn node(&mut self, v: Value) -> Result<Reg, EquationError> {
        match v {
            Value::Node(id) => Ok(id),
            Value::Constant(c) => match self.push(Op::Constant(c))? {
                Value::Node(id) => Ok(id),
                Value::Constant(_) => unreachable_constant(),
            },
        }
    }

    /// Loads a state or an input.
    pub(crate) fn load(&mut self, resolved: Resolved) -> Result<Value, EquationError> {
        match resolved {
            Resolved::Value(v) => Ok(v),
            Resolved::State(i) => self.push(Op::State(i)),
            Resolved::Input(i) => self.push(Op::Input(i)),
        }
    }

    fn unary(&mut self, f: Unary, a: Value) -> Result<Value, EquationError> {
        match a {
            Value::Constant(c) => Ok(Value::Constant(unary(f, c))),
            Value::Node(a) => self.push(Op::Unary(f, a)),
        }
    }

    fn binary(&mut self, f: Binary, a: Value, b: Value) -> Result<Value, EquationError> {
        use Value::{Constant as C, Node as N};
        let op = match (f, a, b) {
            (Binary::Power, a, b) => return self.power(a, b),
            (_, C(x), C(y)) => return Ok(C(binary(f, x, y))),
            (Binary::Add, N(a), C(c)) | (Binary::Add, C(c), N(a)) => Op::AddConstant(a, c),
            (Binary::Subtract, N(a), C(c)) => Op::SubtractConstant(a, c),
            (Binary::Subtract, C(c), N(a)) => Op::ConstantSubtract(c, a),
            (Binary::Multiply, N(a), C(c)) | (Binary::Multiply, C(c), N(a)) => {
                Op::MultiplyConstant(a, c)
            }
            (Binary::Divide, N(a), C(c)) => Op::DivideConstant(a, c),
            (Binary::Divide, C(c), N(a)) if c.to_bits() == 1.0f64.to_bits() => {
                Op::Unary(Unary::Recip, a)
            }
            (Binary::Divide, C(c), N(a)) => Op::ConstantDivide(c, a),
            (f, a, b) => {
                let (a, b) = (self.node(a)?, self.node(b)?);
                Op::Binary(f, a, b)
            }
        };
        self.push(op)
    }

    /// `base ^ exponent`. A constant exponent picks the operation (`x·x` for 2, `sqrt` for ½,
    /// `powi` for other integers, `powf` otherwise), and a constant base is folded with the
    /// same operation, so folding never changes a result.
    fn power(&mut self, base: Value, exponent: Value) -> Result<Value, EquationError> {
        let Value::Constant(c) = exponent else {
            let (a, b) = (self.node(base)?, self.node(exponent)?);
            return self.push(Op::Binary(Binary::Power, a, b));
        };
        let op = |a: Reg| {
            if c.to_bits() == 2.0f64.to_bits() {
                Op::Binary(Binary::Multiply, a, a)
            } else if c.to_bits() == 0.5f64.to_bits() {
                Op::Unary(Unary::Sqrt, a)
            } else if c.fract() == 0.0 && c.abs() <= MAX_INTEGER_EXPONENT {
                Op::PowerInteger(a, c as i32)
            } else {
                Op::PowerConstant(a, c)
            }
        };
        match base {
            _ if c.to_bits() == 1.0f64.to_bits() => Ok(base),
            Value::Node(a) => self.push(op(a)),
            Value::Constant(x) => Ok(Value::Constant(match op(0) {
                Op::Binary(_, _, _) => x * x,
                Op::Unary(_, _) => x.sqrt(),
                Op::PowerInteger(_, n) => x.powi(n),
                _ => x.powf(c),
            })),
        }
    }

    fn select(&mut self, c: Value, a: Value, b: Value) -> Result<Value, EquationError> {
        match c {
            Value::Constant(x) if x.is_nan() => Ok(c),
            Value::Constant(x) => Ok(if x == 0.0 { b } else { a }),
            Value::Node(c) => {
                let (a, b) = (self.node(a)?, self.node(b)?);
                self.push(Op::Select(c, a, b))
            }
        }
    }

    /// Lowers `expr`; `resolve(name, column)` says what a name means.
    pub(crate) fn lower(
        &mut self,
        expr: &Expr,
        resolve: &dyn Fn(&str, usize) -> Result<Resolved, EquationError>,
    ) -> Result<Value, EquationError> {
        match &expr.kind {
            ExprKind::Number(v) => Ok(Value::Constant(*v)),
            ExprKind::Name(name) => {
                let resolved = resolve(name, expr.column)?;
                self.load(resolved)
            }
            ExprKind::Negate(a) => {
                let a = self.lower(a, resolve)?;
                self.unary(Unary::Negate, a)
            }
            ExprKind::Binary(op, a, b) => {
                let a = self.lower(a, resolve)?;
                let b = self.lower(b, resolve)?;
                let f = match op {
                    BinaryOp::Add => Binary::Add,
                    BinaryOp::Subtract => Binary::Subtract,
                    BinaryOp::Multiply => Binary::Multiply,
                    BinaryOp::Divide => Binary::Divide,
                    BinaryOp::Power => Binary::Power,
                    BinaryOp::Less => Binary::Less,
                    BinaryOp::LessEqual => Binary::LessEqual,
                    BinaryOp::Greater => Binary::Greater,
                    BinaryOp::GreaterEqual => Binary::GreaterEqual,
                    BinaryOp::Equal => Binary::Equal,
                    BinaryOp::NotEqual => Binary::NotEqual,
                };
                self.binary(f, a, b)
            }
            ExprKind::Call(function, args) => {
                let mut values = Vec::with_capacity(args.len());
                for arg in args {
                    values.push(self.lower(arg, resolve)?);
                }
                let unary_of = |f| (f, values[0]);
                let (f, a) = match function {
                    Function::Sqrt => unary_of(Unary::Sqrt),
                    Function::Exp => unary_of(Unary::Exp),
                    Function::Ln => unary_of(Unary::Ln),
                    Function::Log10 => unary_of(Unary::Log10),
                    Function::Sin => unary_of(Unary::Sin),
                    Function::Cos => unary_of(Unary::Cos),
                    Function::Tan => unary_of(Unary::Tan),
                    Function::Asin => unary_of(Unary::Asin),
                    Function::Acos => unary_of(Unary::Acos),
                    Function::Atan => unary_of(Unary::Atan),
                    Function::Sinh => unary_of(Unary::Sinh),
                    Function::Cosh => unary_of(Unary::Cosh),
                    Function::Tanh => unary_of(Unary::Tanh),
                    Function::Abs => unary_of(Unary::Abs),
                    Function::Atan2 => return self.binary(Binary::Atan2, values[0], values[1]),
                    Function::Min => return self.binary(Binary::Min, values[0], values[1]),
                    Function::Max => return self.binary(Binary::Max, values[0], values[1]),
                    Function::Hypot => return self.binary(Binary::Hypot, values[0], values[1]),
                    Function::Pow => return self.power(values[0], values[1]),
                    Function::If => return self.select(values[0], values[1], values[2]),
                };
                self.unary(f, a)
            }
        }
    }

    /// Replaces each instruction reading a value that nothing else reads (and that is no
    /// result) by the fused instruction computing both, where there is one; in execution
    /// order, so that a fused value can be fused again.
    fn fuse(&mut self, live: &mut [bool], results: &[Reg]) {
        let mut uses = vec![0usize; self.ops.len()];
        for (op, &live) in self.ops.iter_mut().zip(live.iter()) {
            if live {
                *op = op.flat();
                for a in op.operands().into_iter().flatten() {
                    uses[a as usize] += 1;
                }
            }
        }
        for &id in results {
            uses[id as usize] += 1;
        }
        for id in 0..self.ops.len() {
            if !live[id] {
                continue;
            }
            for t in self.ops[id].operands().into_iter().flatten() {
                if uses[t as usize] != 1 {
                    continue;
                }
                if let Some(op) = fused(self.ops[id], t, self.ops[t as usize]) {
                    self.ops[id] = op;
                    live[t as usize] = false;
                    break;
                }
            }
        }
    }

    /// The tape computing `results` in order: unused instructions dropped, registers reused.
    /// Registers `0..states` hold the states and `states..states + inputs` the inputs (copied
    /// in before the instructions run), so loads cost no instruction.
    pub(crate) fn finish(
        mut self,
        results: &[Value],
        states: usize,
        inputs: usize,
    ) -> Result<Tape, EquationError> {
        let mut result_ids = Vec::with_capacity(results.len());
        for &r in results {
            result_ids.push(self.node(r)?);
        }
        let count = self.ops.len();
        let mut live = vec![false; count];
        for &id in &result_ids {
            live[id as usize] = true;
        }
        for id in (0..count).rev() {
            if live[id] {
                for a in self.ops[id].operands().into_iter().flatten() {
                    live[a as usize] = true;
                }
            }
        }
        if !self.unfused {
            self.fuse(&mut live, &result_ids);
        }
        // Last instruction reading each value; results are read after the last instruction.
        let mut last_use = vec![0usize; count];
        for (id, op) in self.ops.iter().enumerate() {
            if live[id] {
                for a in op.operands().into_iter().flatten() {
                    last_use[a as usize] = id;
                }
            }
        }
        for &id in &result_ids {
            last_use[id as usize] = usize::MAX;
        }
        let mut register = vec![Reg::MAX; count];
        let mut free: Vec<Reg> = Vec::new();
        let mut registers = states + inputs;
        let mut code = Vec::new();
        for id in 0..count {
            if !live[id] {
                continue;
            }
            match self.ops[id] {
                Op::State(i) => {
                    register[id] = i;
                    continue;
                }
                Op::Input(i) => {
                    register[id] = states as Reg + i;
                    continue;
                }
                _ => {}
            }
            let op = self.ops[id].map_operands(|a| register[a as usize]).flat();
            let mut released: [Option<Reg>; 3] = [None; 3];
            for (slot, a) in self.ops[id].operands().into_iter().enumerate() {
                if let Some(a) = a
                    && last_use[a as usize] == id
                    && register[a as usize] as usize >= states + inputs
                    && !released.contains(&Some(register[a as usize]))
                {
                    released[slot] = Some(register[a as usize]);
                }
            }
            free.extend(released.into_iter().flatten());
            let dst = free.pop().unwrap_or_else(|| {
                registers += 1;
                (registers - 1) as Reg
            });
            register[id] = dst;
            code.push((dst, op));
        }
        Ok(Tape {
            code,
            states,
            inputs,
            registers,
            results: result_ids.iter().map(|&id| register[id as usize]).collect(),
        })
    }
}

fn unreachable_constant() -> Result<Reg, EquationError> {
    Err(EquationError::field(
        "",
        "internal: a constant instruction folded to a constant",
        "",
    ))
}
