//! The control problem: bounds on inputs, input moves and outputs; goals and their priorities;
//! the tracking cost.

mod bounds;
mod cost;
mod goal;
mod priority;

pub use bounds::{Bounds, Interval};
pub use cost::TrackingCost;
pub use goal::{ExtremumSense, Goal, GoalKind, GoalSignal, HorizonView, Setpoint, fitness};
pub use priority::{
    InLevelRule, Priorities, PriorityLevel, WeightedGoal, combined_fitness, is_met, level_fitness,
};
