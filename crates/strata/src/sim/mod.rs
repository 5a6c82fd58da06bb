//! Closed-loop simulation: scenario events, the runner, the recorded trajectory and metrics.

mod comparison;
mod event;
mod metrics;
mod noise;
mod runner;
mod trajectory;

pub use comparison::{RunComparison, comparison_weights};
pub use event::{Event, EventAction};
pub use metrics::{Summary, TimingStats, Violation};
pub use noise::MeasurementNoise;
pub use runner::{SimOutcome, Simulation};
pub use trajectory::{StepRecord, Trajectory};
