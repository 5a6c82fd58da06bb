//! Jacobians: exact forward-mode (dual numbers, one pass per direction) and central finite
//! differences (the fallback and the test oracle).

use nalgebra::DMatrix;
use num_dual::Dual64;

use super::{ContinuousDynamics, DiscreteModel};

/// Relative step of the central finite differences, about the cube root of machine epsilon,
/// which balances truncation (O(h²)) against rounding (O(ε/h)).
const FD_RELATIVE_STEP: f64 = 6.0e-6;

/// Most inputs and outputs of [`dual_jacobian`] held in stack buffers.
const DUAL_STACK: usize = 16;

fn fd_step(v: f64) -> f64 {
    FD_RELATIVE_STEP * v.abs().max(1.0)
}

/// Exact Jacobian of `f: R^nin → R^nout` at `point` by forward-mode dual numbers.
/// `f` is evaluated once per input direction.
pub(crate) fn dual_jacobian<F>(point: &[f64], nout: usize, jac: &mut DMatrix<f64>, mut f: F)
where
    F: FnMut(&[Dual64], &mut [Dual64]),
{
    let nin = point.len();
    // Stack buffers for the usual small models (no allocation in a control step).
    let zero = Dual64::from(0.0);
    let mut stack = [zero; 2 * DUAL_STACK];
    let mut heap = Vec::new();
    let buffer: &mut [Dual64] = if nin <= DUAL_STACK && nout <= DUAL_STACK {
        &mut stack
    } else {
        heap.resize(nin + nout, zero);
        &mut heap
    };
    let (input, rest) = buffer.split_at_mut(nin);
    let out = &mut rest[..nout];
    for (d, &v) in input.iter_mut().zip(point) {
        *d = Dual64::from(v);
    }
    for j in 0..nin {
        input[j].eps = 1.0;
        f(input, out);
        for (i, o) in out.iter().enumerate() {
            jac[(i, j)] = o.eps;
        }
        input[j].eps = 0.0;
    }
}

/// Central finite-difference `A = ∂F/∂x`, `B = ∂F/∂u` of a discrete model, with steps relative
/// to `max(|v|, 1)`.
pub fn finite_difference_jacobians<M: DiscreteModel + ?Sized>(
    model: &M,
    x: &[f64],
    u: &[f64],
    a: &mut DMatrix<f64>,
    b: &mut DMatrix<f64>,
) {
    let x_scale = vec![1.0; x.len()];
    let u_scale = vec![1.0; u.len()];
    finite_difference_jacobians_scaled(model, x, u, &x_scale, &u_scale, a, b);
}

/// Central finite differences with steps relative to `max(|v|, scale)`, where `scale` is the
/// typical magnitude of each state and input. Near zero a variable whose typical magnitude is
/// large (the CSTR's jacket heat flow, thousands of kJ/h) needs a step of its own scale, or the
/// difference quotient is dominated by rounding.
pub fn finite_difference_jacobians_scaled<M: DiscreteModel + ?Sized>(
    model: &M,
    x: &[f64],
    u: &[f64],
    x_scale: &[f64],
    u_scale: &[f64],
    a: &mut DMatrix<f64>,
    b: &mut DMatrix<f64>,
) {
    let n = x.len();
    let mut xp = x.to_vec();
    let mut up = u.to_vec();
    let mut fp = vec![0.0; n];
    let mut fm = vec![0.0; n];
    for j in 0..n {
        let h = FD_RELATIVE_STEP * x[j].abs().max(x_scale[j]);
        xp[j] = x[j] + h;
        model.step(&xp, u, &mut fp);
        xp[j] = x[j] - h;
        model.step(&xp, u, &mut fm);
        xp[j] = x[j];
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    for j in 0..u.len() {
        let h = FD_RELATIVE_STEP * u[j].abs().max(u_scale[j]);
        up[j] = u[j] + h;
        model.step(x, &up, &mut fp);
        up[j] = u[j] - h;
        model.step(x, &up, &mut fm);
        up[j] = u[j];
        for i in 0..n {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
}

/// Central finite-difference `C = ∂g/∂x` of a discrete model's output map.
pub fn finite_difference_output_jacobian<M: DiscreteModel + ?Sized>(
    model: &M,
    x: &[f64],
    c: &mut DMatrix<f64>,
) {
    let p = model.info().output_dim();
    let mut xp = x.to_vec();
    let mut yp = vec![0.0; p];
    let mut ym = vec![0.0; p];
    for j in 0..x.len() {
        let h = fd_step(x[j]);
        xp[j] = x[j] + h;
        model.output(&xp, &mut yp);
        xp[j] = x[j] - h;
        model.output(&xp, &mut ym);
        xp[j] = x[j];
        for i in 0..p {
            c[(i, j)] = (yp[i] - ym[i]) / (2.0 * h);
        }
    }
}

/// Exact continuous-time Jacobians `∂f/∂x` (n×n) and `∂f/∂u` (n×m) of `ẋ = f(x, u)`,
/// in the model's own time unit.
pub fn continuous_jacobians<M: ContinuousDynamics>(
    model: &M,
    x: &[f64],
    u: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = x.len();
    let m = u.len();
    let mut point = x.to_vec();
    point.extend_from_slice(u);
    let mut jac = DMatrix::zeros(n, n + m);
    dual_jacobian(&point, n, &mut jac, |z, out| {
        model.rhs(&z[..n], &z[n..], out)
    });
    let a = jac.columns(0, n).into_owned();
    let b = jac.columns(n, m).into_owned();
    (a, b)
}
