//! The exact gradient of the tracking objective with respect to the decisions of a
//! [`MovePlan`] in level form, by a discrete adjoint (one backward sweep over the horizon
//! through the model's exact step Jacobians) or by forward sensitivities (`Gᵀ·∂J/∂Y`), SPEC B.2.
//!
//! With `u_l(t+k) = u_base,l(t+k) + Σ_q w_lq(k)·δ_lq`, `x(k+1) = F(x(k), u(k))`,
//! `y(k) = g(x(k))` and the objective `J` of [`Tracking::cost`], the adjoint recursion is
//! `λ_N2 = C_N2ᵀ·e_N2`, `λ_k = A_kᵀ·λ_{k+1} + C_kᵀ·e_k`, `∂J/∂u(k) = B_kᵀ·λ_{k+1} + (direct
//! move and input terms)`, with `e_k = ∂J/∂y(k)`; then `∂J/∂δ_lq = Σ_k w_lq(k)·∂J/∂u_l(k)`.

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use super::{
    MovePlan, PredictionDims, SensitivityBuffers, SensitivityMethod, StepJacobians,
    output_sensitivities,
};
use crate::model::DiscreteModel;
use crate::problem::Tracking;

/// How the gradient is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum GradientMethod {
    /// Discrete adjoint: the step Jacobians along the base trajectory, one backward sweep.
    #[default]
    Adjoint,
    /// Forward sensitivities: `G` of [`output_sensitivities`] (exact LTV), then `Gᵀ·∂J/∂Y`.
    Forward,
}

impl GradientMethod {
    /// `adjoint` or `forward`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Adjoint => "adjoint",
            Self::Forward => "forward",
        }
    }

    /// Parses [`as_str`](Self::as_str) names.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Adjoint, Self::Forward]
            .into_iter()
            .find(|m| m.as_str() == name)
    }
}

/// What the gradient is taken of: the objective, the references, the estimator's output
/// offset and `u(t−1)`.
#[derive(Debug, Clone, Copy)]
pub struct TrackingTerms<'a> {
    /// The objective.
    pub tracking: &'a Tracking,
    /// `w_i` per output (NaN: none), held over the horizon.
    pub reference: &'a [f64],
    /// The estimator's output offset, added to every predicted output.
    pub offset: &'a [f64],
    /// `u(t−1)`.
    pub previous: &'a [f64],
}

/// Buffers of the gradient, allocated once per problem size.
#[derive(Debug, Clone)]
pub struct GradientBuffers {
    /// `∂J/∂y(k)`, `k = 1..N2`.
    dy: Vec<f64>,
    /// `∂J/∂u(k)`, `k = 0..N2−1`.
    du: Vec<f64>,
    lambda: Vec<f64>,
    lambda_next: Vec<f64>,
    jacobians: StepJacobians,
    g: Vec<f64>,
    sensitivities: SensitivityBuffers,
}

impl GradientBuffers {
    /// Buffers for these dimensions.
    pub fn new(d: PredictionDims) -> Self {
        Self {
            dy: vec![0.0; d.n2 * d.p],
            du: vec![0.0; d.n2 * d.m],
            lambda: vec![0.0; d.n],
            lambda_next: vec![0.0; d.n],
            jacobians: StepJacobians::new(d),
            g: vec![0.0; d.rows() * d.cols()],
            sensitivities: SensitivityBuffers::new(d),
        }
    }
}

/// `∂J/∂y(k)` and the direct input part of `∂J/∂u(k)` (moves and input weights).
fn direct_terms(
    d: PredictionDims,
    terms: &TrackingTerms<'_>,
    base: &[f64],
    outputs: &[f64],
    dy: &mut [f64],
    du: &mut [f64],
) {
    let (m, p) = (d.m, d.p);
    let t = terms.tracking;
    dy.fill(0.0);
    for k in d.n1..=d.n2 {
        for i in 0..p {
            let w = terms.reference[i];
            if !w.is_finite() {
                continue;
            }
            let mut gamma = t.output_weight(i);
            if k == d.n2 {
                gamma += t.terminal_weight(i);
            }
            let at = (k - 1) * p + i;
            dy[at] = -2.0 * gamma * (w - (outputs[at] + terms.offset[i]));
        }
    }
    du.fill(0.0);
    for l in 0..m {
        let lambda = t.move_weight(l);
        let rho = t.input_weight(l);
        for k in 0..d.n2 {
            let u = base[k * m + l];
            if lambda > 0.0 {
                let before = if k == 0 {
                    terms.previous[l]
                } else {
                    base[(k - 1) * m + l]
                };
                du[k * m + l] += 2.0 * lambda * (u - before);
                if k + 1 < d.n2 {
                    du[k * m + l] -= 2.0 * lambda * (base[(k + 1) * m + l] - u);
                }
            }
            if rho > 0.0 {
                du[k * m + l] += 2.0 * rho * (u - t.input_reference[l]);
            }
        }
    }
}

/// The gradient `∂J/∂δ` (layout `q·m + l`, input units) at the base plan `base` with the
/// base states and outputs of [`rollout`](super::rollout) from `x0 = states[..n]`. Returns
/// whether it is finite.
#[allow(clippy::too_many_arguments)]
pub fn tracking_gradient<M: DiscreteModel + ?Sized>(
    model: &M,
    plan: &MovePlan,
    method: GradientMethod,
    terms: &TrackingTerms<'_>,
    states: &[f64],
    base: &[f64],
    outputs: &[f64],
    buffers: &mut GradientBuffers,
    gradient: &mut [f64],
) -> bool {
    let d = PredictionDims::new(model, plan);
    let GradientBuffers {
        dy,
        du,
        lambda,
        lambda_next,
        jacobians,
        g,
        sensitivities,
    } = buffers;
    direct_terms(d, terms, base, outputs, dy, du);
    match method {
        GradientMethod::Adjoint => {
            jacobians.compute(model, states, base)
                && adjoint_gradient(d, plan, jacobians, dy, du, lambda, lambda_next, gradient)
        }
        GradientMethod::Forward => {
            output_sensitivities(
                model,
                plan,
                SensitivityMethod::Ltv,
                states,
                base,
                outputs,
                &[],
                sensitivities,
                g,
            ) && assemble(d, plan, dy, du, Some(&g[..]), gradient)
        }
    }
}

/// The adjoint gradient from step Jacobians already taken along this base trajectory (by
/// [`StepJacobians::compute`]; an SQP has them for its `G`): the same value as
/// [`tracking_gradient`] with [`GradientMethod::Adjoint`], bit for bit, with no model
/// evaluation. Returns whether it is finite.
pub fn tracking_gradient_from_jacobians(
    plan: &MovePlan,
    terms: &TrackingTerms<'_>,
    base: &[f64],
    outputs: &[f64],
    jacobians: &StepJacobians,
    buffers: &mut GradientBuffers,
    gradient: &mut [f64],
) -> bool {
    let d = jacobians.dims();
    let GradientBuffers {
        dy,
        du,
        lambda,
        lambda_next,
        ..
    } = buffers;
    direct_terms(d, terms, base, outputs, dy, du);
    adjoint_gradient(d, plan, jacobians, dy, du, lambda, lambda_next, gradient)
}

/// `Σ_k e_kᵀ·∂y(k)/∂δ` (layout `q·m + l`, input units) for the cotangents `e` of the
/// predicted outputs (`∂/∂y(k)` of any function of them, in the layout of the rollout's
/// outputs; samples before `N1` are not read), from step Jacobians along the base trajectory:
/// the vector–Jacobian product of the prediction, one backward sweep. Returns whether it is
/// finite.
pub fn output_gradient_from_jacobians(
    plan: &MovePlan,
    jacobians: &StepJacobians,
    e: &[f64],
    buffers: &mut GradientBuffers,
    gradient: &mut [f64],
) -> bool {
    let d = jacobians.dims();
    let GradientBuffers {
        du,
        lambda,
        lambda_next,
        ..
    } = buffers;
    du.fill(0.0);
    adjoint_gradient(d, plan, jacobians, e, du, lambda, lambda_next, gradient)
}

/// The backward sweep with the output cotangents `e` and the direct input terms `du`, then
/// `∂/∂δ = Σ_k w(k)·∂/∂u(k)`; whether it is finite.
#[allow(clippy::too_many_arguments)]
fn adjoint_gradient(
    d: PredictionDims,
    plan: &MovePlan,
    jacobians: &StepJacobians,
    e: &[f64],
    du: &mut [f64],
    lambda: &mut Vec<f64>,
    lambda_next: &mut Vec<f64>,
    gradient: &mut [f64],
) -> bool {
    adjoint_sweep(d, jacobians, e, du, lambda, lambda_next);
    assemble(d, plan, e, du, None, gradient)
}

/// The backward sweep `λ_k = A_kᵀ·λ_{k+1} + C_kᵀ·e_k`, adding `B_kᵀ·λ_{k+1}` to `∂J/∂u(k)`.
fn adjoint_sweep(
    d: PredictionDims,
    jacobians: &StepJacobians,
    dy: &[f64],
    du: &mut [f64],
    lambda: &mut Vec<f64>,
    lambda_next: &mut Vec<f64>,
) {
    let (n, m, p) = (d.n, d.m, d.p);
    let width = n + m;
    lambda.fill(0.0);
    for k in (0..d.n2).rev() {
        // λ_{k+1} += C_{k+1}ᵀ·e_{k+1}.
        let sample = k + 1;
        if sample >= d.n1 {
            let e = &dy[(sample - 1) * p..sample * p];
            match jacobians.output(sample) {
                None => {
                    for i in 0..n {
                        lambda[i] += e[i];
                    }
                }
                Some(c) => {
                    for q in 0..n {
                        let mut v = 0.0;
                        for i in 0..p {
                            v += c[q * p + i] * e[i];
                        }
                        lambda[q] += v;
                    }
                }
            }
        }
        let ab = jacobians.state_and_input(k);
        for l in 0..m {
            let mut v = 0.0;
            for i in 0..n {
                v += ab[i * width + n + l] * lambda[i];
            }
            du[k * m + l] += v;
        }
        for j in 0..n {
            let mut v = 0.0;
            for i in 0..n {
                v += ab[i * width + j] * lambda[i];
            }
            lambda_next[j] = v;
        }
        std::mem::swap(lambda, lambda_next);
    }
}

/// The gradient `∂J/∂δ` from sensitivities `g` of the outputs to the decisions that are
/// already known: the exact LTV `G` of [`output_sensitivities`] at this base plan (an SQP has
/// it for its QP). The same value as [`tracking_gradient`] with [`GradientMethod::Forward`],
/// bit for bit, without computing `G` again.
#[allow(clippy::too_many_arguments)]
pub fn tracking_gradient_from_sensitivities<M: DiscreteModel + ?Sized>(
    model: &M,
    plan: &MovePlan,
    terms: &TrackingTerms<'_>,
    base: &[f64],
    outputs: &[f64],
    g: &[f64],
    buffers: &mut GradientBuffers,
    gradient: &mut [f64],
) -> bool {
    let d = PredictionDims::new(model, plan);
    direct_terms(d, terms, base, outputs, &mut buffers.dy, &mut buffers.du);
    assemble(d, plan, &buffers.dy, &buffers.du, Some(g), gradient)
}

/// `∂J/∂δ = Σ_k w(k)·∂J/∂u(k)` (+ `Gᵀ·∂J/∂Y` when `g` is given).
fn assemble(
    d: PredictionDims,
    plan: &MovePlan,
    dy: &[f64],
    du: &[f64],
    g: Option<&[f64]>,
    gradient: &mut [f64],
) -> bool {
    let (m, p) = (d.m, d.p);
    let cols = d.cols();
    for q in 0..d.moves {
        for l in 0..m {
            let mut v = 0.0;
            for k in 0..d.n2 {
                let w = plan.level_weight(l, k, q);
                if w != 0.0 {
                    v += w * du[k * m + l];
                }
            }
            gradient[q * m + l] = v;
        }
    }
    if let Some(g) = g {
        for row in 0..d.rows() {
            let at = (d.n1 - 1) * p + row;
            let e = dy[at];
            if e != 0.0 {
                for col in 0..cols {
                    gradient[col] += g[row * cols + col] * e;
                }
            }
        }
    }
    gradient[..cols].iter().all(|v| v.is_finite())
}
