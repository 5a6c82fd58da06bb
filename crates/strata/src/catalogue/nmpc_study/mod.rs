//! Standard NMPC against nonlinear EPSAC, the comparison of the study (SPEC B.2-B.6): the
//! robot setpoint, CSTR setpoint changes with two horizons (and the two local minima of the
//! long one), and the CSTR Fig. 2 scenario with Chen et al.'s NMPC settings; one file each.

mod common;
mod cstr_fig2;
mod cstr_setpoint;
mod robot;

pub(super) use cstr_fig2::CSTR_FIG2;
pub(super) use cstr_setpoint::CSTR_SETPOINT;
pub(super) use robot::ROBOT;
pub use robot::first_move_check;
