//! The control problem: horizons, bounds on inputs, input moves and outputs (hard or soft),
//! goals and their priorities, the tracking objective, and the [`ControlProblem`] that holds
//! them for every controller.

mod control_problem;
mod goal;
mod horizon;
mod objective;
mod output_limit;
mod priority;
mod residual;

pub use crate::bounds::{Bounds, Interval};
pub use control_problem::ControlProblem;
pub use goal::{ExtremumSense, Goal, GoalKind, GoalSignal, HorizonView, Setpoint, fitness};
pub use horizon::Horizon;
pub use objective::{Objective, Tracking};
pub use output_limit::{DEFAULT_SOFT_LINEAR, DEFAULT_SOFT_QUADRATIC, OutputLimit};
pub use priority::{
    InLevelRule, Priorities, PriorityLevel, WeightedGoal, combined_fitness, is_met, level_fitness,
};
pub use residual::{ResidualBand, ResidualOrder};
