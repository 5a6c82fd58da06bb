//! Convex quadratic programs `min ½UᵀHU + fᵀU  s.t.  l ≤ M·U ≤ u`, with two backends behind
//! one type: a dense dual active-set solver (Goldfarb–Idnani) for the small dense QPs of MPC,
//! and the interior-point solver Clarabel for large or badly conditioned ones.

mod active_set;
#[cfg(test)]
mod active_set_tests;
mod clarabel_backend;
mod polish;
mod problem;
mod rescue;
mod solver;

pub use problem::{QpError, QpProblem, QpSettings, QpSolution, QpStatus};
pub use rescue::{QpRescue, RESCUE_REGULARISATIONS, rescuable};
pub use solver::{DENSE_VARIABLE_LIMIT, QpBackend, QpSolver};
