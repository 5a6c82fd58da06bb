//! A trajectory reduced for drawing, built as a run streams its steps: runs of up to
//! [`KEPT_WHOLE`] samples are kept whole; longer runs keep, per window of samples, the first
//! and last step and every step at which a signal reaches its minimum or maximum in the
//! window, so that each line drawn from it has the run's min/max envelope at the window's
//! resolution, in bounded memory.

use std::ops::ControlFlow;

use super::{StepRecord, StepSink, Trajectory};

/// Runs up to this many samples are kept whole (their figures are those of the full run).
pub const KEPT_WHOLE: usize = 8192;
/// Windows of a longer run.
const WINDOWS: usize = 2048;

/// The extremes of one signal in the current window: value and candidate index.
#[derive(Debug, Clone, Copy)]
struct Extremes {
    low: f64,
    low_at: usize,
    high: f64,
    high_at: usize,
}

/// A [`StepSink`] keeping a [`Trajectory`] for figures (see the module).
#[derive(Debug, Clone)]
pub struct ReducedTrajectory {
    trajectory: Trajectory,
    window: usize,
    in_window: usize,
    candidates: Vec<StepRecord>,
    extremes: Vec<Extremes>,
    last: Option<StepRecord>,
}

fn signals(step: &StepRecord) -> impl Iterator<Item = f64> + '_ {
    step.state
        .iter()
        .chain(&step.outputs)
        .chain(&step.input)
        .chain(&step.reference)
        .copied()
}

impl ReducedTrajectory {
    /// An empty reduction of a run of `steps` samples; `trajectory` gives the run's
    /// description (its steps are ignored).
    pub fn new(mut trajectory: Trajectory, steps: usize) -> Self {
        trajectory.steps.clear();
        let window = if steps <= KEPT_WHOLE {
            1
        } else {
            steps.div_ceil(WINDOWS)
        };
        Self {
            trajectory,
            window,
            in_window: 0,
            candidates: Vec::new(),
            extremes: Vec::new(),
            last: None,
        }
    }

    fn flush(&mut self) {
        let mut keep: Vec<usize> = vec![0];
        for e in &self.extremes {
            keep.push(e.low_at);
            keep.push(e.high_at);
        }
        keep.sort_unstable();
        keep.dedup();
        let last = self.last.take();
        let last_time = last.as_ref().map(|s| s.time);
        let mut candidates = std::mem::take(&mut self.candidates);
        for (i, step) in candidates.drain(..).enumerate() {
            if keep.binary_search(&i).is_ok() && Some(step.time) != last_time {
                self.trajectory.steps.push(step);
            }
        }
        self.candidates = candidates;
        if let Some(step) = last {
            self.trajectory.steps.push(step);
        }
        self.in_window = 0;
    }

    /// The reduced trajectory, with `final_state` as the run's.
    pub fn finish(mut self, final_state: &[f64]) -> Trajectory {
        if self.in_window > 0 {
            self.flush();
        }
        self.trajectory.final_state = final_state.to_vec();
        self.trajectory
    }
}

impl StepSink for ReducedTrajectory {
    fn record(&mut self, step: &StepRecord) -> ControlFlow<()> {
        if self.window == 1 {
            self.trajectory.steps.push(step.clone());
            return ControlFlow::Continue(());
        }
        if self.in_window == 0 {
            self.candidates.clear();
            self.candidates.push(step.clone());
            self.extremes.clear();
            self.extremes.extend(signals(step).map(|v| {
                let v = if v.is_finite() { v } else { f64::NAN };
                Extremes {
                    low: v,
                    low_at: 0,
                    high: v,
                    high_at: 0,
                }
            }));
        } else {
            let mut stored: Option<usize> = None;
            for (e, v) in self.extremes.iter_mut().zip(signals(step)) {
                if !v.is_finite() {
                    continue;
                }
                let lower = e.low.is_nan() || v < e.low;
                let higher = e.high.is_nan() || v > e.high;
                if lower || higher {
                    let at = *stored.get_or_insert_with(|| {
                        self.candidates.push(step.clone());
                        self.candidates.len() - 1
                    });
                    if lower {
                        e.low = v;
                        e.low_at = at;
                    }
                    if higher {
                        e.high = v;
                        e.high_at = at;
                    }
                }
            }
        }
        match &mut self.last {
            Some(last) => last.clone_from(step),
            None => self.last = Some(step.clone()),
        }
        self.in_window += 1;
        if self.in_window == self.window {
            self.flush();
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::HoldController;
    use crate::plants::{PlantKind, PlantSpec};
    use crate::sim::Simulation;

    fn reduce(t: &Trajectory) -> Trajectory {
        let mut r = ReducedTrajectory::new(t.clone(), t.len());
        for s in &t.steps {
            let _ = r.record(s);
        }
        r.finish(&t.final_state)
    }

    #[test]
    fn a_short_run_is_kept_whole_and_a_long_one_keeps_every_window_extreme() {
        let plant = PlantSpec::new(PlantKind::TwoTank).build().unwrap();
        let mut hold = HoldController::new(vec![20.0]).unwrap();
        let short = Simulation::new(plant.clone(), vec![80.0, 0.0], vec![20.0], 500)
            .unwrap()
            .run(&mut hold)
            .trajectory;
        // NaN references: compare the CSV texts (every number written exactly).
        let csv = crate::io::trajectory_csv;
        assert!(
            csv(&reduce(&short)) == csv(&short),
            "a short run is kept whole"
        );

        let steps = 50_000;
        let long = Simulation::new(plant, vec![80.0, 0.0], vec![20.0], steps)
            .unwrap()
            .run(&mut hold)
            .trajectory;
        let reduced = reduce(&long);
        assert!(reduced.len() < 2048 * 12, "{} steps kept", reduced.len());
        // In time order, first and last kept, and every window's min and max of every signal.
        assert!(reduced.steps.windows(2).all(|w| w[0].time < w[1].time));
        assert_eq!(
            reduced.steps[0].time.to_bits(),
            long.steps[0].time.to_bits()
        );
        let last = |t: &Trajectory| t.steps.last().map(|s| s.time.to_bits());
        assert_eq!(last(&reduced), last(&long));
        let window = steps.div_ceil(WINDOWS);
        for chunk in long.steps.chunks(window) {
            let (from, to) = (chunk[0].time, chunk[chunk.len() - 1].time);
            let kept: Vec<&StepRecord> = reduced
                .steps
                .iter()
                .filter(|s| s.time >= from && s.time <= to)
                .collect();
            for i in 0..2 {
                let value = |s: &StepRecord| s.state[i];
                let low = chunk.iter().map(value).fold(f64::INFINITY, f64::min);
                let high = chunk.iter().map(value).fold(f64::NEG_INFINITY, f64::max);
                assert!(kept.iter().any(|s| value(s).to_bits() == low.to_bits()));
                assert!(kept.iter().any(|s| value(s).to_bits() == high.to_bits()));
            }
        }
    }
}
