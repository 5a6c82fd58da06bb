//! What one NMPC sample reports.

/// The info of one NMPC sample (the SQP, or PANOC where noted), written as the `diag.NAME`
/// columns named below. Every value is NaN when the sample was not solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NmpcInfo {
    /// The largest scaled step `max |Ũ|` of the last QP — the SQP's convergence measure; for
    /// PANOC the fixed-point residual `γ·‖fpr‖`. Written as the `kkt` column (its name in
    /// earlier output files).
    pub largest_scaled_step: f64,
    /// The stationarity residual of the last QP, `‖H·Ũ‖∞` in the scaled moves: at the QP's
    /// solution `H·Ũ + f + Aᵀλ = 0`, so this is `‖∇J + Aᵀλ‖∞`, the Lagrangian's gradient at
    /// the iterate with the QP's multipliers — the first-order (KKT) optimality measure of the
    /// NLP (`stationarity`; NaN for PANOC).
    pub stationarity: f64,
    /// The step length `α` the line search accepted last (`step_length`; NaN for PANOC).
    pub step_length: f64,
    /// Iterations of the QP solver over the sample (`qp_iterations`).
    pub qp_iterations: f64,
    /// The last QP's [`QpStatus::code`](crate::solve::qp::QpStatus::code) (`qp_status`).
    pub qp_status: f64,
    /// Nonzero multipliers of the last QP (`active_constraints`).
    pub active_constraints: f64,
    /// The objective decrease the last QP predicted (`predicted_decrease`).
    pub predicted_decrease: f64,
    /// The objective at the applied iterate (`objective`).
    pub objective: f64,
    /// The merit function at the applied iterate (`merit`).
    pub merit: f64,
    /// The sample's QPs whose Hessian was the hybrid's BFGS matrix (`bfgs_iterations`; 0 for
    /// the other Hessians, NaN for PANOC).
    pub bfgs_iterations: f64,
    /// The largest [`QpRescue::code`](crate::solve::qp::QpRescue::code) of the sample's QPs
    /// (`qp_rescue`).
    pub qp_rescue: f64,
}

impl NmpcInfo {
    /// The info of a sample that was not solved (every value NaN).
    pub fn not_solved() -> Self {
        Self {
            largest_scaled_step: f64::NAN,
            stationarity: f64::NAN,
            step_length: f64::NAN,
            qp_iterations: f64::NAN,
            qp_status: f64::NAN,
            active_constraints: f64::NAN,
            predicted_decrease: f64::NAN,
            objective: f64::NAN,
            merit: f64::NAN,
            bfgs_iterations: f64::NAN,
            qp_rescue: f64::NAN,
        }
    }

    /// The info at the start of a solve: no iterate yet.
    pub(crate) fn started() -> Self {
        Self {
            qp_iterations: 0.0,
            active_constraints: 0.0,
            bfgs_iterations: 0.0,
            qp_rescue: 0.0,
            ..Self::not_solved()
        }
    }

    /// Appends the diagnostics.
    pub fn write(&self, diagnostics: &mut Vec<(&'static str, f64)>) {
        diagnostics.extend_from_slice(&[
            ("kkt", self.largest_scaled_step),
            ("stationarity", self.stationarity),
            ("step_length", self.step_length),
            ("qp_iterations", self.qp_iterations),
            ("qp_status", self.qp_status),
            ("active_constraints", self.active_constraints),
            ("predicted_decrease", self.predicted_decrease),
            ("objective", self.objective),
            ("merit", self.merit),
            ("qp_rescue", self.qp_rescue),
            ("bfgs_iterations", self.bfgs_iterations),
        ]);
    }
}
