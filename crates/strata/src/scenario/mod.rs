//! Scenario files (TOML): a plant, its bounds, a controller, events; parsed, validated and
//! turned into a [`Simulation`](crate::sim::Simulation) and a controller.

mod error;

pub use error::ScenarioError;
