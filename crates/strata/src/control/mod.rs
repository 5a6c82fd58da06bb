//! Controllers: the common trait, the simple ones (hold, open-loop schedule), the
//! prioritised GA-based NMPC ([`LmgaController`]) and nonlinear EPSAC
//! ([`EpsacController`]).

pub(crate) mod controller;
pub mod epsac;
mod hold;
pub mod lmga;
mod schedule;

pub use controller::{ControlOutput, ControlStatus, Controller, Observation};
pub use epsac::{EpsacController, EpsacSettings, SensitivityMethod};
pub use hold::HoldController;
pub use lmga::{LmgaController, LmgaSettings};
pub use schedule::ScheduleController;
