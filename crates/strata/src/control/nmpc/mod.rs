//! Standard NMPC of the study (SPEC B.2): single shooting — the model equations hold at every
//! iterate — with exact gradients by a discrete adjoint and a sequential-quadratic-programming
//! solver (Gauss–Newton or damped BFGS Hessian, merit-function line search), on the same
//! [`ControlProblem`](crate::problem::ControlProblem) as EPSAC.

mod bfgs;
mod controller;
mod merit;
mod panoc;
mod settings;

pub use controller::NmpcController;
pub use settings::{HessianApproximation, NlpSolver, NmpcSettings};
