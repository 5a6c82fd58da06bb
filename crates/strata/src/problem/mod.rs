//! The control problem: bounds on inputs, input moves and outputs.

mod bounds;

pub use bounds::{Bounds, Interval};
