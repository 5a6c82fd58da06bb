//! The scalar type model equations are written in.
//!
//! Model equations are written once, generic over [`Scalar`], and evaluated with `f64` for
//! simulation and with forward-mode dual numbers (`num_dual::Dual64`) for exact Jacobians.

use num_dual::DualNum;

/// A real scalar or a forward-mode dual number over `f64`.
///
/// Every operation a model needs (`+ - * /` with itself and with `f64`, `sqrt`, `exp`, `powi`,
/// `sin`, `cos`, comparisons of the real part) is available through [`DualNum`].
pub trait Scalar: DualNum<Primitive = f64> + Copy {
    /// The real part (the value itself for `f64`).
    fn value(&self) -> f64 {
        self.re()
    }
}

impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}
