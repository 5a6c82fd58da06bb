//! Controllers: the common trait, the simple ones (hold, open-loop schedule) and the
//! prioritised GA-based NMPC ([`LmgaController`]).

mod controller;
mod hold;
pub mod lmga;
mod schedule;

pub use controller::{ControlOutput, ControlStatus, Controller, Observation};
pub use hold::HoldController;
pub use lmga::{LmgaController, LmgaSettings};
pub use schedule::ScheduleController;
