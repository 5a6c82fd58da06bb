//! Per-step time of every controller on the benchmark problems, the model evaluations behind
//! it and the bare cost of the same model work, measured in closed loop (`strata bench`).
//!
//! The figures are wall-clock times of `Controller::compute_into` in a release build, pooled
//! over repeated closed loops; the bare costs time the model primitives back to back on the
//! controller's own prediction model. Ratios within one report are meaningful; absolute
//! values depend on the machine and its load (recorded in [`Machine`]).

mod cases;
mod machine;
mod measure;
mod report;
mod svg;

pub use cases::{BenchCase, ScalingCase, cases, scaling_cases};
pub use machine::Machine;
pub use measure::{CaseResult, PrimitiveTimes, ScalingPoint, measure_case, measure_scaling};
pub use report::{BenchReport, Target};
pub use svg::bench_svg;
