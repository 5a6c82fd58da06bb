//! Nonlinear EPSAC (extended prediction self-adaptive control) with on-line linearisation:
//! settings, workspace and the controller. The base response and `G` come from the shared
//! prediction layer ([`crate::predict`]).

mod controller;
mod info;
mod settings;
mod solver;
mod workspace;

pub use crate::predict::prediction_matrix;
pub use controller::EpsacController;
pub use info::EpsacInfo;
pub use settings::{EpsacSettings, SensitivityMethod};
pub use solver::EpsacSolver;
pub use workspace::EpsacWorkspace;
