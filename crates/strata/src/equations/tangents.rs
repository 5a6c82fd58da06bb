//! The tape evaluated on value-and-tangent registers for the vector dual numbers the model
//! layer differentiates with (`num_dual::DualSVec64<K>`, `K` = 1, 2, 4, 6 or 8 directions per
//! pass; see `model::tangent`).
//!
//! Evaluated through num-dual's own arithmetic, every register of the tape would carry the
//! `Option` around num-dual's derivative, tested and copied at each instruction (measured on
//! the CSTR written as equations: the Jacobian 1.35× slower than on this path). Here a register is a plain `(value, [f64; K])`
//! and the frequent instructions apply the same formulas, in the same order, as num-dual
//! (`model::tangent` seeds and reads the numbers the same way whichever path runs): values and
//! finite derivatives are bit-identical to num-dual's. The two can differ only where num-dual
//! skips an absent derivative and a plain zero is multiplied instead (the sign of a zero, or
//! `0 · ∞`). Rare instructions convert their operands to num-dual and use its arithmetic.
//! No crate does this for us: it is the evaluation of this project's own instruction tape.

use std::any::Any;

use nalgebra::SVector;
use num_dual::{Derivative, DualNum, DualSVec64};

use super::tape::{Op, Tape, binary, unary};
use crate::model::Scalar;

/// A register: value and `K` tangent components.
#[derive(Debug, Clone, Copy)]
struct Tangent<const K: usize> {
    re: f64,
    eps: [f64; K],
}

impl<const K: usize> Tangent<K> {
    const ZERO: Self = Self {
        re: 0.0,
        eps: [0.0; K],
    };

    fn from_dual(d: &DualSVec64<K>) -> Self {
        let eps = d.eps.0.map_or([0.0; K], |v| v.into());
        Self { re: d.re, eps }
    }

    fn to_dual(self) -> DualSVec64<K> {
        DualSVec64::new(self.re, Derivative::some(SVector::from(self.eps)))
    }

    fn constant(re: f64) -> Self {
        Self { re, eps: [0.0; K] }
    }

    /// `(f0, eps · f1)`: num-dual's chain rule.
    #[inline(always)]
    fn chain(self, f0: f64, f1: f64) -> Self {
        Self {
            re: f0,
            eps: self.eps.map(|e| e * f1),
        }
    }

    #[inline(always)]
    fn zip(a: [f64; K], b: [f64; K], f: impl Fn(f64, f64) -> f64) -> [f64; K] {
        std::array::from_fn(|i| f(a[i], b[i]))
    }

    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self {
            re: self.re + b.re,
            eps: Self::zip(self.eps, b.eps, |x, y| x + y),
        }
    }

    #[inline(always)]
    fn subtract(self, b: Self) -> Self {
        Self {
            re: self.re - b.re,
            eps: Self::zip(self.eps, b.eps, |x, y| x - y),
        }
    }

    /// `a.eps · b.re + b.eps · a.re`.
    #[inline(always)]
    fn multiply(self, b: Self) -> Self {
        Self {
            re: self.re * b.re,
            eps: Self::zip(self.eps, b.eps, |x, y| x * b.re + y * self.re),
        }
    }

    /// `(a.eps · b.re − b.eps · a.re) · inv · inv` with `inv = 1 / b.re`, value `a.re · inv`.
    #[inline(always)]
    fn divide(self, b: Self) -> Self {
        let inv = b.re.recip();
        Self {
            re: self.re * inv,
            eps: Self::zip(self.eps, b.eps, |x, y| (x * b.re - y * self.re) * inv * inv),
        }
    }

    #[inline(always)]
    fn negate(self) -> Self {
        Self {
            re: -self.re,
            eps: self.eps.map(|e| -e),
        }
    }

    #[inline(always)]
    fn recip(self) -> Self {
        let rec = self.re.recip();
        self.chain(rec, -rec * rec)
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        let rec = self.re.recip();
        let f0 = self.re.sqrt();
        self.chain(f0, f0 * rec * 0.5)
    }

    #[inline(always)]
    fn exp(self) -> Self {
        let f = self.re.exp();
        self.chain(f, f)
    }

    fn powi(self, n: i32) -> Self {
        match n {
            0 => Self::constant(1.0),
            1 => self,
            2 => self.multiply(self),
            _ => {
                let pow3 = self.re.powi(n - 3);
                let f0 = pow3 * self.re * self.re * self.re;
                self.chain(f0, pow3 * self.re * self.re * f64::from(n))
            }
        }
    }

    /// `a + c` for a constant `c`.
    #[inline(always)]
    fn add_constant(self, c: f64) -> Self {
        Self {
            re: self.re + c,
            eps: self.eps,
        }
    }

    /// `a · c` for a constant `c`.
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        Self {
            re: self.re * c,
            eps: self.eps.map(|e| e * c),
        }
    }

    /// `c − a` as num-dual computes it (the constant carries no derivative).
    #[inline(always)]
    fn constant_subtract(c: f64, a: Self) -> Self {
        Self {
            re: c - a.re,
            eps: a.eps.map(|e| -e),
        }
    }

    /// `c / a` as num-dual computes it: `−(a.eps · c) · inv · inv`, value `c · inv`.
    #[inline(always)]
    fn constant_divide(c: f64, a: Self) -> Self {
        let inv = a.re.recip();
        Self {
            re: c * inv,
            eps: a.eps.map(|e| -(e * c) * inv * inv),
        }
    }
}

/// Evaluates `tape` with registers of `K` tangents if `S` is `DualSVec64<K>` and the tape
/// has at most 64 registers; `false` otherwise (the caller then uses the generic path).
#[inline]
pub(super) fn evaluate<S: Scalar, const K: usize>(
    tape: &Tape,
    x: &[S],
    u: &[S],
    out: &mut [S],
) -> bool {
    if std::any::TypeId::of::<S>() != std::any::TypeId::of::<DualSVec64<K>>() {
        return false;
    }
    // Written field by field into the zeroed registers (an absent derivative stays zero):
    // building a whole register first and copying it was measured slower.
    let fill = |r: &mut [Tangent<K>]| {
        let arguments = x[..tape.states].iter().chain(&u[..tape.inputs]);
        for (register, s) in r.iter_mut().zip(arguments) {
            if let Some(d) = (s as &dyn Any).downcast_ref::<DualSVec64<K>>() {
                register.re = d.re;
                if let Some(eps) = &d.eps.0 {
                    register.eps.copy_from_slice(eps.as_slice());
                }
            }
        }
    };
    let store = |r: &[Tangent<K>], out: &mut [S]| {
        for (o, &reg) in out.iter_mut().zip(&tape.results) {
            if let Some(o) = (o as &mut dyn Any).downcast_mut::<DualSVec64<K>>() {
                *o = r[reg as usize].to_dual();
            }
        }
    };
    if tape.registers <= 16 {
        let mut r = [Tangent::ZERO; 16];
        fill(&mut r);
        run::<K, 16>(tape, &mut r);
        store(&r, out);
    } else if tape.registers <= 64 {
        let mut r = [Tangent::ZERO; 64];
        fill(&mut r);
        run::<K, 64>(tape, &mut r);
        store(&r, out);
    } else {
        // More than 64 live values (rare): the generic path.
        return false;
    }
    true
}

/// Runs the tape on `R` registers (`R` a power of two above every register index: masking an
/// index with `R − 1` changes nothing and lets the compiler drop the bounds checks).
fn run<const K: usize, const R: usize>(tape: &Tape, r: &mut [Tangent<K>; R]) {
    let mask = R - 1;
    for &(dst, op) in &tape.code {
        let get = |a: u32| r[a as usize & mask];
        let value = match op {
            Op::State(_) | Op::Input(_) => continue,
            Op::Constant(c) => Tangent::constant(c),
            Op::Add(a, b) => get(a).add(get(b)),
            Op::Subtract(a, b) => get(a).subtract(get(b)),
            Op::Multiply(a, b) => get(a).multiply(get(b)),
            Op::Divide(a, b) => get(a).divide(get(b)),
            Op::Negate(a) => get(a).negate(),
            Op::Recip(a) => get(a).recip(),
            Op::Sqrt(a) => get(a).sqrt(),
            Op::Exp(a) => get(a).exp(),
            Op::AddConstant(a, c) => get(a).add_constant(c),
            Op::SubtractConstant(a, c) => {
                let a = get(a);
                Tangent {
                    re: a.re - c,
                    eps: a.eps,
                }
            }
            Op::ConstantSubtract(c, a) => Tangent::constant_subtract(c, get(a)),
            Op::MultiplyConstant(a, c) => get(a).scale(c),
            Op::DivideConstant(a, c) => {
                let a = get(a);
                Tangent {
                    re: a.re / c,
                    eps: a.eps.map(|e| e / c),
                }
            }
            Op::ConstantDivide(c, a) => Tangent::constant_divide(c, get(a)),
            Op::PowerInteger(a, n) => get(a).powi(n),
            Op::PowerConstant(a, c) => Tangent::from_dual(&get(a).to_dual().powf(c)),
            Op::Unary(f, a) => Tangent::from_dual(&unary(f, get(a).to_dual())),
            Op::Binary(f, a, b) => {
                Tangent::from_dual(&binary(f, get(a).to_dual(), get(b).to_dual()))
            }
            Op::Select(c, a, b) => {
                let condition = get(c);
                if condition.re.is_nan() {
                    condition
                } else if condition.re == 0.0 {
                    get(b)
                } else {
                    get(a)
                }
            }
            Op::RecipAddConstant(a, c) => get(a).add_constant(c).recip(),
            Op::ExpScale(a, c) => get(a).scale(c).exp(),
            Op::ScaledExpScale(a, c, k) => get(a).scale(c).exp().scale(k),
            Op::MultiplyAdd(a, b, c) => get(a).multiply(get(b)).add(get(c)),
            Op::MultiplySubtract(a, b, c) => get(a).multiply(get(b)).subtract(get(c)),
            Op::SubtractMultiply(a, b, c) => get(a).subtract(get(b).multiply(get(c))),
            Op::MultiplyMultiply(a, b, c) => get(a).multiply(get(b)).multiply(get(c)),
            Op::ScaleAdd(a, c, b) => get(a).scale(c).add(get(b)),
            Op::SubtractScale(a, b, c) => get(a).subtract(get(b)).scale(c),
            Op::MultiplyConstantMinus(a, c, b) => {
                get(a).multiply(Tangent::constant_subtract(c, get(b)))
            }
            Op::NegateMultiply(a, b) => get(a).negate().multiply(get(b)),
            Op::AddAdd(a, b, c) => get(a).add(get(b)).add(get(c)),
            Op::AddSubtract(a, b, c) => get(a).add(get(b)).subtract(get(c)),
            Op::SubtractAdd(a, b, c) => get(a).subtract(get(b)).add(get(c)),
            Op::SubtractSubtract(a, b, c) => get(a).subtract(get(b)).subtract(get(c)),
        };
        r[dst as usize & mask] = value;
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::SVector;
    use num_dual::{Derivative, DualSVec64};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use crate::equations::tape::{Op, Tape};
    use crate::equations::{EquationForm, EquationSystem, ParameterDefinition};
    use crate::model::Signal;

    /// One right-hand side using every instruction of the tape.
    fn system() -> EquationSystem {
        let equations = [
            (
                "a",
                "a*b - c/d + 3 - a + 2*b - b/4 + 5/c + (1/d) + d^3 + b^2 + sqrt(c) + exp(-a*0.1)",
            ),
            (
                "b",
                "-b + (u - 2) - (1.5 - a) + a^(-2) + c^2.5 + ln(c) + log10(d) + sin(a) + cos(b)",
            ),
            (
                "c",
                "tan(0.1*a) + asin(0.1*b) + acos(0.1*b) + atan(a) + sinh(0.1*b) + cosh(0.1*a) + tanh(b)",
            ),
            (
                "d",
                "abs(a - b) + min(a, b) + max(c, d) + pow(c, b) + hypot(a, b) + atan2(a, b) + if(a > b, c, d) + if(a <= b, c*u, d)",
            ),
        ];
        EquationSystem {
            name: "every_op".into(),
            form: EquationForm::Continuous,
            seconds_per_time_unit: 1.0,
            states: ["a", "b", "c", "d"]
                .iter()
                .map(|n| Signal::new(n, "", ""))
                .collect(),
            inputs: vec![Signal::new("u", "", "")],
            outputs: None,
            parameters: vec![ParameterDefinition {
                name: "unused".into(),
                value: 1.0,
                uncertainty: None,
            }],
            lets: Vec::new(),
            equations: equations
                .iter()
                .map(|(s, e)| ((*s).to_string(), (*e).to_string()))
                .collect(),
            output_expressions: Vec::new(),
        }
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0) || (a.is_nan() && b.is_nan())
    }

    fn check<const K: usize>(rng: &mut ChaCha8Rng) {
        let model = system().compile().expect("the system compiles");
        let tape = model.dynamics_tape();
        assert!(
            tape.registers <= 64,
            "the fast path serves up to 64 registers"
        );
        for _ in 0..200 {
            let dual = |rng: &mut ChaCha8Rng, low: f64, high: f64| {
                let eps: [f64; K] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                DualSVec64::<K>::new(
                    rng.random_range(low..high),
                    Derivative::some(SVector::from(eps)),
                )
            };
            let x: Vec<DualSVec64<K>> = (0..4).map(|_| dual(rng, 0.5, 3.0)).collect();
            let u = [dual(rng, -1.0, 1.0)];
            let zero = DualSVec64::<K>::from(0.0);
            let (mut fast, mut reference) = (vec![zero; 4], vec![zero; 4]);
            tape.evaluate(&x, &u, &mut fast);
            tape.evaluate_generic(&x, &u, &mut reference);
            for (f, r) in fast.iter().zip(&reference) {
                assert!(same(f.re, r.re), "{} against {}", f.re, r.re);
                let (fe, re) = (
                    f.eps.0.unwrap_or_else(SVector::zeros),
                    r.eps.0.unwrap_or_else(SVector::zeros),
                );
                for (a, b) in fe.iter().zip(re.iter()) {
                    assert!(same(*a, *b), "{a} against {b}");
                }
            }
        }
    }

    /// Right-hand sides, four at a time, together compiling to every fused instruction (no
    /// value shared within a group, so that each inner value has one use).
    const FUSED: [[&str; 4]; 5] = [
        ["1/(a + 2)", "exp(0.3*b)", "2*exp(-0.1*c)", "a*b + c"],
        ["c + d*b", "a*b - c", "c - a*d", "b*c*d"],
        ["3*a + b", "c + d*3", "(a - b)*2.5", "u*(4 - c)"],
        ["-u*d", "a + b + c", "d + (a + c)", "a + d - b"],
        [
            "a - b + c",
            "b - c - d",
            "d*u + a*c",
            "b*d*0.5 - 2*b + (a - d)*0.7",
        ],
    ];

    /// Every fused instruction.
    const FUSED_OPS: [&str; 15] = [
        "RecipAddConstant",
        "ExpScale",
        "ScaledExpScale",
        "MultiplyAdd",
        "MultiplySubtract",
        "SubtractMultiply",
        "MultiplyMultiply",
        "ScaleAdd",
        "SubtractScale",
        "MultiplyConstantMinus",
        "NegateMultiply",
        "AddAdd",
        "AddSubtract",
        "SubtractAdd",
        "SubtractSubtract",
    ];

    fn group(equations: &[&str; 4]) -> EquationSystem {
        EquationSystem {
            name: "fused".into(),
            equations: ["a", "b", "c", "d"]
                .iter()
                .zip(equations)
                .map(|(s, e)| ((*s).to_string(), (*e).to_string()))
                .collect(),
            ..system()
        }
    }

    /// The name of an instruction (its variant).
    fn name(op: &Op) -> String {
        let text = format!("{op:?}");
        text.split('(').next().unwrap_or_default().to_string()
    }

    fn bits<const K: usize>(d: &DualSVec64<K>) -> Vec<u64> {
        let eps = d.eps.0.unwrap_or_else(SVector::zeros);
        std::iter::once(d.re)
            .chain(eps.iter().copied())
            .map(f64::to_bits)
            .collect()
    }

    fn compare_duals<const K: usize>(fused: &Tape, unfused: &Tape, rng: &mut ChaCha8Rng) {
        let dual = |rng: &mut ChaCha8Rng, low: f64, high: f64| {
            let eps: [f64; K] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            DualSVec64::<K>::new(
                rng.random_range(low..high),
                Derivative::some(SVector::from(eps)),
            )
        };
        for _ in 0..50 {
            let x: Vec<DualSVec64<K>> = (0..4).map(|_| dual(rng, 0.5, 3.0)).collect();
            let u = [dual(rng, -1.0, 1.0)];
            let zero = DualSVec64::<K>::from(0.0);
            let mut outs = vec![vec![zero; 4]; 4];
            fused.evaluate(&x, &u, &mut outs[0]);
            unfused.evaluate(&x, &u, &mut outs[1]);
            fused.evaluate_generic(&x, &u, &mut outs[2]);
            unfused.evaluate_generic(&x, &u, &mut outs[3]);
            let all = |o: &[DualSVec64<K>]| o.iter().flat_map(bits).collect::<Vec<_>>();
            assert_eq!(all(&outs[0]), all(&outs[1]), "tangent path, {K}");
            assert_eq!(all(&outs[2]), all(&outs[3]), "num-dual path, {K}");
        }
    }

    #[test]
    fn fused_instructions_give_the_bits_of_the_instructions_they_replace() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut seen = std::collections::BTreeSet::new();
        for equations in &FUSED {
            let model = group(equations).compile().expect("the group compiles");
            let unfused_model = model.unfused();
            let (fused, unfused) = (model.dynamics_tape(), unfused_model.dynamics_tape());
            assert!(fused.code.len() < unfused.code.len(), "{equations:?} fuses");
            for (_, op) in &unfused.code {
                assert!(!FUSED_OPS.contains(&name(op).as_str()), "{op:?} unfused");
            }
            seen.extend(fused.code.iter().map(|(_, op)| name(op)));
            for _ in 0..200 {
                let x: Vec<f64> = (0..4).map(|_| rng.random_range(0.5..3.0)).collect();
                let u = [rng.random_range(-1.0..1.0)];
                let (mut a, mut b) = (vec![0.0; 4], vec![0.0; 4]);
                fused.evaluate(&x, &u, &mut a);
                unfused.evaluate(&x, &u, &mut b);
                let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "{equations:?} at {x:?}, {u:?}");
            }
            compare_duals::<1>(fused, unfused, &mut rng);
            compare_duals::<2>(fused, unfused, &mut rng);
            compare_duals::<4>(fused, unfused, &mut rng);
            compare_duals::<6>(fused, unfused, &mut rng);
            compare_duals::<8>(fused, unfused, &mut rng);
        }
        for op in FUSED_OPS {
            assert!(seen.contains(op), "no group compiles to {op}: {seen:?}");
        }
    }

    #[test]
    fn the_tangent_path_gives_num_duals_bits_for_every_instruction() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        check::<1>(&mut rng);
        check::<2>(&mut rng);
        check::<4>(&mut rng);
        check::<6>(&mut rng);
        check::<8>(&mut rng);
    }
}
