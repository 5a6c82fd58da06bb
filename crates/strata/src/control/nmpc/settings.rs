//! Settings of the NMPC controller: the algorithm's knobs only.

use serde::Deserialize;

use crate::solve::{LevelSolver, PriorityTolerance};

use crate::control::TrackingQpSettings;
use crate::control::settings_data::as_u64;
use crate::error::ControlError;
use crate::model::ModelInfo;
use crate::predict::GradientMethod;
use crate::problem::Bounds;

/// The Hessian of the SQP subproblems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum HessianApproximation {
    /// Fletcher and Xu's hybrid: Gauss–Newton while it makes fast progress; after an
    /// accepted step that lowered the merit by less than
    /// [`hybrid_switch`](NmpcSettings::hybrid_switch) of it and was longer than
    /// [`hybrid_rate`](NmpcSettings::hybrid_rate) of the step before (the residuals do not
    /// vanish at the optimum: model mismatch, disturbances, an unreachable reference, where
    /// Gauss–Newton converges only linearly or zigzags), damped BFGS updates from the exact gradients,
    /// started from that iterate's Gauss–Newton Hessian; back to Gauss–Newton after a fast
    /// step, or when the line search had to shorten a BFGS step.
    #[default]
    Hybrid,
    /// `2·GᵀΓG` (+ the move and input terms) from the output sensitivities: exact for the
    /// quadratic objective up to the second derivatives of the model (the study's).
    GaussNewton,
    /// Damped (Powell) BFGS updates from the exact gradients, started from the Gauss–Newton
    /// Hessian at each sample.
    Bfgs,
}

impl HessianApproximation {
    /// `hybrid`, `gauss_newton` or `bfgs`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Hybrid => "hybrid",
            Self::GaussNewton => "gauss_newton",
            Self::Bfgs => "bfgs",
        }
    }

    /// Parses [`as_str`](Self::as_str) names.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Hybrid, Self::GaussNewton, Self::Bfgs]
            .into_iter()
            .find(|h| h.as_str() == name)
    }
}

/// When the SQP's step counts as converged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum StepTest {
    /// The step just taken, or the estimated distance of the new iterate to the solution,
    /// is below the tolerance. The estimate is `θ/(1−θ)·‖Δ_k‖` with the contraction
    /// `θ = ‖Δ_k‖/‖Δ_{k−1}‖ < 1` of two successive full steps: the stopping test of the
    /// simplified Newton iteration (Hairer and Wanner, *Solving ODEs II*, IV.8), which holds
    /// for a linearly converging iteration such as Gauss–Newton at an optimum of nonzero
    /// residual. It saves the last QP, whose step only confirms what the two before it
    /// foretold.
    #[default]
    Contraction,
    /// The step just taken is below the tolerance (the new iterate is then about `θ` times
    /// the tolerance from the solution).
    Step,
}

impl StepTest {
    /// `contraction` or `step`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Contraction => "contraction",
            Self::Step => "step",
        }
    }

    /// Parses [`as_str`](Self::as_str) names.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Contraction, Self::Step]
            .into_iter()
            .find(|t| t.as_str() == name)
    }
}

/// The solver of the single-shooting problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NlpSolver {
    /// The project's SQP (Gauss–Newton or BFGS QPs, merit line search).
    #[default]
    Sqp,
    /// PANOC of Optimization Engine on the same cost and exact gradient, inside its augmented
    /// Lagrangian when there are rate or output bounds, for cross-checks.
    Panoc,
    /// The real-time iteration: one Gauss–Newton QP per sample and its full step, from the
    /// plan of the previous sample shifted, linearised in a preparation phase before the
    /// measurement arrives ([`Controller::prepare`](crate::control::Controller::prepare)) and
    /// finished in the feedback phase (`docs/nmpc.md`).
    Rti,
}

impl NlpSolver {
    /// `sqp`, `panoc` or `rti`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Sqp => "sqp",
            Self::Panoc => "panoc",
            Self::Rti => "rti",
        }
    }

    /// Parses [`as_str`](Self::as_str) names.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Sqp, Self::Panoc, Self::Rti]
            .into_iter()
            .find(|s| s.as_str() == name)
    }
}

/// Settings of [`NmpcController`](super::NmpcController), as data: every field optional in a
/// file (`#[serde(default)]`, the values below), an unknown key refused. The
/// [`tracking`](Self::tracking) settings are written beside these keys in the same flat table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NmpcSettings {
    /// How the gradient is computed (default the discrete adjoint).
    pub gradient: GradientMethod,
    /// The Hessian of the QP subproblems (default the hybrid: Gauss–Newton, BFGS from it
    /// where Gauss–Newton is slow).
    pub hessian: HessianApproximation,
    /// With `hessian = "hybrid"`: BFGS after an accepted step that lowered the merit by less
    /// than this fraction of it (Fletcher and Xu's `ε`; default 0.2; in (0, 1)) …
    pub hybrid_switch: f64,
    /// … and was longer than this fraction of the step before (Gauss–Newton whose steps
    /// shrink faster is converging well, and keeps them; default 0.5; in [0, 1), 0: the
    /// reduction test alone).
    pub hybrid_rate: f64,
    /// The proximal term `½ρ·Σ_q Σ_l ((u_l(k_q) − a_l(k_q))/s_l)²` added to each sample's
    /// objective, with `a` the plan the sample starts from (the previous plan, shifted) and
    /// `ρ` this weight times the largest diagonal entry of the moves' block of the first QP's
    /// Hessian. Where the tracking objective barely tells plans apart (λ = 0 with more
    /// inputs than tracked outputs: a valley of near-optimal plans), the SQP then returns the
    /// plan nearest the previous one instead of sliding along the valley; the price is a bias
    /// of the optimum of the order of this weight. Absent (the default): `1e-6` when some
    /// input's move weight is 0, else 0. 0 turns it off (the study's objective).
    pub proximal_weight: Option<f64>,
    /// Cap on SQP iterations per sample.
    pub max_iterations: usize,
    /// The SQP stops when the largest scaled step `|δu_l/s_l|` is below this (the QP step is
    /// zero at a KKT point of the problem; where the optima form a manifold — λ = 0 with more
    /// inputs than tracked outputs — the proximal term of
    /// [`proximal_weight`](Self::proximal_weight) makes the optimum unique).
    pub tolerance: f64,
    /// What is held to [`tolerance`](Self::tolerance): the step just taken, or the
    /// estimated distance of the new iterate to the solution from the contraction of the
    /// last two full steps (the default, [`StepTest::Contraction`]).
    pub step_test: StepTest,
    /// The SQP also stops when the KKT residual `‖∇J + Aᵀλ‖∞` (the Lagrangian's gradient in
    /// the scaled moves) is at most this. Where the last QP took a full step and its rows are
    /// all rows of the moves alone (input and rate bounds), the new iterate is feasible and
    /// complementary with that QP's multipliers `λ`, and the residual is evaluated before the
    /// iterate's QP, which is then not solved (acados' order); otherwise it is the residual
    /// `‖H·Ũ‖∞` the iterate's QP reports, after that iteration's step. Where the Gauss–Newton
    /// Hessian is nearly singular (λ = 0 with more inputs than tracked outputs) the step along
    /// the weak directions converges slowly while the gradient is already at rounding level;
    /// this test stops there (none: only the step test, the default).
    pub kkt_tolerance: Option<f64>,
    /// Sufficient-decrease constant of the Armijo line search on the merit function.
    pub armijo: f64,
    /// Smallest step length tried by the line search before it gives up.
    pub min_step: f64,
    /// The NLP solver (default the SQP).
    pub nlp_solver: NlpSolver,
    /// Iteration cap of PANOC per sample (its iterations are much cheaper than SQP's; with
    /// rate or output bounds, the cap on the inner iterations of all ALM rounds together).
    pub panoc_max_iterations: usize,
    /// With rate or output bounds: the ALM stops when the constraint rows (each scaled by its
    /// input's or output's scale) are met to this (Optimization Engine's δ).
    pub panoc_constraint_tolerance: f64,
    /// With rate or output bounds: cap on the ALM's outer iterations (penalty and multiplier
    /// updates) per sample.
    pub panoc_max_outer_iterations: usize,
    /// With prioritised goals: how much a lower level may cost a higher one's optimum in each
    /// hierarchical Gauss–Newton step, and what the lexicographic line search treats as no
    /// change (`priority_tolerance = { relative = 1e-6, absolute = 1e-6 }`), see
    /// [`PriorityTolerance`].
    pub priority_tolerance: PriorityTolerance,
    /// With prioritised goals: how each level of a Gauss–Newton step is minimised
    /// (`level_solver = "automatic"`: exactly over one decision where the plan has one, by its
    /// QP otherwise; `"qp"`: always the QP), see [`LevelSolver`].
    pub level_solver: LevelSolver,
    /// The tracking QP's regularisation, input scales, backend and time budget (shared with
    /// EPSAC; the QP is the SQP's subproblem).
    #[serde(skip)]
    pub tracking: TrackingQpSettings,
}

impl Default for NmpcSettings {
    fn default() -> Self {
        Self {
            gradient: GradientMethod::Adjoint,
            hessian: HessianApproximation::Hybrid,
            hybrid_switch: 0.2,
            hybrid_rate: 0.5,
            proximal_weight: None,
            max_iterations: 50,
            tolerance: 1e-6,
            step_test: StepTest::Contraction,
            kkt_tolerance: None,
            armijo: 1e-4,
            min_step: 1e-6,
            nlp_solver: NlpSolver::Sqp,
            panoc_max_iterations: 2000,
            panoc_constraint_tolerance: 1e-6,
            panoc_max_outer_iterations: 20,
            priority_tolerance: PriorityTolerance::default(),
            level_solver: LevelSolver::Automatic,
            tracking: TrackingQpSettings::default(),
        }
    }
}

impl NmpcSettings {
    /// Every problem of these settings for a model with `info`, in the order of the fields.
    pub fn problems(&self, info: &ModelInfo) -> Vec<ControlError> {
        let mut problems = Vec::new();
        if self.max_iterations < 1 {
            problems.push(ControlError::invalid(
                "max_iterations",
                self.max_iterations,
                "an integer ≥ 1",
            ));
        }
        for (field, v) in [
            ("tolerance", self.tolerance),
            ("min_step", self.min_step),
            (
                "panoc_constraint_tolerance",
                self.panoc_constraint_tolerance,
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                problems.push(ControlError::invalid(field, v, "a finite number > 0"));
            }
        }
        for (field, v) in [
            ("panoc_max_iterations", self.panoc_max_iterations),
            (
                "panoc_max_outer_iterations",
                self.panoc_max_outer_iterations,
            ),
        ] {
            if v < 1 {
                problems.push(ControlError::invalid(field, v, "an integer ≥ 1"));
            }
        }
        if !(self.armijo.is_finite() && self.armijo > 0.0 && self.armijo < 0.5) {
            problems.push(ControlError::invalid(
                "armijo",
                self.armijo,
                "a number in (0, 0.5)",
            ));
        }
        if self.min_step >= 1.0 {
            problems.push(ControlError::invalid(
                "min_step",
                self.min_step,
                "a number in (0, 1)",
            ));
        }
        if !(self.hybrid_switch.is_finite() && self.hybrid_switch > 0.0 && self.hybrid_switch < 1.0)
        {
            problems.push(ControlError::invalid(
                "hybrid_switch",
                self.hybrid_switch,
                "a number in (0, 1)",
            ));
        }
        if !(self.hybrid_rate.is_finite() && self.hybrid_rate >= 0.0 && self.hybrid_rate < 1.0) {
            problems.push(ControlError::invalid(
                "hybrid_rate",
                self.hybrid_rate,
                "a number in [0, 1)",
            ));
        }
        if let Some(w) = self.proximal_weight
            && !(w.is_finite() && w >= 0.0)
        {
            problems.push(ControlError::invalid(
                "proximal_weight",
                w,
                "a finite number ≥ 0 (0: no proximal term; absent: 1e-6 when some input's \
                 move weight is 0, else 0)",
            ));
        }
        if let Some(t) = self.kkt_tolerance
            && !(t.is_finite() && t > 0.0)
        {
            problems.push(ControlError::invalid(
                "kkt_tolerance",
                t,
                "a finite number > 0 (absent: no stationarity test)",
            ));
        }
        problems.extend(self.priority_tolerance.problems("priority_tolerance"));
        problems.extend(self.tracking.problems(info));
        problems
    }

    /// Checks every field against the model's dimensions; the error holds every problem.
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ControlError> {
        ControlError::from_problems(self.problems(info))
    }

    /// The proximal weight in use with these move weights (`proximal_weight`, or its default).
    pub fn proximal_weight_for(&self, move_weights: &[f64]) -> f64 {
        self.proximal_weight
            .unwrap_or(if move_weights.contains(&0.0) {
                1e-6
            } else {
                0.0
            })
    }

    /// The input scales `s_i` in use with these bounds.
    pub fn input_scales(&self, bounds: &Bounds) -> Vec<f64> {
        self.tracking.input_scales(bounds)
    }

    /// Model predictions per step, for the work estimate of a run (`decisions` decisions in
    /// the plan). The SQP: per iteration one rollout, the gradient sweep and one response per
    /// decision for the Gauss–Newton Hessian. PANOC: per iteration a cost and its gradient (a
    /// rollout and the adjoint sweep), [`panoc_max_iterations`](Self::panoc_max_iterations)
    /// in all.
    pub fn work_estimate(&self, decisions: usize) -> u64 {
        match self.nlp_solver {
            NlpSolver::Sqp => {
                as_u64(self.max_iterations).saturating_mul(as_u64(decisions).saturating_add(2))
            }
            NlpSolver::Panoc => as_u64(self.panoc_max_iterations).saturating_mul(2),
            NlpSolver::Rti => as_u64(decisions).saturating_add(2),
        }
    }
}
