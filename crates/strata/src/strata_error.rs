//! The library's top-level error: one enum over the errors of every layer, so that a caller
//! running a whole experiment (scenario file, build, simulation) can return one type. It sits
//! above every module it names; `crate::error` below stays free of upper layers.

use thiserror::Error;

use crate::error::{ControlError, ModelError, SimError};
use crate::scenario::ScenarioError;

/// The library's top-level error.
#[derive(Debug, Error)]
pub enum StrataError {
    /// Model layer.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Controller.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// Simulation.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Scenario description.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}
