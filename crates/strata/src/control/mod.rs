//! Controllers: the common trait and the simple ones (hold, open-loop schedule), nonlinear
//! EPSAC.

mod controller;
pub mod epsac;
mod hold;
mod schedule;

pub use controller::{ControlOutput, ControlStatus, Controller, Observation};
pub use epsac::{EpsacController, EpsacSettings, SensitivityMethod};
pub use hold::HoldController;
pub use schedule::ScheduleController;
