//! The control problem: bounds on inputs, input moves and outputs; the tracking cost.

mod bounds;
mod cost;

pub use bounds::{Bounds, Interval};
pub use cost::TrackingCost;
