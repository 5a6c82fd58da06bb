//! Controllers: the common trait, the simple ones (hold, open-loop schedule), the
//! prioritised GA-based NMPC ([`LmgaController`]), nonlinear EPSAC ([`EpsacController`]) and
//! standard single-shooting NMPC with an SQP solver ([`NmpcController`]).

pub(crate) mod controller;
pub mod epsac;
mod hold;
pub mod lmga;
pub mod nmpc;
mod schedule;
pub(crate) mod settings_data;
mod tracking_settings;
mod tracking_setup;

pub use controller::{ControlOutput, ControlStatus, Controller, Observation};
pub use epsac::{EpsacController, EpsacSettings, SensitivityMethod};
pub use hold::HoldController;
pub use lmga::{LmgaController, LmgaSettings};
pub use nmpc::{HessianApproximation, NmpcController, NmpcSettings};
pub use schedule::ScheduleController;
pub use tracking_settings::TrackingQpSettings;
