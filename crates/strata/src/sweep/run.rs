//! Running the variants of a sweep in parallel, and the measures of each run.

use rayon::prelude::*;

use super::Sweep;
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::{EventAction, RunComparison, Trajectory, comparison_weights};

/// The offset of one output at the last sample before one event (or the end of the run).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentOffset {
    /// Output name.
    pub output: String,
    /// End of the segment, s (an event time or the end of the run).
    pub end: f64,
    /// `|x − w|` at the last sample before `end`: the plant's true value when the output is
    /// also a state (the CSTR's c_B), the measured output otherwise.
    pub offset: f64,
    /// The tolerance of `[sweep] tolerance` (NaN: none).
    pub tolerance: f64,
}

/// The result of one variant.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRun {
    /// Variant index.
    pub index: usize,
    /// The swept values, `(label, value)`.
    pub values: Vec<(String, String)>,
    /// Offsets of every output with a reference, before each event and at the end.
    pub offsets: Vec<SegmentOffset>,
    /// Whether the run finished and every offset with a tolerance is within it.
    pub passed: bool,
    /// `Σ |w − y|·Ts` per output with a reference.
    pub iae: Vec<(String, f64)>,
    /// Samples outside any bound.
    pub violations: usize,
    /// Steps per controller status.
    pub statuses: Vec<(&'static str, usize)>,
    /// Controller time per step, µs: median and largest.
    pub step_time_us: (f64, f64),
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
    /// The recorded trajectory (for the overlay figure).
    pub trajectory: Trajectory,
}

impl SweepRun {
    /// The largest offset of `output` over its segments (NaN when it has none).
    pub fn worst_offset(&self, output: &str) -> f64 {
        self.offsets
            .iter()
            .filter(|o| o.output == output)
            .map(|o| o.offset)
            .fold(f64::NAN, f64::max)
    }
}

/// Runs variant `index` of `sweep`.
pub fn run_variant(sweep: &Sweep, index: usize) -> Result<SweepRun, ScenarioError> {
    let variant = sweep.variant(index)?;
    let mut built = Scenario::from_toml_str(&variant.text, sweep.file())?.build()?;
    let outcome = built.run(&mut |_, _| {});
    Ok(measure(
        sweep,
        variant,
        &built,
        outcome.trajectory,
        outcome.error.map(|e| e.to_string()),
    ))
}

/// The measures of variant `index` from a run made elsewhere: the text of the
/// `trajectory.csv` that `strata run` wrote for the variant's scenario file, and the error
/// its `summary.json` reports, if any (`strata sweep --collect`).
pub fn collect_variant(
    sweep: &Sweep,
    index: usize,
    trajectory_csv: &str,
    error: Option<String>,
) -> Result<SweepRun, String> {
    let variant = sweep.variant(index).map_err(|e| e.to_string())?;
    let built = Scenario::from_toml_str(&variant.text, sweep.file())
        .and_then(|s| s.build())
        .map_err(|e| e.to_string())?;
    let trajectory = crate::io::read_trajectory_csv(
        trajectory_csv,
        built.simulation.plant().info(),
        built.simulation.plant().sample_time(),
        built.simulation.initial_input(),
    )
    .map_err(|e| format!("trajectory.csv, {e}"))?;
    let complete = trajectory.len() == built.simulation.steps();
    let error = error.or_else(|| {
        (!complete).then(|| {
            format!(
                "{} of {} samples recorded",
                trajectory.len(),
                built.simulation.steps()
            )
        })
    });
    Ok(measure(sweep, variant, &built, trajectory, error))
}

fn measure(
    sweep: &Sweep,
    variant: super::Variant,
    built: &crate::scenario::BuiltScenario,
    trajectory: Trajectory,
    error: Option<String>,
) -> SweepRun {
    let index = variant.index;
    let t = &trajectory;
    let info = &t.info;
    let mut ends: Vec<f64> = built
        .simulation
        .events()
        .iter()
        .filter(|e| e.time > 0.0)
        .filter(|e| {
            matches!(
                e.action,
                EventAction::SetReference { .. } | EventAction::SetPlantParameter { .. }
            )
        })
        .map(|e| e.time)
        .collect();
    // Events at or after the end of the run end no segment.
    let run_end = built.simulation.steps() as f64 * t.sample_time;
    ends.retain(|&e| e < run_end - 1e-9);
    ends.push(run_end);
    ends.sort_by(f64::total_cmp);
    ends.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let referenced: Vec<usize> = (0..info.output_dim())
        .filter(|&i| t.steps.iter().any(|s| s.reference[i].is_finite()))
        .collect();
    let mut offsets = Vec::new();
    for &i in &referenced {
        let name = &info.outputs[i].name;
        let state = info.state_index(name);
        let tolerance = sweep
            .tolerance()
            .iter()
            .find(|(n, _)| n == name)
            .map_or(f64::NAN, |(_, v)| *v);
        let mut start = 0.0;
        for &end in &ends {
            let last = t
                .steps
                .iter()
                .rev()
                .find(|s| s.time < end - 1e-9 && s.time >= start - 1e-9);
            let offset = last.map_or(f64::NAN, |s| {
                let value = state.map_or(s.outputs[i], |j| s.state[j]);
                (value - s.reference[i]).abs()
            });
            offsets.push(SegmentOffset {
                output: name.clone(),
                end,
                offset,
                tolerance,
            });
            start = end;
        }
    }
    let passed = error.is_none()
        && offsets
            .iter()
            .filter(|o| o.tolerance.is_finite())
            .all(|o| o.offset <= o.tolerance);
    let (gamma, lambda) = comparison_weights(
        built.problem.as_ref().map(|p| &p.objective),
        info.output_dim(),
        info.input_dim(),
    );
    let measures = RunComparison::of(t, &built.bounds, &gamma, &lambda);
    let iae = referenced
        .iter()
        .map(|&i| (info.outputs[i].name.clone(), measures.iae[i]))
        .collect();
    SweepRun {
        index,
        values: variant.values,
        offsets,
        passed,
        iae,
        violations: measures.violations,
        statuses: measures.statuses,
        step_time_us: (measures.step_time_us.0, measures.step_time_us.2),
        error,
        trajectory,
    }
}

/// Runs the variants `indices` of `sweep` on `threads` threads (0: one per core) and returns
/// them in the order of `indices`; `done(run)` is called as each finishes (from any thread).
/// Each run depends only on its variant, so the results do not depend on `threads`.
pub fn run_sweep(
    sweep: &Sweep,
    indices: &[usize],
    threads: usize,
    done: &(dyn Fn(&SweepRun) + Sync),
) -> Result<Vec<SweepRun>, ScenarioError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            ScenarioError::invalid(
                "threads",
                e.to_string(),
                "a number of threads the system allows",
            )
        })?;
    pool.install(|| {
        indices
            .par_iter()
            .map(|&i| {
                let run = run_variant(sweep, i)?;
                done(&run);
                Ok(run)
            })
            .collect()
    })
}
