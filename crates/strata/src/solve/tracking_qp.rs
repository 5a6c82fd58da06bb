//! The quadratic program of one Gauss–Newton step on the tracking objective, shared by EPSAC
//! and NMPC: in the scaled level-form moves `Ũ = D⁻¹·U` of the prediction layer plus one slack
//! per soft-bounded output, `min ½ŨᵀHŨ + fᵀŨ` subject to the `u`, `Δu` and output-bound rows,
//! with `Y = Ȳ + G·U` linearising the outputs about the base plan.

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use crate::predict::{MovePlan, PredictionDims};
use crate::problem::{Bounds, OutputLimit, Tracking};
use crate::solve::qp::QpProblem;

/// What the QP assembly reads besides its own buffers.
pub struct QpInputs<'a> {
    /// The objective's weights.
    pub tracking: &'a Tracking,
    /// The problem's bounds.
    pub bounds: &'a Bounds,
    /// Hard or soft, per output.
    pub limits: &'a [OutputLimit],
    /// References `w`, one per output (NaN: none).
    pub reference: &'a [f64],
    /// The estimator's output offset, added to every predicted output.
    pub disturbance: &'a [f64],
    /// `u(t−1)`.
    pub previous_input: &'a [f64],
    /// Relative diagonal shift of the move block of `H`.
    pub regularisation: f64,
    /// The base plan `u_base(t+k|t)`, `k = 0..N2−1`.
    pub plan: &'a [f64],
    /// The base outputs `y_base(t+k|t)`, `k = 1..N2` (without the offset).
    pub outputs: &'a [f64],
    /// `G` in input units (row-major).
    pub g: &'a [f64],
}

/// Buffers of the QP, allocated once for the largest QP of the problem.
#[derive(Debug, Clone)]
pub struct TrackingQp {
    pub(crate) dims: PredictionDims,
    /// Samples each move is held for.
    pub(crate) block: usize,
    /// Input scales `s_l`.
    pub(crate) scales: Vec<f64>,
    /// `G̃ = G·D` (scaled moves).
    pub(crate) g_scaled: Vec<f64>,
    /// Outputs with at least one finite bound, in slack order.
    bounded_outputs: Vec<usize>,
    /// Output-bound rows of the current QP: `(k, output, side (+1 lower, −1 upper), slack)`;
    /// `slack` is `usize::MAX` for a hard bound.
    output_rows: Vec<(usize, usize, f64, usize)>,
    /// Soft outputs with a slack variable in the current QP.
    slack_outputs: Vec<usize>,
    /// The output rows [`assemble`](Self::assemble) chose (compared in
    /// [`update_outputs`](Self::update_outputs)).
    assembled_rows: Vec<(usize, usize, f64, usize)>,
    /// The index of the first output-bound row.
    first_output_row: usize,
    /// Per output, whether it had a reference at the last assembly (it decides `H`).
    tracked: Vec<bool>,
    /// The QP.
    pub qp: QpProblem,
}

/// The input scales `s_l` of the QP: `given` when not empty, else the width of each input's
/// bounds where finite, else 1.
pub fn input_scales(given: &[f64], bounds: &Bounds) -> Vec<f64> {
    if !given.is_empty() {
        return given.to_vec();
    }
    bounds
        .input
        .iter()
        .map(|b| {
            let width = b.high - b.low;
            if width.is_finite() && width > 0.0 {
                width
            } else {
                1.0
            }
        })
        .collect()
}

/// No slack (a hard output bound).
const HARD: usize = usize::MAX;

impl TrackingQp {
    /// Buffers for `plan` with these dimensions, input scales and bounds.
    pub fn new(plan: &MovePlan, dims: PredictionDims, scales: Vec<f64>, bounds: &Bounds) -> Self {
        let block = match plan.parametrization() {
            crate::parametrize::Parametrization::ControlHorizon(c) => c.block,
            crate::parametrize::Parametrization::StairLike(_) => 1,
        };
        let bounded_outputs = (0..dims.p)
            .filter(|i| !bounds.output[*i].is_unbounded())
            .collect();
        let (variables, rows) = Self::largest(dims);
        let mut qp = QpProblem::new(variables, rows);
        qp.reset(0, 0);
        Self {
            dims,
            block,
            scales,
            g_scaled: vec![0.0; dims.rows() * dims.cols()],
            bounded_outputs,
            output_rows: Vec::with_capacity(2 * dims.p * dims.n2),
            slack_outputs: Vec::with_capacity(dims.p),
            assembled_rows: Vec::with_capacity(2 * dims.p * dims.n2),
            first_output_row: 0,
            tracked: Vec::with_capacity(dims.p),
            qp,
        }
    }

    /// The largest QP of these dimensions, `(variables, rows)`: every move, a slack per
    /// output; input and rate rows for every move, two output rows per output and sample,
    /// a sign row per slack.
    pub fn largest(dims: PredictionDims) -> (usize, usize) {
        let variables = dims.cols() + dims.p;
        let rows = 2 * dims.cols() + 2 * dims.rows() + dims.p;
        (variables, rows)
    }

    /// The input scales `s_l`.
    pub fn scales(&self) -> &[f64] {
        &self.scales
    }

    /// The stationarity residual `‖f + Mᵀλ‖∞` over the moves at a new iterate, where `f`
    /// (`linear`, one entry per move column) is the gradient of the QP's objective there (the
    /// exact gradient in the scaled moves, with any proximal term) and `λ` (`multipliers`)
    /// the multipliers of the last assembled QP's solution: the Lagrangian's gradient, the
    /// measure of [`QpProblem`]'s stationarity, evaluated without assembling the next QP.
    ///
    /// It is the residual of the next QP's own measure only where the last QP's rows are the
    /// same at every iterate — input and rate rows, rows of the moves alone — and it had no
    /// slack variables; `None` otherwise (output rows are linearised at the iterate).
    pub fn stationarity_with(&self, linear: &[f64], multipliers: &[f64]) -> Option<f64> {
        let qp = &self.qp;
        let cols = self.dims.cols();
        if qp.rows != self.first_output_row
            || qp.variables != cols
            || linear.len() != cols
            || multipliers.len() != qp.rows
        {
            return None;
        }
        let mut largest = 0.0f64;
        for c in 0..cols {
            let mut r = linear[c];
            for (row, lambda) in multipliers.iter().enumerate() {
                if *lambda != 0.0 {
                    r += lambda * qp.constraints[row * cols + c];
                }
            }
            largest = largest.max(r.abs());
        }
        Some(largest)
    }

    /// The QP's objective at `point` (whose objective is `objective`) with every slack below
    /// zero counted as zero. The slacks' sign rows hold to the QP's feasibility tolerance
    /// only, and a slack just below zero would count its linear weight as a decrease that no
    /// plan gives (do-mpc's example: a slack of −4.7e-10 at the linear weight 100 predicted
    /// −4.7e-8 where the moves gave −5e-13, and the line search failed on it).
    pub fn objective_with_nonnegative_slacks(&self, point: &[f64], objective: f64) -> f64 {
        let qp = &self.qp;
        let (cols, nv) = (self.moves(), qp.variables);
        let mut value = objective;
        for c in cols..nv {
            let s = point[c];
            if s < 0.0 {
                // The slacks' block of H is diagonal and apart from the moves'.
                value -= s * (0.5 * qp.hessian[c * nv + c] * s + qp.linear[c]);
            }
        }
        value
    }

    /// Number of move variables (the slacks follow them).
    pub fn moves(&self) -> usize {
        self.dims.cols()
    }

    /// Chooses the output-bound rows of the QP. A row enters only if the bound can be reached
    /// by some move inside the input bounds: with every input bounded, `ȳ + G̃·Ũ` ranges over
    /// an interval computable from the box of `Ũ`; a bound outside that interval can never be
    /// active, and leaving its row out changes nothing but the size of the QP. Returns the
    /// number of rows.
    fn select_output_rows(
        &mut self,
        plan: &[f64],
        outputs: &[f64],
        bounds: &Bounds,
        limits: &[OutputLimit],
        disturbance: &[f64],
    ) -> usize {
        let d = self.dims;
        let (m, p, cols) = (d.m, d.p, d.cols());
        self.output_rows.clear();
        self.slack_outputs.clear();
        let all_bounded = bounds
            .input
            .iter()
            .all(|b| b.low.is_finite() && b.high.is_finite());
        for bi in 0..self.bounded_outputs.len() {
            let i = self.bounded_outputs[bi];
            let b = bounds.output[i];
            let hard = limits.get(i).is_some_and(OutputLimit::is_hard);
            let slack = if hard { HARD } else { self.slack_outputs.len() };
            let mut used = false;
            for k in d.n1..=d.n2 {
                let row = (k - d.n1) * p + i;
                let predicted = outputs[(k - 1) * p + i] + disturbance[i];
                let (mut low, mut high) = (predicted, predicted);
                if all_bounded {
                    for j in 0..d.moves {
                        for l in 0..m {
                            let c = j * m + l;
                            let base = plan[j * self.block * m + l];
                            let lo = (bounds.input[l].low - base) / self.scales[l];
                            let hi = (bounds.input[l].high - base) / self.scales[l];
                            let gc = self.g_scaled[row * cols + c];
                            low += (gc * lo).min(gc * hi);
                            high += (gc * lo).max(gc * hi);
                        }
                    }
                } else {
                    low = f64::NEG_INFINITY;
                    high = f64::INFINITY;
                }
                if b.low.is_finite() && low <= b.low {
                    self.output_rows.push((k, i, 1.0, slack));
                    used = true;
                }
                if b.high.is_finite() && high >= b.high {
                    self.output_rows.push((k, i, -1.0, slack));
                    used = true;
                }
            }
            if used && !hard {
                self.slack_outputs.push(i);
            }
        }
        self.output_rows.len()
    }

    /// Fills the QP from the base response, `G`, the references `w`, the disturbance
    /// prediction `n̂` and the previous input.
    pub fn assemble(&mut self, inputs: &QpInputs<'_>) {
        let QpInputs {
            bounds,
            limits,
            disturbance,
            plan,
            outputs,
            g: g_input,
            ..
        } = *inputs;
        let d = self.dims;
        let (m, cols) = (d.m, d.cols());
        // G̃ = G·D, a move (m inputs) at a time.
        let n = d.rows() * cols;
        for (to, from) in self.g_scaled[..n]
            .chunks_exact_mut(m)
            .zip(g_input[..n].chunks_exact(m))
        {
            for ((t, g), s) in to.iter_mut().zip(from).zip(&self.scales) {
                *t = g * s;
            }
        }
        let finite_inputs = (0..m).filter(|l| !bounds.input[*l].is_unbounded()).count();
        let finite_rates = (0..m)
            .filter(|l| !bounds.input_rate[*l].is_unbounded())
            .count();
        let output_rows = self.select_output_rows(plan, outputs, bounds, limits, disturbance);
        let ns = self.slack_outputs.len();
        let nv = cols + ns;
        self.first_output_row = d.moves * (finite_inputs + finite_rates);
        let rows = self.first_output_row + output_rows + ns;
        self.qp.reset(nv, rows);
        self.tracked.clear();
        self.tracked
            .extend(inputs.reference.iter().map(|w| w.is_finite()));
        self.fill_hessian(inputs);
        self.fill_linear(inputs);
        self.fill_rows(inputs);
    }

    /// Refills what depends on the base outputs, the references and the offset — the linear
    /// term and the output rows' bounds — keeping `H`, `G` and the constraint matrix of the
    /// last [`assemble`](Self::assemble) (the feedback phase of a real-time iteration: the
    /// base outputs from the measured state, the linearisation from the predicted one).
    /// Gives the same QP, bit for bit, as `assemble` with these inputs and the same `G`.
    /// Returns `false`, changing nothing, where that does not hold: a reference appeared or
    /// vanished (it changes `H`), or the outputs reach other bound rows (it changes the rows);
    /// then call `assemble`.
    pub fn update_outputs(&mut self, inputs: &QpInputs<'_>) -> bool {
        let same_tracked = self.tracked.len() == inputs.reference.len()
            && self
                .tracked
                .iter()
                .zip(inputs.reference)
                .all(|(t, w)| *t == w.is_finite());
        if !same_tracked {
            return false;
        }
        std::mem::swap(&mut self.output_rows, &mut self.assembled_rows);
        let slacks = self.slack_outputs.len();
        self.select_output_rows(
            inputs.plan,
            inputs.outputs,
            inputs.bounds,
            inputs.limits,
            inputs.disturbance,
        );
        let same_rows =
            self.output_rows == self.assembled_rows && self.slack_outputs.len() == slacks;
        if !same_rows {
            // Back to the assembled selection (the slack list follows the rows).
            std::mem::swap(&mut self.output_rows, &mut self.assembled_rows);
            self.slack_outputs.clear();
            for &(_, i, _, s) in &self.output_rows {
                if s != HARD && !self.slack_outputs.contains(&i) {
                    self.slack_outputs.push(i);
                }
            }
            return false;
        }
        let nv = self.qp.variables;
        self.qp.linear[..nv].iter_mut().for_each(|v| *v = 0.0);
        self.fill_linear(inputs);
        let d = self.dims;
        let p = d.p;
        for (r, &(k, i, side, _)) in self.output_rows.iter().enumerate() {
            let b = inputs.bounds.output[i];
            let predicted = inputs.outputs[(k - 1) * p + i] + inputs.disturbance[i];
            let row = self.first_output_row + r;
            if side > 0.0 {
                self.qp.lower[row] = b.low - predicted;
            } else {
                self.qp.upper[row] = b.high - predicted;
            }
        }
        true
    }

    /// `H`: the tracking, move and input terms, the regularisation and the slacks' weights.
    fn fill_hessian(&mut self, inputs: &QpInputs<'_>) {
        let QpInputs {
            tracking,
            limits,
            reference,
            regularisation,
            ..
        } = *inputs;
        let d = self.dims;
        let (m, cols) = (d.m, d.cols());
        let block = self.block;
        let qp = &mut self.qp;
        let nv = qp.variables;
        let g = &self.g_scaled;
        for (_, _, row, gamma, _) in tracked_rows(d, tracking, reference) {
            let gr = &g[row * cols..(row + 1) * cols];
            // Row by row of H, over slices (vectorised); G is block lower triangular (a
            // move acts only on later outputs), so about half its entries are zero and
            // add nothing: only the row's columns up to its last nonzero one are visited.
            let live = gr
                .iter()
                .rposition(|v| *v != 0.0)
                .map_or(0, |last| last + 1);
            for a in 0..live {
                let ga = 2.0 * gamma * gr[a];
                if ga == 0.0 {
                    continue;
                }
                let h = &mut qp.hessian[a * nv..a * nv + live];
                for (hb, gb) in h.iter_mut().zip(&gr[..live]) {
                    *hb += ga * gb;
                }
            }
        }
        // Move term, Δu = A·U + b in scaled units, at the first sample of every move.
        for l in 0..m {
            let lambda = tracking.move_weight(l) * self.scales[l] * self.scales[l];
            if lambda <= 0.0 {
                continue;
            }
            for j in 0..d.moves {
                let c = j * m + l;
                qp.hessian[c * nv + c] += 2.0 * lambda;
                if j > 0 {
                    let e = c - m;
                    qp.hessian[e * nv + e] += 2.0 * lambda;
                    qp.hessian[c * nv + e] -= 2.0 * lambda;
                    qp.hessian[e * nv + c] -= 2.0 * lambda;
                }
            }
        }
        // Input term ρ (u(t+k) − u_ref)².
        for l in 0..m {
            let rho = tracking.input_weight(l);
            if rho <= 0.0 {
                continue;
            }
            let s = self.scales[l];
            for k in 0..d.n2 {
                let c = ((k / block).min(d.moves - 1)) * m + l;
                qp.hessian[c * nv + c] += 2.0 * rho * s * s;
            }
        }
        let largest = (0..cols)
            .map(|c| qp.hessian[c * nv + c])
            .fold(0.0, f64::max);
        let shift = regularisation * if largest > 0.0 { largest } else { 1.0 };
        for c in 0..cols {
            qp.hessian[c * nv + c] += shift;
        }
        for (s, &i) in self.slack_outputs.iter().enumerate() {
            let c = cols + s;
            qp.hessian[c * nv + c] = 2.0 * soft_weights(limits, i).0;
        }
    }

    /// `f`, onto a zero linear term: the tracking, move and input terms and the slacks'
    /// linear weights.
    fn fill_linear(&mut self, inputs: &QpInputs<'_>) {
        let QpInputs {
            tracking,
            limits,
            reference,
            disturbance,
            previous_input,
            plan,
            outputs,
            ..
        } = *inputs;
        let d = self.dims;
        let (m, p, cols) = (d.m, d.p, d.cols());
        let block = self.block;
        let qp = &mut self.qp;
        let g = &self.g_scaled;
        for (k, i, row, gamma, w) in tracked_rows(d, tracking, reference) {
            let error = w - (outputs[(k - 1) * p + i] + disturbance[i]);
            let gr = &g[row * cols..(row + 1) * cols];
            for a in 0..cols {
                let ga = 2.0 * gamma * gr[a];
                qp.linear[a] -= ga * error;
            }
        }
        for l in 0..m {
            let lambda = tracking.move_weight(l) * self.scales[l] * self.scales[l];
            if lambda <= 0.0 {
                continue;
            }
            for j in 0..d.moves {
                let at = j * block;
                let before = if j == 0 {
                    previous_input[l]
                } else {
                    plan[(at - 1) * m + l]
                };
                let b = (plan[at * m + l] - before) / self.scales[l];
                let c = j * m + l;
                qp.linear[c] += 2.0 * lambda * b;
                if j > 0 {
                    qp.linear[c - m] -= 2.0 * lambda * b;
                }
            }
        }
        for l in 0..m {
            let rho = tracking.input_weight(l);
            if rho <= 0.0 {
                continue;
            }
            let s = self.scales[l];
            for k in 0..d.n2 {
                let c = ((k / block).min(d.moves - 1)) * m + l;
                let e = plan[k * m + l] - tracking.input_reference[l];
                qp.linear[c] += 2.0 * rho * s * e;
            }
        }
        for (s, &i) in self.slack_outputs.iter().enumerate() {
            qp.linear[cols + s] = soft_weights(limits, i).1;
        }
    }

    /// The constraint rows: inputs, rates, output bounds, the slacks' signs.
    fn fill_rows(&mut self, inputs: &QpInputs<'_>) {
        let QpInputs {
            bounds,
            disturbance,
            previous_input,
            plan,
            outputs,
            ..
        } = *inputs;
        let d = self.dims;
        let (m, p, cols) = (d.m, d.p, d.cols());
        let block = self.block;
        let ns = self.slack_outputs.len();
        let qp = &mut self.qp;
        let nv = qp.variables;
        let g = &self.g_scaled;
        let mut row = 0;
        for l in 0..m {
            let b = bounds.input[l];
            if b.is_unbounded() {
                continue;
            }
            for j in 0..d.moves {
                let base = plan[j * block * m + l];
                qp.constraints[row * nv + j * m + l] = 1.0;
                qp.lower[row] = (b.low - base) / self.scales[l];
                qp.upper[row] = (b.high - base) / self.scales[l];
                row += 1;
            }
        }
        for l in 0..m {
            let b = bounds.input_rate[l];
            if b.is_unbounded() {
                continue;
            }
            for j in 0..d.moves {
                let at = j * block;
                let before = if j == 0 {
                    previous_input[l]
                } else {
                    plan[(at - 1) * m + l]
                };
                let base_move = plan[at * m + l] - before;
                qp.constraints[row * nv + j * m + l] = 1.0;
                if j > 0 {
                    qp.constraints[row * nv + (j - 1) * m + l] = -1.0;
                }
                qp.lower[row] = (b.low - base_move) / self.scales[l];
                qp.upper[row] = (b.high - base_move) / self.scales[l];
                row += 1;
            }
        }
        debug_assert_eq!(row, self.first_output_row);
        for &(k, i, side, s) in &self.output_rows {
            let b = bounds.output[i];
            let gr = (k - d.n1) * p + i;
            let predicted = outputs[(k - 1) * p + i] + disturbance[i];
            qp.constraints[row * nv..row * nv + cols]
                .copy_from_slice(&g[gr * cols..(gr + 1) * cols]);
            if s != HARD {
                qp.constraints[row * nv + cols + s] = side;
            }
            if side > 0.0 {
                qp.lower[row] = b.low - predicted;
            } else {
                qp.upper[row] = b.high - predicted;
            }
            row += 1;
        }
        for s in 0..ns {
            qp.constraints[row * nv + cols + s] = 1.0;
            qp.lower[row] = 0.0;
            row += 1;
        }
        debug_assert_eq!(row, qp.rows);
    }
}

/// The tracked rows of `G`: `(k, output i, row, γ (with the terminal weight at N2), w)` for
/// every sample of the cost and every output with a reference and a positive weight, in the
/// order the objective sums them.
fn tracked_rows<'a>(
    d: PredictionDims,
    tracking: &'a Tracking,
    reference: &'a [f64],
) -> impl Iterator<Item = (usize, usize, usize, f64, f64)> + 'a {
    (d.n1..=d.n2).flat_map(move |k| {
        (0..d.p).filter_map(move |i| {
            let w = reference.get(i).copied().unwrap_or(f64::NAN);
            let mut gamma = tracking.output_weight(i);
            if k == d.n2 {
                gamma += tracking.terminal_weight(i);
            }
            (w.is_finite() && gamma > 0.0).then_some((k, i, (k - d.n1) * d.p + i, gamma, w))
        })
    })
}

/// The soft bound's `(quadratic, linear)` weights of output `i`.
fn soft_weights(limits: &[OutputLimit], i: usize) -> (f64, f64) {
    match limits.get(i).copied().unwrap_or_default() {
        OutputLimit::Soft { quadratic, linear } => (quadratic, linear),
        OutputLimit::Hard => unreachable_soft(),
    }
}

/// Slack outputs are soft by construction.
#[inline]
fn unreachable_soft() -> (f64, f64) {
    (
        crate::problem::DEFAULT_SOFT_QUADRATIC,
        crate::problem::DEFAULT_SOFT_LINEAR,
    )
}
