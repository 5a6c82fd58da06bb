//! The scalar type model equations are written in.
//!
//! Model equations are written once, generic over [`Scalar`], and evaluated with `f64` for
//! simulation and with forward-mode dual numbers (`num_dual::Dual64`) for exact Jacobians.

use num_dual::DualNum;

/// A real scalar or a forward-mode dual number over `f64`.
///
/// Every operation a model needs (`+ - * /` with itself and with `f64` on the right, `sqrt`,
/// `exp`, `ln`, `powi`, `powf`, `abs`, `sin`, `cos`, comparisons of the real part) is available
/// through [`DualNum`]; [`max`](Self::max) and [`min`](Self::min) are added here. For a
/// constant on the left write [`Real`]: `Real(2.0) * x`, `Real(1.0) - x` (Rust cannot imply
/// `f64: Mul<S>` from `S: Scalar`, so `2.0 * x` does not compile in generic code).
///
/// ```
/// use strata::model::{Real, Scalar};
///
/// fn outflow<S: Scalar>(level: S) -> S {
///     Real(0.5) * level.max(S::from(0.0)).sqrt()
/// }
/// fn shape<S: Scalar>(x: S) -> S {
///     x.abs().powi(2) + x.min(S::from(1.0)).powf(0.5)
/// }
/// assert!((outflow(4.0f64) - 1.0).abs() < 1e-15);
/// assert!(outflow(-1.0f64).abs() < 1e-15);
/// assert!((shape(0.25f64) - 0.5625).abs() < 1e-15);
/// ```
pub trait Scalar: DualNum<Primitive = f64> + Copy + 'static {
    /// The real part (the value itself for `f64`).
    fn value(&self) -> f64 {
        self.re()
    }

    /// The larger of `self` and `other` by value (with its derivative); NaN if either is NaN.
    fn max(self, other: Self) -> Self {
        pick(self, other, false)
    }

    /// The smaller of `self` and `other` by value (with its derivative); NaN if either is NaN.
    fn min(self, other: Self) -> Self {
        pick(self, other, true)
    }
}

fn pick<S: Scalar>(a: S, b: S, smaller: bool) -> S {
    let (x, y) = (a.value(), b.value());
    if x.is_nan() || y.is_nan() {
        return a + b;
    }
    if (x <= y) == smaller { a } else { b }
}

impl<T: DualNum<Primitive = f64> + Copy + 'static> Scalar for T {}

/// An `f64` constant for the left of an operator in generic model code: `Real(2.0) * x`,
/// `Real(1.0) - x`, `Real(1.0) / x`, `Real(3.0) + x` for any `x: S` with `S: Scalar`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Real(pub f64);

macro_rules! real_operator {
    ($trait:ident, $method:ident) => {
        impl<S: Scalar> std::ops::$trait<S> for Real {
            type Output = S;
            #[inline]
            fn $method(self, rhs: S) -> S {
                std::ops::$trait::$method(S::from(self.0), rhs)
            }
        }
    };
}

real_operator!(Add, add);
real_operator!(Sub, sub);
real_operator!(Mul, mul);
real_operator!(Div, div);

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    #[test]
    fn real_on_the_left_and_max_min_carry_derivatives() {
        let x = Dual64::new(2.0, 1.0);
        let y = Real(3.0) - x * x;
        assert!((y.re - (-1.0)).abs() < 1e-15 && (y.eps - (-4.0)).abs() < 1e-15);
        let q = Real(1.0) / x;
        assert!((q.eps + 0.25).abs() < 1e-15);
        let z = Real(1.0) + (Real(2.0) * x + x);
        assert!((z.eps - 3.0).abs() < 1e-15 && (z.re - 7.0).abs() < 1e-15);
        let m = x.max(Dual64::from(1.0));
        assert!((m.eps - 1.0).abs() < 1e-15);
        let m = x.min(Dual64::from(1.0));
        assert!(m.eps.abs() < 1e-15 && (m.re - 1.0).abs() < 1e-15);
        assert!(Scalar::max(f64::NAN, 1.0).is_nan());
    }
}
