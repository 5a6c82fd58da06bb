//! Damped BFGS updates of the SQP Hessian (Powell's damping keeps it positive definite).

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

/// A dense symmetric `n×n` Hessian approximation, row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bfgs {
    n: usize,
    pub(crate) matrix: Vec<f64>,
    bs: Vec<f64>,
    r: Vec<f64>,
}

impl Bfgs {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            matrix: vec![0.0; n * n],
            bs: vec![0.0; n],
            r: vec![0.0; n],
        }
    }

    /// Starts from the leading `n×n` block of `h` (row stride `stride`).
    pub fn start(&mut self, h: &[f64], stride: usize) {
        for i in 0..self.n {
            self.matrix[i * self.n..(i + 1) * self.n]
                .copy_from_slice(&h[i * stride..i * stride + self.n]);
        }
    }

    /// The update with the step `s` and the gradient change `y`:
    /// `r = θy + (1−θ)Bs` with `θ = 1` when `sᵀy ≥ 0.2·sᵀBs`, else `0.8·sᵀBs/(sᵀBs − sᵀy)`;
    /// `B ← B − Bs·sᵀB/(sᵀBs) + r·rᵀ/(sᵀr)`. Skipped when the step is zero.
    pub fn update(&mut self, s: &[f64], y: &[f64]) {
        let n = self.n;
        for i in 0..n {
            self.bs[i] = (0..n).map(|j| self.matrix[i * n + j] * s[j]).sum();
        }
        let sbs: f64 = (0..n).map(|i| s[i] * self.bs[i]).sum();
        let sy: f64 = (0..n).map(|i| s[i] * y[i]).sum();
        if !(sbs.is_finite() && sbs > 0.0 && sy.is_finite()) {
            return;
        }
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        for i in 0..n {
            self.r[i] = theta * y[i] + (1.0 - theta) * self.bs[i];
        }
        let sr: f64 = (0..n).map(|i| s[i] * self.r[i]).sum();
        if !(sr.is_finite() && sr > 0.0) {
            return;
        }
        for i in 0..n {
            for j in 0..n {
                self.matrix[i * n + j] +=
                    -self.bs[i] * self.bs[j] / sbs + self.r[i] * self.r[j] / sr;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_secant_condition_holds_and_the_matrix_stays_positive_definite() {
        let mut b = Bfgs::new(2);
        b.start(&[2.0, 0.0, 0.0, 1.0], 2);
        // A convex quadratic with Hessian [[4, 1], [1, 3]]: y = H·s.
        let s = [0.3, -0.2];
        let y = [4.0 * 0.3 - 0.2, 0.3 - 3.0 * 0.2];
        b.update(&s, &y);
        let bs = [
            b.matrix[0] * s[0] + b.matrix[1] * s[1],
            b.matrix[2] * s[0] + b.matrix[3] * s[1],
        ];
        assert!((bs[0] - y[0]).abs() < 1e-12 && (bs[1] - y[1]).abs() < 1e-12);
        // A negative curvature pair is damped, not taken: B stays positive definite.
        b.update(&[1.0, 0.0], &[-1.0, 0.0]);
        let det = b.matrix[0] * b.matrix[3] - b.matrix[1] * b.matrix[2];
        assert!(b.matrix[0] > 0.0 && det > 0.0, "{:?}", b.matrix);
    }
}
