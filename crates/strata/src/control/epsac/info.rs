//! What one EPSAC sample reports.

/// The info of one EPSAC sample, written as the `diag.NAME` columns named below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpsacInfo {
    /// EPSAC iterations used.
    pub iterations: usize,
    /// Whether `Σ(δu/s)² < ε` was reached (`converged`).
    pub converged: bool,
    /// The last iteration's `Σ(δu/s)²` (`final_du2`; NaN before the first QP).
    pub final_du2: f64,
    /// Iterations of the QP solver over the sample (`qp_iterations`).
    pub qp_iterations: usize,
    /// The largest output slack of the last QP (`output_slack`).
    pub output_slack: f64,
    /// The last QP's [`QpStatus::code`](crate::solve::qp::QpStatus::code) (`qp_status`).
    pub qp_status: f64,
    /// The largest [`QpRescue::code`](crate::solve::qp::QpRescue::code) of the sample's QPs
    /// (`qp_rescue`).
    pub qp_rescue: usize,
}

impl EpsacInfo {
    /// The info of a sample before (or without) any iteration.
    pub fn not_solved() -> Self {
        Self {
            iterations: 0,
            converged: false,
            final_du2: f64::NAN,
            qp_iterations: 0,
            output_slack: 0.0,
            qp_status: f64::NAN,
            qp_rescue: 0,
        }
    }

    /// Appends the diagnostics.
    pub fn write(&self, diagnostics: &mut Vec<(&'static str, f64)>) {
        diagnostics.extend_from_slice(&[
            ("converged", f64::from(u8::from(self.converged))),
            ("final_du2", self.final_du2),
            ("qp_iterations", self.qp_iterations as f64),
            ("output_slack", self.output_slack),
            ("qp_status", self.qp_status),
            ("qp_rescue", self.qp_rescue as f64),
        ]);
    }
}
