//! The preparation phase shared by the solvers that split a sample around the measurement
//! (NMPC's real-time iteration, EPSAC with one iteration per sample): what the preparation
//! linearised about, and the test that it still holds when the measurement has arrived.

use super::step_solver::{PrepareContext, StepContext};
use crate::predict::{MovePlan, RecedingPlan};
use crate::problem::{OutputLimit, Tracking};
use crate::solve::qp::QpSolver;
use crate::solve::{QpInputs, TrackingQp};

/// The parts of the next sample's QP a preparation assembles besides its own state and plan.
pub(crate) struct QpParts<'a> {
    pub tracking: &'a Tracking,
    pub limits: &'a [OutputLimit],
    /// Relative diagonal shift of the move block of `H`.
    pub regularisation: f64,
    /// The base outputs along the prepared plan, from the predicted state.
    pub outputs: &'a [f64],
    /// `G` about them.
    pub g: &'a [f64],
}

/// What a preparation left for the next feedback.
#[derive(Debug, Clone, Default)]
pub(crate) struct Preparation {
    /// Whether the solver holds a preparation not yet used.
    ready: bool,
    /// The predicted state `x̂(k+1|k) = f(x̂(k), u(k))` the preparation linearised about.
    pub state: Vec<f64>,
    /// The shifted plan it linearised about.
    pub plan: Vec<f64>,
    /// The model's revision at the preparation.
    revision: u64,
    /// The input the preparation took as applied, `u(t−1)` of the next sample (its rate rows
    /// and its predicted state start from it).
    applied: Vec<f64>,
    /// The references of the last feedback (they assemble the prepared QP; the feedback
    /// refills the terms they enter).
    pub reference: Vec<f64>,
}

/// How the feedback may use a preparation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Prepared {
    /// None holds: linearise at the estimate.
    No,
    /// It holds, and the estimate is the predicted state bit for bit.
    AtTheEstimate,
    /// It holds for the plan and the model, but the estimate differs from the prediction (an
    /// EKF's correction): the base response must be rolled out again from the estimate.
    OtherState,
}

/// Bitwise equality of two vectors (a prediction is reused only when it is exact).
pub(crate) fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl Preparation {
    /// Buffers for `n` states, a plan of `len` values, `p` outputs and `m` inputs.
    pub fn new(n: usize, len: usize, p: usize, m: usize) -> Self {
        Self {
            ready: false,
            state: vec![0.0; n],
            plan: vec![0.0; len],
            revision: 0,
            applied: Vec::with_capacity(m),
            reference: vec![f64::NAN; p],
        }
    }

    /// Marks the preparation as used up (a skipped or failed sample outdates it).
    pub fn discard(&mut self) {
        self.ready = false;
    }

    /// Starts a preparation: the predicted state and the shifted plan of the next sample;
    /// false when the prediction is not finite.
    pub fn begin(&mut self, context: &PrepareContext<'_>, move_plan: &MovePlan) -> bool {
        self.ready = false;
        let problem = context.problem;
        problem
            .model
            .step(context.state, context.applied, &mut self.state);
        self.applied.clear();
        self.applied.extend_from_slice(context.applied);
        context
            .plan
            .shifted_into(move_plan, &problem.bounds, &mut self.plan);
        self.state.iter().all(|v| v.is_finite())
    }

    /// Ends a preparation whose linearisation succeeded: the next sample's QP assembled about
    /// the prediction (with the last references and this sample's offset: the feedback
    /// refills the terms they enter) and, with the dense backend, factorised; ready at the
    /// model's revision now.
    pub fn finish(
        &mut self,
        context: &PrepareContext<'_>,
        parts: QpParts<'_>,
        tracking_qp: &mut TrackingQp,
        qp: &mut QpSolver,
    ) {
        tracking_qp.assemble(&QpInputs {
            tracking: parts.tracking,
            bounds: &context.problem.bounds,
            limits: parts.limits,
            reference: &self.reference,
            disturbance: context.offset,
            previous_input: context.applied,
            regularisation: parts.regularisation,
            plan: &self.plan,
            outputs: parts.outputs,
            g: parts.g,
        });
        qp.prepare(&tracking_qp.qp);
        self.revision = context.revision;
        self.ready = true;
    }

    /// At the feedback: whether the preparation holds for this sample (the same shifted plan
    /// and applied input bit for bit — another input than the answer may have been applied,
    /// and the rate rows start from it —, the model's runtime parameters unchanged) and how;
    /// it is used up either way, and this sample's references are kept for the next
    /// preparation.
    pub fn take(&mut self, context: &StepContext<'_>, receding: &RecedingPlan) -> Prepared {
        let holds = self.ready
            && self.revision == context.revision
            && same_bits(&self.applied, context.observation.previous_input)
            && same_bits(&self.plan, &receding.plan);
        self.ready = false;
        self.reference.clear();
        self.reference
            .extend_from_slice(context.observation.reference);
        match (holds, same_bits(&self.state, context.state)) {
            (false, _) => Prepared::No,
            (true, true) => Prepared::AtTheEstimate,
            (true, false) => Prepared::OtherState,
        }
    }
}
