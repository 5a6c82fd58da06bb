//! Model analysis: steady states, linearisation, step responses.

pub(crate) mod reduce;
mod steady_state;
mod step_response;

pub use steady_state::{NewtonSettings, SteadyState, steady_state};
pub use step_response::{discrete_step_response, zoh_step_response};
