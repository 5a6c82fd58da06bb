//! Scenario files (TOML): a plant, its bounds, a controller and timed events; parsed,
//! validated and turned into a [`Simulation`](crate::sim::Simulation) and a controller.
//!
//! The format is documented in the README; every file under `scenarios/` is an example.

mod build;
mod context;
pub(crate) mod controllers;
mod error;
mod file;
mod names;
mod plant;

pub use build::{BuiltScenario, Scenario};
pub use context::{BuildContext, BuiltController};
pub use error::ScenarioError;
pub use plant::ScenarioPlant;
