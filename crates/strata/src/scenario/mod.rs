//! Scenario files (TOML): a plant, the control problem (`[problem]`, `[bounds]`), an estimator,
//! a controller and timed events; parsed, validated and turned into a
//! [`Simulation`](crate::sim::Simulation) and a controller.
//!
//! The format is documented in the README; every file under `scenarios/` is an example.

mod annotations;
mod bounds;
mod build;
mod comparison;
mod context;
pub(crate) mod controllers;
mod equation_plant;
mod error;
mod estimator;
mod file;
pub mod limits;
mod locate;
mod names;
mod pair;
mod plant;
mod problem;
mod tables;

pub use build::{BuiltScenario, Scenario};
pub use comparison::{ComparedRun, Comparison};
pub use context::{BuildContext, BuiltController};
pub use error::ScenarioError;
pub use estimator::ESTIMATOR_KINDS;
pub use plant::ScenarioPlant;
