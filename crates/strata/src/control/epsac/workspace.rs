//! Buffers of the EPSAC solver, allocated once per problem size: the base response, `G`,
//! and the shared Gauss–Newton QP ([`TrackingQp`]).

use crate::predict::{MovePlan, PredictionDims, SensitivityBuffers};
use crate::problem::Bounds;
use crate::solve::TrackingQp;

/// Reusable buffers of one EPSAC solver: the base response, `G`, the QP.
#[derive(Debug, Clone)]
pub struct EpsacWorkspace {
    pub(crate) dims: PredictionDims,
    /// Base states `x(t+k|t)`, `k = 0..N2`.
    pub(crate) states: Vec<f64>,
    /// Base outputs `y_base(t+k|t)`, `k = 1..N2` (without the disturbance).
    pub(crate) outputs: Vec<f64>,
    /// `G` (row-major, input units).
    pub(crate) g: Vec<f64>,
    pub(crate) buffers: SensitivityBuffers,
    /// Perturbation sizes per input.
    pub(crate) steps: Vec<f64>,
    /// The QP of one iteration.
    pub(crate) tracking: TrackingQp,
}

impl EpsacWorkspace {
    pub(crate) fn new(
        plan: &MovePlan,
        dims: PredictionDims,
        scales: Vec<f64>,
        bounds: &Bounds,
    ) -> Self {
        Self {
            dims,
            states: vec![0.0; (dims.n2 + 1) * dims.n],
            outputs: vec![0.0; dims.n2 * dims.p],
            g: vec![0.0; dims.rows() * dims.cols()],
            buffers: SensitivityBuffers::new(dims),
            steps: vec![0.0; dims.m],
            tracking: TrackingQp::new(plan, dims, scales, bounds),
        }
    }

    /// `G` of the last iteration (row-major, input units).
    pub fn g(&self) -> &[f64] {
        &self.g
    }
}
