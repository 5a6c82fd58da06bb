//! Summary numbers of a trajectory: final values, controller timing, bound violations.

use std::collections::BTreeMap;

use super::{StepRecord, Trajectory, UnsolvedSteps};
use crate::control::LEVEL_COLUMNS;
use crate::model::ModelInfo;
use crate::problem::{Bounds, Interval};

/// Relative slack when counting bound violations (rounding of a solver that lands exactly on a
/// bound must not count): `|bound|·1e-9`, at least 1e-9.
const VIOLATION_SLACK: f64 = 1e-9;

/// Median, 95th percentile and maximum of the controller's computation time per step, µs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingStats {
    /// Median.
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

/// Number of samples at which one bound was violated, and by how much at most.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Bound name, `u.NAME`, `du.NAME` or `y.NAME`, then `.low` or `.high`.
    pub bound: String,
    /// Samples violating it.
    pub count: usize,
    /// Largest distance beyond the bound over the violating samples, in the signal's unit
    /// (0 when `count` is 0).
    pub max_violation: f64,
}

/// What one priority level got over a run, from the per-sample account of the exact
/// controllers (`diag.level.N.violation` / `.met`).
#[derive(Debug, Clone, PartialEq)]
pub struct LevelAccount {
    /// The level, 1 = highest.
    pub level: usize,
    /// Samples with an account (a sample that was not solved has none).
    pub samples: usize,
    /// Samples at which the level was met.
    pub met: usize,
    /// Samples at which the level was not met while every level above it was: the samples
    /// where it gave way to a higher level.
    pub gave_way: usize,
    /// The largest violation (the level's `J`), NaN when no sample has an account.
    pub worst_violation: f64,
    /// The time of the largest violation, seconds (NaN: none).
    pub worst_time: f64,
}

/// Summary of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Number of recorded samples.
    pub steps: usize,
    /// Last measured outputs by name.
    pub final_outputs: Vec<(String, f64)>,
    /// Last applied inputs by name.
    pub final_inputs: Vec<(String, f64)>,
    /// Controller time per step (the feedback plus the preparation after it).
    pub compute_time_us: TimingStats,
    /// The feedback phase per step: the call that gave the input (the whole controller time
    /// when the controller prepares nothing).
    pub feedback_time_us: TimingStats,
    /// The preparation phase per step, over the steps that prepared (none: the controller
    /// prepares nothing).
    pub preparation_time_us: Option<TimingStats>,
    /// Violation counts for every finite bound (zero counts included).
    pub violations: Vec<Violation>,
    /// Steps per status (`solved`, `max_iterations`, …), by name.
    pub status_counts: BTreeMap<&'static str, usize>,
    /// Controller iterations per step (median, p95, max).
    pub iterations: TimingStats,
    /// The steps that did not end `solved` or `open`.
    pub unsolved: UnsolvedSteps,
    /// Total variation of each applied input, `Σ_k |u_i(k) − u_i(k−1)|` from `u(−1)`, by name:
    /// how much the controller moved the actuator over the run (a controller that jumps
    /// between two plans of equal cost shows here, not in the tracking error).
    pub input_total_variation: Vec<(String, f64)>,
    /// Per priority level, highest first (empty for a controller without the account).
    pub levels: Vec<LevelAccount>,
}

/// The nearest rank (1-based) of quantile `q` in a sample of `n ≥ 1` values.
fn nearest_rank(q: f64, n: usize) -> usize {
    ((q * n as f64).ceil() as usize).clamp(1, n)
}

/// The quantile `q` of a sample sorted ascending, by nearest rank: the value of rank
/// `⌈q·n⌉` (at least 1), so the median of `[1, 2, 3, 4]` is 2 and every percentile is one of
/// the values; `None` for an empty sample. The one definition of a median or a p95 in strata
/// (`summary.json`, `compare.json`, sweeps, benchmarks and the experiments' notes).
pub fn percentile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    sorted
        .get(nearest_rank(q, sorted.len().max(1)) - 1)
        .copied()
}

impl TimingStats {
    /// Statistics of whole numbers given as `value → how many times`, the same as
    /// [`of`](Self::of) on the sample written out.
    pub fn of_counts(counts: &BTreeMap<usize, usize>) -> Self {
        let n: usize = counts.values().sum();
        let at_rank = |q: f64| {
            if n == 0 {
                return f64::NAN;
            }
            let rank = nearest_rank(q, n);
            let mut seen = 0;
            for (value, count) in counts {
                seen += count;
                if seen >= rank {
                    return *value as f64;
                }
            }
            f64::NAN
        };
        Self {
            median: at_rank(0.5),
            p95: at_rank(0.95),
            max: counts.keys().next_back().map_or(f64::NAN, |v| *v as f64),
        }
    }

    /// Statistics of a sample of times.
    pub fn of(values: &[f64]) -> Self {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        Self::of_sorted(&sorted)
    }

    /// Statistics of a sample of times sorted by `f64::total_cmp`.
    pub fn of_sorted(sorted: &[f64]) -> Self {
        Self {
            median: percentile(sorted, 0.5).unwrap_or(f64::NAN),
            p95: percentile(sorted, 0.95).unwrap_or(f64::NAN),
            max: sorted.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// Which value of a step a violation counter looks at.
#[derive(Debug, Clone, Copy)]
enum Watched {
    Input(usize),
    Rate(usize),
    Output(usize),
}

/// One finite bound and its count so far.
#[derive(Debug, Clone)]
struct Counter {
    bound: String,
    watched: Watched,
    /// The bound, and whether it is a lower one.
    limit: f64,
    low: bool,
    count: usize,
    /// Largest distance beyond the limit among the violating samples.
    worst: f64,
}

/// A [`Summary`] built one step at a time, as a run streams its steps (the memory it keeps is
/// the step times: 16 bytes per step, 24 with a preparation phase). [`Summary::of`] feeds it a recorded trajectory.
#[derive(Debug, Clone)]
pub struct SummaryBuilder {
    outputs: Vec<String>,
    inputs: Vec<String>,
    counters: Vec<Counter>,
    previous_input: Vec<f64>,
    total_variation: Vec<f64>,
    last_outputs: Option<Vec<f64>>,
    last_inputs: Option<Vec<f64>>,
    times: Vec<f64>,
    feedback_times: Vec<f64>,
    preparation_times: Vec<f64>,
    iterations: BTreeMap<usize, usize>,
    status_counts: BTreeMap<&'static str, usize>,
    unsolved: UnsolvedSteps,
    steps: usize,
    levels: Vec<LevelAccount>,
}

impl SummaryBuilder {
    /// A summary of no steps yet, for a run of the model `info` against `bounds` starting from
    /// `initial_input`; `capacity` steps are expected.
    pub fn new(info: &ModelInfo, bounds: &Bounds, initial_input: &[f64], capacity: usize) -> Self {
        let mut counters = Vec::new();
        let mut add = |prefix: &str, name: &str, interval: &Interval, watched: Watched| {
            for (low, limit) in [(true, interval.low), (false, interval.high)] {
                if limit.is_finite() {
                    counters.push(Counter {
                        bound: format!("{prefix}.{name}.{}", if low { "low" } else { "high" }),
                        watched,
                        limit,
                        low,
                        count: 0,
                        worst: 0.0,
                    });
                }
            }
        };
        for (i, s) in info.inputs.iter().enumerate() {
            add("u", &s.name, &bounds.input[i], Watched::Input(i));
        }
        for (i, s) in info.inputs.iter().enumerate() {
            add("du", &s.name, &bounds.input_rate[i], Watched::Rate(i));
        }
        for (i, s) in info.outputs.iter().enumerate() {
            add("y", &s.name, &bounds.output[i], Watched::Output(i));
        }
        Self {
            outputs: info.outputs.iter().map(|s| s.name.clone()).collect(),
            inputs: info.inputs.iter().map(|s| s.name.clone()).collect(),
            counters,
            previous_input: initial_input.to_vec(),
            total_variation: vec![0.0; initial_input.len()],
            last_outputs: None,
            last_inputs: None,
            times: Vec::with_capacity(capacity),
            feedback_times: Vec::with_capacity(capacity),
            preparation_times: Vec::new(),
            iterations: BTreeMap::new(),
            status_counts: BTreeMap::new(),
            unsolved: UnsolvedSteps::default(),
            steps: 0,
            levels: Vec::new(),
        }
    }

    /// Adds the next step of the run.
    pub fn push(&mut self, step: &StepRecord) {
        for c in &mut self.counters {
            let v = match c.watched {
                Watched::Input(i) => step.input[i],
                Watched::Rate(i) => step.input[i] - self.previous_input[i],
                Watched::Output(i) => step.outputs[i],
            };
            let slack = VIOLATION_SLACK * c.limit.abs().max(1.0);
            let violated = if c.low {
                v < c.limit - slack
            } else {
                v > c.limit + slack
            };
            c.count += usize::from(violated);
            if violated {
                let beyond = if c.low { c.limit - v } else { v - c.limit };
                c.worst = c.worst.max(beyond);
            }
        }
        for ((total, u), before) in self
            .total_variation
            .iter_mut()
            .zip(&step.input)
            .zip(&self.previous_input)
        {
            *total += (u - before).abs();
        }
        self.previous_input.copy_from_slice(&step.input);
        match &mut self.last_outputs {
            Some(y) => y.copy_from_slice(&step.outputs),
            None => self.last_outputs = Some(step.outputs.clone()),
        }
        match &mut self.last_inputs {
            Some(u) => u.copy_from_slice(&step.input),
            None => self.last_inputs = Some(step.input.clone()),
        }
        self.times.push(step.compute_time_us);
        self.feedback_times.push(step.feedback_time_us());
        if step.preparation_time_us.is_finite() {
            self.preparation_times.push(step.preparation_time_us);
        }
        *self.iterations.entry(step.iterations).or_default() += 1;
        *self.status_counts.entry(step.status.as_str()).or_default() += 1;
        self.unsolved.push(self.steps, step.status);
        self.push_levels(step);
        self.steps += 1;
    }

    /// The account of the priority levels at `step`.
    fn push_levels(&mut self, step: &StepRecord) {
        push_level_account(&mut self.levels, step);
    }

    /// The summary of the steps pushed (the step times are sorted in place: no copy of
    /// them is made).
    pub fn finish(mut self) -> Summary {
        let named = |names: &[String], values: Option<&Vec<f64>>| {
            names
                .iter()
                .enumerate()
                .map(|(i, n)| (n.clone(), values.map_or(f64::NAN, |v| v[i])))
                .collect()
        };
        Summary {
            steps: self.steps,
            final_outputs: named(&self.outputs, self.last_outputs.as_ref()),
            final_inputs: named(&self.inputs, self.last_inputs.as_ref()),
            compute_time_us: TimingStats::of_sorted({
                self.times.sort_by(f64::total_cmp);
                &self.times
            }),
            feedback_time_us: TimingStats::of_sorted({
                self.feedback_times.sort_by(f64::total_cmp);
                &self.feedback_times
            }),
            preparation_time_us: (!self.preparation_times.is_empty()).then(|| {
                self.preparation_times.sort_by(f64::total_cmp);
                TimingStats::of_sorted(&self.preparation_times)
            }),
            violations: self
                .counters
                .iter()
                .map(|c| Violation {
                    bound: c.bound.clone(),
                    count: c.count,
                    max_violation: c.worst,
                })
                .collect(),
            iterations: TimingStats::of_counts(&self.iterations),
            status_counts: self.status_counts,
            unsolved: self.unsolved,
            input_total_variation: self
                .inputs
                .iter()
                .cloned()
                .zip(self.total_variation.iter().copied())
                .collect(),
            levels: self.levels,
        }
    }
}

/// Adds `step` to the account of the priority levels: its `level.N.*` diagnostics, levels 1,
/// 2, … while present.
fn push_level_account(levels: &mut Vec<LevelAccount>, step: &StepRecord) {
    let value = |name: &str| {
        step.diagnostics
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    };
    let mut higher_met = true;
    for (l, (violation, met)) in LEVEL_COLUMNS.iter().enumerate() {
        let (Some(violation), Some(met)) = (value(violation), value(met)) else {
            break;
        };
        if levels.len() <= l {
            levels.push(LevelAccount {
                level: l + 1,
                samples: 0,
                met: 0,
                gave_way: 0,
                worst_violation: f64::NAN,
                worst_time: f64::NAN,
            });
        }
        if violation.is_nan() {
            // Not solved at this sample: no account.
            higher_met = false;
            continue;
        }
        let account = &mut levels[l];
        account.samples += 1;
        // The column is 0 or 1 exactly.
        let is_met = met > 0.5;
        account.met += usize::from(is_met);
        account.gave_way += usize::from(!is_met && higher_met);
        if account.worst_violation.is_nan() || violation > account.worst_violation {
            account.worst_violation = violation;
            account.worst_time = step.time;
        }
        higher_met &= is_met;
    }
}

impl Summary {
    /// The account of the priority levels of `trajectory` alone (as [`Summary::levels`]).
    pub fn levels_of(trajectory: &Trajectory) -> Vec<LevelAccount> {
        let mut levels = Vec::new();
        for step in &trajectory.steps {
            push_level_account(&mut levels, step);
        }
        levels
    }

    /// Summarises `trajectory` against `bounds`.
    pub fn of(trajectory: &Trajectory, bounds: &Bounds) -> Self {
        let mut builder = SummaryBuilder::new(
            &trajectory.info,
            bounds,
            &trajectory.initial_input,
            trajectory.len(),
        );
        for step in &trajectory.steps {
            builder.push(step);
        }
        builder.finish()
    }

    /// Total number of violations over all bounds.
    pub fn total_violations(&self) -> usize {
        self.violations.iter().map(|v| v.count).sum()
    }

    /// The violated bounds whose name starts with `prefix` (`""` for all, `"u."` for the
    /// inputs), each with its largest distance beyond the bound and its count
    /// (`largest violation: y.r.low by 0.0031 (4 samples)`), or `no bound violated`.
    pub fn describe_violations(&self, prefix: &str) -> String {
        let violated: Vec<String> = self
            .violations
            .iter()
            .filter(|v| v.count > 0 && v.bound.starts_with(prefix))
            .map(|v| {
                format!(
                    "{} by {} ({} samples)",
                    v.bound,
                    crate::number::compact_number(v.max_violation, 4),
                    v.count
                )
            })
            .collect();
        if violated.is_empty() {
            "no bound violated".to_string()
        } else {
            format!("largest violation: {}", violated.join(", "))
        }
    }
}
