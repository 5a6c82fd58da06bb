//! The recorded closed-loop trajectory.

use crate::control::ControlStatus;
use crate::model::ModelInfo;

/// What was recorded at one sample `k`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Time `k·Ts` in seconds.
    pub time: f64,
    /// Plant state `x(k)`.
    pub state: Vec<f64>,
    /// Measured outputs `y(k)`.
    pub outputs: Vec<f64>,
    /// Applied input `u(k)`.
    pub input: Vec<f64>,
    /// References `w(k)` (NaN where an output has none).
    pub reference: Vec<f64>,
    /// Controller status.
    pub status: ControlStatus,
    /// Controller iterations.
    pub iterations: usize,
    /// Wall-clock time of the controller in the sample, µs: the call that gave `u(k)` (the
    /// feedback phase) plus the preparation of the next sample after it, if any.
    pub compute_time_us: f64,
    /// Wall-clock time of the preparation after `u(k)` was applied, µs (a real-time
    /// iteration's first phase; NaN: the controller prepares nothing).
    pub preparation_time_us: f64,
    /// Controller diagnostics.
    pub diagnostics: Vec<(&'static str, f64)>,
}

impl StepRecord {
    /// The feedback phase's time, µs: the whole controller time when nothing was prepared.
    pub fn feedback_time_us(&self) -> f64 {
        if self.preparation_time_us.is_finite() {
            self.compute_time_us - self.preparation_time_us
        } else {
            self.compute_time_us
        }
    }
}

/// A closed-loop run: model description plus one record per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The plant's names and units.
    pub info: ModelInfo,
    /// Sample time in seconds.
    pub sample_time: f64,
    /// Input applied before the run, `u(−1)`.
    pub initial_input: Vec<f64>,
    /// One record per simulated sample.
    pub steps: Vec<StepRecord>,
    /// State after the last recorded sample, `x(N)`.
    pub final_state: Vec<f64>,
}

impl Trajectory {
    /// Number of recorded samples.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Times in seconds.
    pub fn times(&self) -> Vec<f64> {
        self.steps.iter().map(|s| s.time).collect()
    }

    /// The series of output `name`.
    pub fn output(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.info.output_index(name)?;
        Some(self.steps.iter().map(|s| s.outputs[i]).collect())
    }

    /// The series of input `name`.
    pub fn input(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.info.input_index(name)?;
        Some(self.steps.iter().map(|s| s.input[i]).collect())
    }

    /// The series of diagnostic `name` (NaN at samples without it), or `None` when no sample
    /// has it.
    pub fn diagnostic(&self, name: &str) -> Option<Vec<f64>> {
        let value = |s: &StepRecord| {
            s.diagnostics
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| *v)
        };
        self.steps.iter().any(|s| value(s).is_some()).then(|| {
            self.steps
                .iter()
                .map(|s| value(s).unwrap_or(f64::NAN))
                .collect()
        })
    }

    /// The series of state `name`.
    pub fn state(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.info.state_index(name)?;
        Some(self.steps.iter().map(|s| s.state[i]).collect())
    }

    /// The reference series of output `name`.
    pub fn reference(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.info.output_index(name)?;
        Some(self.steps.iter().map(|s| s.reference[i]).collect())
    }

    /// Mean of output `name` over samples with `from ≤ t < to` (seconds); `None` if the
    /// window is empty or the output unknown.
    pub fn output_mean(&self, name: &str, from: f64, to: f64) -> Option<f64> {
        let i = self.info.output_index(name)?;
        mean(
            self.steps
                .iter()
                .filter(|s| s.time >= from && s.time < to)
                .map(|s| s.outputs[i]),
        )
    }

    /// Mean of input `name` over samples with `from ≤ t < to` (seconds).
    pub fn input_mean(&self, name: &str, from: f64, to: f64) -> Option<f64> {
        let i = self.info.input_index(name)?;
        mean(
            self.steps
                .iter()
                .filter(|s| s.time >= from && s.time < to)
                .map(|s| s.input[i]),
        )
    }

    /// Whether two trajectories are bit-identical in every state, output, input and reference
    /// (timings and diagnostics are not compared).
    pub fn same_signals(&self, other: &Trajectory) -> bool {
        fn bits(v: &[f64]) -> Vec<u64> {
            v.iter().map(|x| x.to_bits()).collect()
        }
        self.steps.len() == other.steps.len()
            && self.steps.iter().zip(&other.steps).all(|(a, b)| {
                bits(&a.state) == bits(&b.state)
                    && bits(&a.outputs) == bits(&b.outputs)
                    && bits(&a.input) == bits(&b.input)
                    && bits(&a.reference) == bits(&b.reference)
                    && a.status == b.status
            })
    }

    /// Whether two trajectories are bit-identical in everything but the timings: the signals
    /// of [`same_signals`](Self::same_signals), the iterations and every diagnostic by name
    /// and bits (a NaN diagnostic equals the same NaN, which `==` would not say).
    pub fn same_run(&self, other: &Trajectory) -> bool {
        self.same_signals(other)
            && self.steps.iter().zip(&other.steps).all(|(a, b)| {
                a.iterations == b.iterations
                    && a.diagnostics.len() == b.diagnostics.len()
                    && a.diagnostics
                        .iter()
                        .zip(&b.diagnostics)
                        .all(|((n, x), (m, y))| n == m && x.to_bits() == y.to_bits())
            })
    }
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values.fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
    (count > 0).then(|| sum / count as f64)
}
