//! Base response and the matrix `G` of `Y = Ȳ + G·U` (SPEC B.3).
//!
//! Layout: the base plan holds `u_base(t+k|t)`, `k = 0..N2−1`, `m` values per sample; the base
//! outputs hold `y_base(t+k|t)`, `k = 1..N2` (disturbance not included); `G` is row-major with
//! row `(k − N1)·p + i` for output `i` at `t+k`, `k = N1..N2`, and column `j·m + l` for the
//! move `δu_l(t+j|t)`, `j = 0..Nu−1`. Columns `j < Nu−1` are impulse responses (the move acts
//! at `t+j` only), the last column block is a step response (held from `t+Nu−1` on).

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::settings::SensitivityMethod;
use crate::error::ControlError;
use crate::model::DiscreteModel;
use crate::problem::TrackingCost;

/// Problem dimensions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Dims {
    pub n: usize,
    pub m: usize,
    pub p: usize,
    pub n1: usize,
    pub n2: usize,
    pub nu: usize,
}

impl Dims {
    pub fn new(model: &dyn DiscreteModel, cost: &TrackingCost) -> Self {
        let info = model.info();
        Self {
            n: info.state_dim(),
            m: info.input_dim(),
            p: info.output_dim(),
            n1: cost.first_sample,
            n2: cost.prediction_horizon,
            nu: cost.control_horizon,
        }
    }
    /// Rows of `G`.
    pub fn rows(&self) -> usize {
        (self.n2 + 1 - self.n1) * self.p
    }
    /// Columns of `G`.
    pub fn cols(&self) -> usize {
        self.nu * self.m
    }
    /// Which move block acts at `t+k`.
    pub fn block(&self, k: usize) -> usize {
        k.min(self.nu - 1)
    }
}

/// Scratch matrices of the sensitivity computations.
#[derive(Debug, Clone)]
pub(crate) struct SensitivityBuffers {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    /// `S_k = ∂x(t+k)/∂U` (n × cols, row-major).
    s: Vec<f64>,
    s_next: Vec<f64>,
    /// `E_k = ∂u(t+k)/∂U` (m × cols, row-major).
    e: Vec<f64>,
    u: Vec<f64>,
    x: Vec<f64>,
    x_next: Vec<f64>,
    y: Vec<f64>,
}

impl SensitivityBuffers {
    pub fn new(d: Dims) -> Self {
        Self {
            a: DMatrix::zeros(d.n, d.n),
            b: DMatrix::zeros(d.n, d.m),
            c: DMatrix::zeros(d.p, d.n),
            s: vec![0.0; d.n * d.cols()],
            s_next: vec![0.0; d.n * d.cols()],
            e: vec![0.0; d.m * d.cols()],
            u: vec![0.0; d.n2 * d.m],
            x: vec![0.0; d.n],
            x_next: vec![0.0; d.n],
            y: vec![0.0; d.p],
        }
    }
}

/// Simulates the model from `x0` with the base plan; false when a value is not finite.
pub(crate) fn base_response(
    model: &dyn DiscreteModel,
    d: Dims,
    x0: &[f64],
    plan: &[f64],
    states: &mut [f64],
    outputs: &mut [f64],
) -> bool {
    let n = d.n;
    states[..n].copy_from_slice(x0);
    for k in 0..d.n2 {
        let (done, rest) = states.split_at_mut((k + 1) * n);
        model.step(
            &done[k * n..],
            &plan[k * d.m..(k + 1) * d.m],
            &mut rest[..n],
        );
        model.output(&rest[..n], &mut outputs[k * d.p..(k + 1) * d.p]);
    }
    states.iter().chain(outputs.iter()).all(|v| v.is_finite())
}

/// Rows of `G` for sample `t + sample`: `C·S` (C is p×n, S is n×cols row-major).
fn output_rows(d: Dims, sample: usize, c: &DMatrix<f64>, s: &[f64], g: &mut [f64]) {
    let (n, p, cols) = (d.n, d.p, d.cols());
    let row0 = (sample - d.n1) * p;
    for i in 0..p {
        for col in 0..cols {
            let mut v = 0.0;
            for q in 0..n {
                v += c[(i, q)] * s[q * cols + col];
            }
            g[(row0 + i) * cols + col] = v;
        }
    }
}

/// `G` from the linearised model: `S_{k+1} = A_k·S_k + B_k·E_k`, rows `C_{k+1}·S_{k+1}`, with
/// `A_k, B_k, C_k` taken once at `(x(t), u_base(t))` (LTI) or along the base trajectory (LTV).
/// The LTV recursion is propagated through the model's integrator with
/// [`DiscreteModel::step_tangents`] (all columns at once, exact), so `A_k`, `B_k` are never
/// formed. False when a value is not finite.
pub(crate) fn linearised_matrix(
    model: &dyn DiscreteModel,
    d: Dims,
    varying: bool,
    states: &[f64],
    plan: &[f64],
    buffers: &mut SensitivityBuffers,
    g: &mut [f64],
) -> bool {
    let (n, m) = (d.n, d.m);
    let cols = d.cols();
    let SensitivityBuffers {
        a,
        b,
        c,
        s,
        s_next,
        e,
        x_next,
        ..
    } = buffers;
    s.iter_mut().for_each(|v| *v = 0.0);
    if !varying {
        model.jacobians(&states[..n], &plan[..m], a, b);
        model.output_jacobian(&states[..n], c);
    }
    for k in 0..d.n2 {
        let block = d.block(k);
        if varying {
            e.iter_mut().for_each(|v| *v = 0.0);
            for l in 0..m {
                e[l * cols + block * m + l] = 1.0;
            }
            model.step_tangents(
                &states[k * n..(k + 1) * n],
                &plan[k * m..(k + 1) * m],
                s,
                e,
                cols,
                x_next,
                s_next,
            );
        } else {
            for i in 0..n {
                for col in 0..cols {
                    let mut v = 0.0;
                    for q in 0..n {
                        v += a[(i, q)] * s[q * cols + col];
                    }
                    s_next[i * cols + col] = v;
                }
            }
            for i in 0..n {
                for l in 0..m {
                    s_next[i * cols + block * m + l] += b[(i, l)];
                }
            }
        }
        std::mem::swap(s, s_next);
        let sample = k + 1;
        if sample >= d.n1 {
            if varying {
                model.output_jacobian(&states[sample * n..(sample + 1) * n], c);
            }
            output_rows(d, sample, c, s, g);
        }
    }
    g.iter().all(|v| v.is_finite())
}

/// `G` of the LTV model with `S_{k+1}·e_c = (F(x_k + h·S_k·e_c, u_k + h·E_k·e_c) − x_{k+1})/h`
/// (forward differences along the base trajectory, `h` the perturbation of the column's
/// input) and rows `C_{k+1}·S_{k+1}`. False when a value is not finite.
#[allow(clippy::too_many_arguments)]
pub(crate) fn directional_matrix(
    model: &dyn DiscreteModel,
    d: Dims,
    states: &[f64],
    plan: &[f64],
    steps: &[f64],
    buffers: &mut SensitivityBuffers,
    g: &mut [f64],
) -> bool {
    let (n, m) = (d.n, d.m);
    let cols = d.cols();
    let SensitivityBuffers {
        c,
        s,
        s_next,
        u,
        x,
        x_next,
        ..
    } = buffers;
    s.iter_mut().for_each(|v| *v = 0.0);
    for k in 0..d.n2 {
        let block = d.block(k);
        let xk = &states[k * n..(k + 1) * n];
        let x_base_next = &states[(k + 1) * n..(k + 2) * n];
        for col in 0..cols {
            let l = col % m;
            let h = steps[l];
            for i in 0..n {
                x[i] = xk[i] + h * s[i * cols + col];
            }
            u[..m].copy_from_slice(&plan[k * m..(k + 1) * m]);
            if col / m == block {
                u[l] += h;
            }
            model.step(x, &u[..m], x_next);
            for i in 0..n {
                s_next[i * cols + col] = (x_next[i] - x_base_next[i]) / h;
            }
        }
        std::mem::swap(s, s_next);
        let sample = k + 1;
        if sample >= d.n1 {
            model.output_jacobian(x_base_next, c);
            output_rows(d, sample, c, s, g);
        }
    }
    g.iter().all(|v| v.is_finite())
}

/// `G` by perturbing the nonlinear model: one simulation per column with the move
/// `δu_l(t+j) = h_l` (forward differences, `h_l = steps[l]`). False when a value is not finite.
#[allow(clippy::too_many_arguments)]
pub(crate) fn perturbation_matrix(
    model: &dyn DiscreteModel,
    d: Dims,
    x0: &[f64],
    plan: &[f64],
    base_outputs: &[f64],
    steps: &[f64],
    buffers: &mut SensitivityBuffers,
    g: &mut [f64],
) -> bool {
    let (m, p) = (d.m, d.p);
    let cols = d.cols();
    for j in 0..d.nu {
        for l in 0..m {
            let col = j * m + l;
            let h = steps[l];
            buffers.u.copy_from_slice(plan);
            for k in 0..d.n2 {
                if d.block(k) == j {
                    buffers.u[k * m + l] += h;
                }
            }
            buffers.x.copy_from_slice(x0);
            for k in 0..d.n2 {
                model.step(
                    &buffers.x,
                    &buffers.u[k * m..(k + 1) * m],
                    &mut buffers.x_next,
                );
                std::mem::swap(&mut buffers.x, &mut buffers.x_next);
                let sample = k + 1;
                if sample >= d.n1 {
                    model.output(&buffers.x, &mut buffers.y);
                    let row0 = (sample - d.n1) * p;
                    for i in 0..p {
                        g[(row0 + i) * cols + col] = (buffers.y[i] - base_outputs[k * p + i]) / h;
                    }
                }
            }
        }
    }
    g.iter().all(|v| v.is_finite())
}

/// The matrix `G` of `Y = Ȳ + G·U` (rows: output `i` at `t+k`, `k = N1..N2`; columns: move
/// `δu_l(t+j)`, `j = 0..Nu−1`, in input units) for the model at `state` with the base input
/// `base_input` held over the horizon. With `N1 = 1`, `Nu = 1` its columns are the unit-step
/// response coefficients `g_1..g_N2` of the linearised (or perturbed) model.
pub fn prediction_matrix(
    model: &dyn DiscreteModel,
    state: &[f64],
    base_input: &[f64],
    cost: &TrackingCost,
    method: SensitivityMethod,
    perturbation_step: f64,
) -> Result<DMatrix<f64>, ControlError> {
    let info = model.info();
    cost.validate(info)?;
    let d = Dims::new(model, cost);
    for (what, found, expected) in [
        ("state", state.len(), d.n),
        ("base_input", base_input.len(), d.m),
    ] {
        if found != expected {
            return Err(ControlError::DimensionMismatch {
                what: what.into(),
                expected,
                found,
            });
        }
    }
    let plan: Vec<f64> = (0..d.n2).flat_map(|_| base_input.iter().copied()).collect();
    let mut states = vec![0.0; (d.n2 + 1) * d.n];
    let mut outputs = vec![0.0; d.n2 * d.p];
    let mut buffers = SensitivityBuffers::new(d);
    let mut g = vec![0.0; d.rows() * d.cols()];
    let non_finite = || ControlError::InvalidSetting {
        field: "state".into(),
        value: format!("{state:?}"),
        accepted: "a state from which the model stays finite over the horizon".into(),
    };
    if !base_response(model, d, state, &plan, &mut states, &mut outputs) {
        return Err(non_finite());
    }
    let ok = match method {
        SensitivityMethod::Lti => {
            linearised_matrix(model, d, false, &states, &plan, &mut buffers, &mut g)
        }
        SensitivityMethod::Ltv => {
            linearised_matrix(model, d, true, &states, &plan, &mut buffers, &mut g)
        }
        SensitivityMethod::Perturbation | SensitivityMethod::LtvDirectional => {
            let steps: Vec<f64> = base_input
                .iter()
                .map(|u| perturbation_step * u.abs().max(1.0))
                .collect();
            if method == SensitivityMethod::Perturbation {
                perturbation_matrix(
                    model,
                    d,
                    state,
                    &plan,
                    &outputs,
                    &steps,
                    &mut buffers,
                    &mut g,
                )
            } else {
                directional_matrix(model, d, &states, &plan, &steps, &mut buffers, &mut g)
            }
        }
    };
    if !ok {
        return Err(non_finite());
    }
    Ok(DMatrix::from_row_slice(d.rows(), d.cols(), &g))
}
