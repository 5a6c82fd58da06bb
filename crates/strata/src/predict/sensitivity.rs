//! Sensitivities of the predicted outputs to the decisions of a [`MovePlan`] in level form:
//! the matrix `G` of `Y = Ȳ + G·U` (SPEC B.3).
//!
//! Layout: the base plan holds `u_base(t+k|t)`, `k = 0..N2−1`, `m` values per sample; the base
//! outputs hold `y_base(t+k|t)`, `k = 1..N2`; `G` is row-major with row `(k − N1)·p + i` for
//! output `i` at `t+k`, `k = N1..N2`, and column `q·m + l` for decision `q` of input `l`. For
//! a control horizon the columns `q < Nu−1` are impulse responses (the move acts over its
//! block only) and the last column block a step response (held from its block on).

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::{MovePlan, StepJacobians, rollout};
use crate::error::ControlError;
use crate::model::{DiscreteModel, all_finite};
use crate::parametrize::Parametrization;
use crate::problem::Horizon;

/// How `G` is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SensitivityMethod {
    /// Linearise once per sample about the current model state and the first base input
    /// (LTI); the fixed point of an EPSAC iteration is then only approximately optimal.
    Lti,
    /// Linearise along the base trajectory, one model per future instant (LTV): the exact
    /// sensitivity of the base response, as in the study's CSTR experiment. The products
    /// `A_k·S_k + B_k·E_k` are propagated through the integrator with vector dual numbers
    /// ([`DiscreteModel::step_tangents`]), all columns at once, without forming `A_k`, `B_k`;
    /// when there are at least as many columns as the `n + m` directions of `[A_k | B_k]`, the
    /// Jacobians are formed instead ([`StepJacobians`], the cheaper pass) and multiplied.
    #[default]
    Ltv,
    /// LTV with the products `A_k·S_k + B_k·E_k` taken by forward differences of the model
    /// along the base trajectory (one extra model step per column and sample); for models
    /// without exact derivatives.
    LtvDirectional,
    /// Perturb the nonlinear model, one extra simulation per column of `G` (De Keyser's
    /// original; forward differences).
    Perturbation,
}

impl SensitivityMethod {
    /// Name used in settings files: `lti`, `ltv`, `ltv_directional`, `perturbation`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Lti => "lti",
            Self::Ltv => "ltv",
            Self::LtvDirectional => "ltv_directional",
            Self::Perturbation => "perturbation",
        }
    }

    /// Parses [`as_str`](Self::as_str) names.
    pub fn from_name(name: &str) -> Option<Self> {
        [
            Self::Lti,
            Self::Ltv,
            Self::LtvDirectional,
            Self::Perturbation,
        ]
        .into_iter()
        .find(|m| m.as_str() == name)
    }

    /// Whether the method needs [`perturbation_steps`].
    pub fn uses_differences(self) -> bool {
        matches!(self, Self::LtvDirectional | Self::Perturbation)
    }
}

/// The one perturbation rule of the finite-difference sensitivities: `h_l = ε·max(s_l, |u_l|)`
/// with `ε` the relative step, `s_l` the input's scale (its typical magnitude; 1 when none is
/// known) and `u_l` the base input.
pub fn perturbation_steps(relative: f64, scales: &[f64], base_input: &[f64], out: &mut [f64]) {
    for ((h, s), u) in out.iter_mut().zip(scales).zip(base_input) {
        *h = relative * s.max(u.abs());
    }
}

/// Dimensions of a prediction: states, inputs, outputs, horizons and decisions per input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PredictionDims {
    /// States `n`.
    pub n: usize,
    /// Inputs `m`.
    pub m: usize,
    /// Outputs `p`.
    pub p: usize,
    /// First predicted sample in the cost `N1`.
    pub n1: usize,
    /// Prediction horizon `N2`.
    pub n2: usize,
    /// Decisions per input.
    pub moves: usize,
}

impl PredictionDims {
    /// The dimensions of `model` with `plan`.
    pub fn new<M: DiscreteModel + ?Sized>(model: &M, plan: &MovePlan) -> Self {
        let info = model.info();
        let h = plan.horizon();
        Self {
            n: info.state_dim(),
            m: info.input_dim(),
            p: info.output_dim(),
            n1: h.first_sample,
            n2: h.prediction,
            moves: plan.moves_per_input(),
        }
    }
    /// Rows of `G`.
    pub fn rows(&self) -> usize {
        (self.n2 + 1 - self.n1) * self.p
    }
    /// Columns of `G`.
    pub fn cols(&self) -> usize {
        self.moves * self.m
    }
}

/// Scratch space of the sensitivity computations, allocated once per problem size.
#[derive(Debug, Clone)]
pub struct SensitivityBuffers {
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
    states: Vec<f64>,
    outputs: Vec<f64>,
    /// Unit seeds of the `n + m` directions of `A`, `B` (LTI), and their tangents.
    state_seeds: Vec<f64>,
    input_seeds: Vec<f64>,
    tangents: Vec<f64>,
    /// The step Jacobians of the LTV method when it forms them.
    jacobians: StepJacobians,
}

impl SensitivityBuffers {
    /// Buffers for these dimensions.
    pub fn new(d: PredictionDims) -> Self {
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
            states: vec![0.0; (d.n2 + 1) * d.n],
            outputs: vec![0.0; d.n2 * d.p],
            state_seeds: unit_seeds(d.n, d.n + d.m, 0),
            input_seeds: unit_seeds(d.m, d.n + d.m, d.n),
            tangents: vec![0.0; d.n * (d.n + d.m)],
            jacobians: StepJacobians::new(d),
        }
    }
}

/// `rows × directions` seeds, row `i` the unit direction `offset + i`.
pub(super) fn unit_seeds(rows: usize, directions: usize, offset: usize) -> Vec<f64> {
    let mut seeds = vec![0.0; rows * directions];
    for i in 0..rows {
        seeds[i * directions + offset + i] = 1.0;
    }
    seeds
}

/// `G` for the base plan `base` (level form of `plan`) with base states `states` (from
/// [`rollout`]) and base outputs `outputs`, by `method`. `steps` are the perturbations of
/// [`perturbation_steps`] (unused by the exact methods). Returns whether `G` is finite.
#[allow(clippy::too_many_arguments)]
pub fn output_sensitivities<M: DiscreteModel + ?Sized>(
    model: &M,
    plan: &MovePlan,
    method: SensitivityMethod,
    states: &[f64],
    base: &[f64],
    outputs: &[f64],
    steps: &[f64],
    buffers: &mut SensitivityBuffers,
    g: &mut [f64],
) -> bool {
    let d = PredictionDims::new(model, plan);
    match method {
        SensitivityMethod::Lti => linearised(model, plan, d, false, states, base, buffers, g),
        SensitivityMethod::Ltv => linearised(model, plan, d, true, states, base, buffers, g),
        SensitivityMethod::LtvDirectional => {
            directional(model, plan, d, states, base, steps, buffers, g)
        }
        SensitivityMethod::Perturbation => {
            perturbation(model, plan, d, states, base, outputs, steps, buffers, g)
        }
    }
}

/// Rows of `G` for sample `t + sample`: `C·S` (C is p×n column-major, S is n×cols row-major);
/// `S` itself when the outputs are the states (`c` is `None`, C = I is not formed).
fn output_rows(d: PredictionDims, sample: usize, c: Option<&[f64]>, s: &[f64], g: &mut [f64]) {
    let (n, p, cols) = (d.n, d.p, d.cols());
    let row0 = (sample - d.n1) * p;
    let Some(c) = c else {
        g[row0 * cols..(row0 + p) * cols].copy_from_slice(&s[..p * cols]);
        return;
    };
    for i in 0..p {
        for col in 0..cols {
            let mut v = 0.0;
            for q in 0..n {
                v += c[q * p + i] * s[q * cols + col];
            }
            g[(row0 + i) * cols + col] = v;
        }
    }
}

/// Whether the model's outputs are its states (then `C = I`).
fn outputs_are_states<M: DiscreteModel + ?Sized>(model: &M, d: PredictionDims) -> bool {
    d.p == d.n && model.outputs_are_states()
}

/// `G` from the linearised model: `S_{k+1} = A_k·S_k + B_k·E_k`, rows `C_{k+1}·S_{k+1}`, with
/// `A_k, B_k, C_k` taken once at `(x(t), u_base(t))` (LTI) or along the base trajectory (LTV,
/// through [`DiscreteModel::step_tangents`]).
#[allow(clippy::too_many_arguments)]
fn linearised<M: DiscreteModel + ?Sized>(
    model: &M,
    plan: &MovePlan,
    d: PredictionDims,
    varying: bool,
    states: &[f64],
    base: &[f64],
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
        state_seeds,
        input_seeds,
        tangents,
        jacobians,
        ..
    } = buffers;
    if varying && cols >= n + m {
        return jacobians.compute(model, states, base)
            && propagate(plan, d, jacobians, s, s_next, g);
    }
    s.iter_mut().for_each(|v| *v = 0.0);
    let identity = outputs_are_states(model, d);
    if !varying {
        // A and B at (x(t), u_base(t)): the tangents of the n + m unit directions.
        let d = n + m;
        model.step_tangents(
            &states[..n],
            &base[..m],
            state_seeds,
            input_seeds,
            d,
            x_next,
            tangents,
        );
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = tangents[i * d + j];
            }
            for l in 0..m {
                b[(i, l)] = tangents[i * d + n + l];
            }
        }
        if !identity {
            model.output_jacobian(&states[..n], c);
        }
    }
    for k in 0..d.n2 {
        if varying {
            e.iter_mut().for_each(|v| *v = 0.0);
            for q in 0..d.moves {
                for l in 0..m {
                    e[l * cols + q * m + l] = plan.level_weight(l, k, q);
                }
            }
            model.step_tangents(
                &states[k * n..(k + 1) * n],
                &base[k * m..(k + 1) * m],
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
            for q in 0..d.moves {
                for l in 0..m {
                    let w = plan.level_weight(l, k, q);
                    if w != 0.0 {
                        for i in 0..n {
                            s_next[i * cols + q * m + l] += b[(i, l)] * w;
                        }
                    }
                }
            }
        }
        std::mem::swap(s, s_next);
        let sample = k + 1;
        if sample >= d.n1 {
            if varying && !identity {
                model.output_jacobian(&states[sample * n..(sample + 1) * n], c);
            }
            output_rows(d, sample, (!identity).then_some(c.as_slice()), s, g);
        }
    }
    g.iter().all(|v| v.is_finite())
}

/// `G` from step Jacobians already taken along the base trajectory (by
/// [`StepJacobians::compute`]): `S_{k+1} = A_k·S_k + B_k·E_k`, rows `C_{k+1}·S_{k+1}`, with no
/// model evaluation. Returns whether `G` is finite. The buffers must be for `jacobians`'s
/// dimensions.
pub fn output_sensitivities_from_jacobians(
    plan: &MovePlan,
    jacobians: &StepJacobians,
    buffers: &mut SensitivityBuffers,
    g: &mut [f64],
) -> bool {
    let d = jacobians.dims();
    let SensitivityBuffers { s, s_next, .. } = buffers;
    propagate(plan, d, jacobians, s, s_next, g)
}

/// The recursion of [`output_sensitivities_from_jacobians`] on explicit buffers.
fn propagate(
    plan: &MovePlan,
    d: PredictionDims,
    jacobians: &StepJacobians,
    s: &mut Vec<f64>,
    s_next: &mut Vec<f64>,
    g: &mut [f64],
) -> bool {
    let (n, m) = (d.n, d.m);
    let cols = d.cols();
    let width = n + m;
    s.iter_mut().for_each(|v| *v = 0.0);
    // The columns of S_k that may be nonzero: those of the moves that acted before sample k
    // (a move acts only on later states); beyond them S_k is exactly zero, and its products
    // would add nothing.
    let mut live = 0;
    for k in 0..d.n2 {
        let ab = jacobians.state_and_input(k);
        let acting = plan.acting(k);
        let next_live = acting
            .iter()
            .fold(live, |live, &(column, _)| live.max((column / m + 1) * m));
        for i in 0..n {
            let row = &ab[i * width..(i + 1) * width];
            let out = &mut s_next[i * cols..(i + 1) * cols];
            // Row i of A_k·S_k, accumulated over q in the same order as a dot product per
            // column (the same bits), a whole row of S at a time (vectorised); a zero entry of
            // A adds nothing.
            out.iter_mut().for_each(|v| *v = 0.0);
            for q in 0..n {
                let a = row[q];
                if a == 0.0 {
                    continue;
                }
                let sq = &s[q * cols..q * cols + live];
                for (v, sv) in out[..live].iter_mut().zip(sq) {
                    *v += a * sv;
                }
            }
            for &(column, w) in acting {
                out[column] += row[n + column % m] * w;
            }
        }
        std::mem::swap(s, s_next);
        live = next_live;
        let sample = k + 1;
        if sample >= d.n1 {
            output_rows(d, sample, jacobians.output(sample), s, g);
        }
    }
    all_finite(g)
}

/// `G` of the LTV model with `S_{k+1}·e_c = (F(x_k + h·S_k·e_c, u_k + h·E_k·e_c) − x_{k+1})/h`
/// (forward differences along the base trajectory, `h` the perturbation of the column's
/// input) and rows `C_{k+1}·S_{k+1}`.
#[allow(clippy::too_many_arguments)]
fn directional<M: DiscreteModel + ?Sized>(
    model: &M,
    plan: &MovePlan,
    d: PredictionDims,
    states: &[f64],
    base: &[f64],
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
    let identity = outputs_are_states(model, d);
    for k in 0..d.n2 {
        let xk = &states[k * n..(k + 1) * n];
        let x_base_next = &states[(k + 1) * n..(k + 2) * n];
        for col in 0..cols {
            let (q, l) = (col / m, col % m);
            let h = steps[l];
            for i in 0..n {
                x[i] = xk[i] + h * s[i * cols + col];
            }
            u[..m].copy_from_slice(&base[k * m..(k + 1) * m]);
            let w = plan.level_weight(l, k, q);
            if w != 0.0 {
                u[l] += h * w;
            }
            model.step(x, &u[..m], x_next);
            for i in 0..n {
                s_next[i * cols + col] = (x_next[i] - x_base_next[i]) / h;
            }
        }
        std::mem::swap(s, s_next);
        let sample = k + 1;
        if sample >= d.n1 {
            if !identity {
                model.output_jacobian(x_base_next, c);
            }
            output_rows(d, sample, (!identity).then_some(c.as_slice()), s, g);
        }
    }
    g.iter().all(|v| v.is_finite())
}

/// `G` by perturbing the nonlinear model: one [`rollout`] per column with decision `q` of
/// input `l` set to `h_l` (forward differences).
#[allow(clippy::too_many_arguments)]
fn perturbation<M: DiscreteModel + ?Sized>(
    model: &M,
    plan: &MovePlan,
    d: PredictionDims,
    states: &[f64],
    base: &[f64],
    base_outputs: &[f64],
    steps: &[f64],
    buffers: &mut SensitivityBuffers,
    g: &mut [f64],
) -> bool {
    let (m, p) = (d.m, d.p);
    let cols = d.cols();
    let x0 = &states[..d.n];
    for q in 0..d.moves {
        for l in 0..m {
            let col = q * m + l;
            let h = steps[l];
            buffers.u.copy_from_slice(base);
            for k in 0..d.n2 {
                let w = plan.level_weight(l, k, q);
                if w != 0.0 {
                    buffers.u[k * m + l] += h * w;
                }
            }
            rollout(
                model,
                x0,
                &buffers.u,
                &mut buffers.states,
                &mut buffers.outputs,
            );
            for k in d.n1..=d.n2 {
                let row0 = (k - d.n1) * p;
                for i in 0..p {
                    let at = (k - 1) * p + i;
                    g[(row0 + i) * cols + col] = (buffers.outputs[at] - base_outputs[at]) / h;
                }
            }
        }
    }
    g.iter().all(|v| v.is_finite())
}

/// The matrix `G` of `Y = Ȳ + G·U` (rows: output `i` at `t+k`, `k = N1..N2`; columns:
/// decision `q` of input `l` of a control horizon of `Nu` moves, in input units) for the model
/// at `state` with the base input `base_input` held over the horizon. With `N1 = 1`, `Nu = 1`
/// its columns are the unit-step response coefficients `g_1..g_N2` of the linearised (or
/// perturbed) model. The finite-difference methods perturb by `h_l = ε·max(1, |u_l|)`
/// ([`perturbation_steps`] with unit scales).
pub fn prediction_matrix(
    model: &dyn DiscreteModel,
    state: &[f64],
    base_input: &[f64],
    horizon: &Horizon,
    method: SensitivityMethod,
    perturbation_step: f64,
) -> Result<DMatrix<f64>, ControlError> {
    horizon.validate()?;
    let plan = MovePlan::new(
        &Parametrization::default(),
        horizon,
        model.info().input_dim(),
    );
    let d = PredictionDims::new(model, &plan);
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
    let base: Vec<f64> = (0..d.n2).flat_map(|_| base_input.iter().copied()).collect();
    let mut states = vec![0.0; (d.n2 + 1) * d.n];
    let mut outputs = vec![0.0; d.n2 * d.p];
    let mut buffers = SensitivityBuffers::new(d);
    let mut g = vec![0.0; d.rows() * d.cols()];
    let mut steps = vec![0.0; d.m];
    perturbation_steps(perturbation_step, &vec![1.0; d.m], base_input, &mut steps);
    let non_finite = || ControlError::InvalidSetting {
        field: "state".into(),
        value: format!("{state:?}"),
        accepted: "a state from which the model stays finite over the horizon".into(),
    };
    if !rollout(model, state, &base, &mut states, &mut outputs) {
        return Err(non_finite());
    }
    let ok = output_sensitivities(
        model,
        &plan,
        method,
        &states,
        &base,
        &outputs,
        &steps,
        &mut buffers,
        &mut g,
    );
    if !ok {
        return Err(non_finite());
    }
    Ok(DMatrix::from_row_slice(d.rows(), d.cols(), &g))
}
