//! Controllers: the common trait and the simple ones (hold, open-loop schedule).

mod controller;
mod hold;
mod schedule;

pub use controller::{ControlOutput, ControlStatus, Controller, Observation};
pub use hold::HoldController;
pub use schedule::ScheduleController;
