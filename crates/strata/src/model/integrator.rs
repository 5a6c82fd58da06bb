//! Fixed-step explicit integrators, generic over the scalar type so that the discrete map they
//! define can be differentiated exactly.

use super::{ContinuousDynamics, Scalar};

/// Fixed-step explicit integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta.
    #[default]
    Rk4,
    /// Explicit (forward) Euler, first order; for comparisons only.
    Euler,
}

impl Integrator {
    /// Parses `"rk4"` or `"euler"`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "rk4" => Some(Self::Rk4),
            "euler" => Some(Self::Euler),
            _ => None,
        }
    }

    /// The name a scenario file uses (`rk4`, `euler`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Rk4 => "rk4",
            Self::Euler => "euler",
        }
    }

    /// Advances `x` in place over `substeps` steps of length `h` (model time units) with the
    /// input held. `work` must hold at least `5 * x.len()` scalars.
    pub(crate) fn integrate<M: ContinuousDynamics, S: Scalar>(
        self,
        model: &M,
        x: &mut [S],
        u: &[S],
        h: f64,
        substeps: usize,
        work: &mut [S],
    ) {
        let n = x.len();
        let (k1, rest) = work.split_at_mut(n);
        let (k2, rest) = rest.split_at_mut(n);
        let (k3, rest) = rest.split_at_mut(n);
        let (k4, rest) = rest.split_at_mut(n);
        let tmp = &mut rest[..n];
        for _ in 0..substeps {
            match self {
                Self::Euler => {
                    model.rhs(x, u, k1);
                    for i in 0..n {
                        x[i] += k1[i] * h;
                    }
                }
                Self::Rk4 => {
                    model.rhs(x, u, k1);
                    for i in 0..n {
                        tmp[i] = x[i] + k1[i] * (0.5 * h);
                    }
                    model.rhs(tmp, u, k2);
                    for i in 0..n {
                        tmp[i] = x[i] + k2[i] * (0.5 * h);
                    }
                    model.rhs(tmp, u, k3);
                    for i in 0..n {
                        tmp[i] = x[i] + k3[i] * h;
                    }
                    model.rhs(tmp, u, k4);
                    for i in 0..n {
                        x[i] += (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0);
                    }
                }
            }
        }
    }
}
