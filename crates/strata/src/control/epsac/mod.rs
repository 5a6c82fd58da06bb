//! Nonlinear EPSAC (extended prediction self-adaptive control) with on-line linearisation:
//! settings, workspace, the `G` construction and the controller.

mod controller;
mod response;
mod settings;
mod workspace;

pub use controller::EpsacController;
pub use response::prediction_matrix;
pub use settings::{EpsacSettings, SensitivityMethod};
pub use workspace::EpsacWorkspace;
