//! Steady states of a continuous model by Newton's method with the exact Jacobian.

use super::reduce::max_abs;
use crate::model::{ContinuousDynamics, continuous_jacobians};

/// Settings of the Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Stop when every component of `|f(x, u)|` is below this (model units per time unit).
    pub residual_tolerance: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            residual_tolerance: 1e-12,
        }
    }
}

/// Result of a steady-state search.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// The state found.
    pub state: Vec<f64>,
    /// `max_i |f_i(x, u)|` at that state (NaN if any component is NaN).
    pub residual: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Whether the residual tolerance was met at a finite state.
    pub converged: bool,
}

/// Solves `f(x, u) = 0` for `x` from `initial`, with `u` fixed.
pub fn steady_state<M: ContinuousDynamics>(
    model: &M,
    input: &[f64],
    initial: &[f64],
    settings: NewtonSettings,
) -> SteadyState {
    let n = initial.len();
    let mut x = initial.to_vec();
    let mut f = vec![0.0; n];
    let residual = |x: &[f64], f: &mut [f64]| {
        model.rhs(x, input, f);
        max_abs(f.iter().copied())
    };
    let mut r = residual(&x, &mut f);
    let mut iterations = 0;
    while iterations < settings.max_iterations
        && r.partial_cmp(&settings.residual_tolerance) != Some(std::cmp::Ordering::Less)
    {
        let (a, _) = continuous_jacobians(model, &x, input);
        let rhs = nalgebra::DVector::from_column_slice(&f);
        let Some(dx) = a.lu().solve(&rhs) else {
            break;
        };
        for i in 0..n {
            x[i] -= dx[i];
        }
        iterations += 1;
        r = residual(&x, &mut f);
        if !r.is_finite() || !x.iter().all(|v| v.is_finite()) {
            break;
        }
    }
    let converged = r < settings.residual_tolerance && x.iter().all(|v| v.is_finite());
    SteadyState {
        state: x,
        residual: r,
        iterations,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plants::Cstr;

    const U: [f64; 2] = [14.19, -1113.5];

    #[test]
    fn a_nan_start_does_not_converge() {
        let ss = steady_state(
            &Cstr::default(),
            &U,
            &[f64::NAN, 1.09, 114.2, 112.9],
            NewtonSettings::default(),
        );
        assert!(!ss.converged, "{ss:?}");
        assert!(ss.residual.is_nan(), "{ss:?}");
    }

    #[test]
    fn the_rounded_operating_point_converges() {
        let ss = steady_state(
            &Cstr::default(),
            &U,
            &[2.14, 1.09, 114.2, 112.9],
            NewtonSettings::default(),
        );
        assert!(ss.converged && ss.residual < 1e-12, "{ss:?}");
        assert!((ss.state[1] - 1.0903043613295518).abs() < 1e-12);
    }
}
