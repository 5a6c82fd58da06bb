//! Standard NMPC of the study (SPEC B.2): single shooting — the model equations hold at every
//! iterate — with exact gradients by a discrete adjoint and a sequential-quadratic-programming
//! solver (Gauss–Newton or damped BFGS Hessian, merit-function line search), on the same
//! [`ControlProblem`](crate::problem::ControlProblem) as EPSAC.

mod bfgs;
mod controller;
mod info;
mod merit;
mod panoc;
mod panoc_solver;
mod proximal;
mod settings;
mod sqp;

pub use controller::{NmpcController, NmpcSolver};
pub use info::NmpcInfo;
pub use panoc_solver::PanocSolver;
pub use settings::{HessianApproximation, NlpSolver, NmpcSettings, StepTest};
pub use sqp::SqpSolver;
