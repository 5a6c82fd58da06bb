//! Numerical solvers used by the controllers: the quadratic-programming layer and the
//! Gauss–Newton QP of the tracking objective shared by EPSAC and NMPC.

pub mod qp;
mod termination;
mod tracking_qp;

pub use termination::Termination;
pub use tracking_qp::{QpInputs, TrackingQp, input_scales};
