//! Controllers: the common trait, the simple ones (hold, open-loop schedule), the
//! prioritised GA-based NMPC ([`LmgaController`]), nonlinear EPSAC ([`EpsacController`]) and
//! standard single-shooting NMPC with an SQP solver ([`NmpcController`]).

pub(crate) mod controller;
pub mod epsac;
mod hold;
mod levels;
pub mod lmga;
pub mod nmpc;
mod predictive;
pub(crate) mod preparation;
mod schedule;
pub(crate) mod settings_data;
pub mod step_solver;
mod tracking_settings;
mod tracking_setup;

pub use controller::{ControlOutput, ControlStatus, Controller, Observation};
pub use epsac::{EpsacController, EpsacInfo, EpsacSettings, EpsacSolver, SensitivityMethod};
pub use hold::HoldController;
pub(crate) use levels::LEVEL_COLUMNS;
pub use levels::{PriorityLevels, REPORTED_LEVELS};
pub use lmga::{LmgaController, LmgaSettings};
pub use nmpc::{HessianApproximation, NmpcController, NmpcSettings};
pub use predictive::PredictiveController;
pub use schedule::ScheduleController;
pub use step_solver::{Fallback, PrepareContext, StepContext, StepOutcome, StepSolver};
pub use tracking_settings::TrackingQpSettings;
