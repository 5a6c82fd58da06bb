//! The second NLP solver of the NMPC controller: PANOC from Optimization Engine (pure Rust,
//! MIT/Apache) on the same single-shooting problem and the same exact gradient, for
//! cross-checks. Decisions are the scaled input levels of the plan's moves, `z = v/s`, inside
//! the input box. Without rate or output bounds that is the whole problem and PANOC solves it
//! directly. With them, Optimization Engine's augmented Lagrangian (ALM) wraps PANOC: the
//! constraints become `F1(z, σ) ∈ C`, row by row and scaled,
//! - `Δu_l` at the first sample of each move, `(v_q − v_{q−1})/s_l ∈ [Δu_min, Δu_max]/s_l`
//!   (`v_{−1} = u(t−1)`);
//! - a hard output bound, `(y_i(k) + d_i)/w_i ∈ [y_min, y_max]/w_i` at every sample of the cost;
//! - a soft output bound, with one slack `σ_i ≥ 0` per output as in the SQP's QP,
//!   `(y_i(k) + d_i − σ_i)/w_i ≤ y_max/w_i` and `(y_i(k) + d_i + σ_i)/w_i ≥ y_min/w_i`, and
//!   the slack cost `ρ·σ_i² + ρ₁·σ_i` added to the objective; the decision is `√ρ·σ_i`, whose
//!   cost has curvature 2 (PANOC stops on `γ·‖fixed-point residual‖`, and a step `γ` as small
//!   as `1/ρ` would stop it before the levels have moved);
//!
//! with `w_i` the output's scale (the width of its bounds, else the larger finite bound, at
//! least 1). PANOC also evaluates the cost at points outside the input box (only its half steps
//! are projected: the L-BFGS step is not), where a model driven by inputs far beyond their
//! bounds may leave the finite range; there the cost is `OUTSIDE` (1e150) with a zero gradient, so
//! that the line search backs off towards the projected step (Optimization Engine would
//! otherwise abandon the solve). Inside the box, and so at every solution, the cost is the
//! model's. `JF1ᵀ·d` of the output rows is one adjoint sweep over the step Jacobians
//! (`predict::output_gradient_from_jacobians`); a rollout and the Jacobians are kept for the last
//! point, since Optimization Engine asks for the cost, the gradient, `F1` and `JF1ᵀ·d` at the
//! same point in turn. Every solve starts from zero multipliers (a row's multiplier of the
//! previous sample belongs to another instant).

mod evaluation;
mod rows;
mod workspace;

pub(crate) use workspace::{PanocSettings, PanocWorkspace};
