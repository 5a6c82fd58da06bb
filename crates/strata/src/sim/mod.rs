//! Closed-loop simulation: scenario events, the runner, the recorded trajectory and metrics.

mod comparison;
mod event;
mod metrics;
mod noise;
mod reduced;
mod runner;
mod trajectory;
mod unsolved;

pub use comparison::{RunComparison, comparison_weights};
pub use event::{Event, EventAction};
pub use metrics::{LevelAccount, Summary, SummaryBuilder, TimingStats, Violation, percentile};
pub use noise::MeasurementNoise;
pub use reduced::{KEPT_WHOLE, ReducedTrajectory};
pub use runner::{SimOutcome, Simulation, StepSink, StreamedRun};
pub use trajectory::{StepRecord, Trajectory};
pub use unsolved::{UnsolvedSteps, counts_as_solved};
