//! Numerical solvers used by the controllers: the quadratic-programming layer and the
//! Gauss–Newton QP of the tracking objective shared by EPSAC and NMPC.

mod lexicographic;
pub mod qp;
mod termination;
mod tracking_qp;

pub use lexicographic::{
    LEXICOGRAPHIC_REGULARISATION, LevelOutcome, LevelSolver, LexicographicProblem,
    LexicographicSolution, LexicographicSolver, LexicographicStatus, PriorityTolerance,
};
pub use termination::Termination;
pub use tracking_qp::{QpInputs, TrackingQp, input_scales};
