//! Measuring one benchmark case: closed loops timed step by step, one closed loop with the
//! model evaluations counted, and the model primitives timed back to back.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

use nalgebra::DMatrix;

use super::{BenchCase, ScalingCase};
use crate::catalogue::UnsolvedSteps;
use crate::model::{Counted, DiscreteModel, Evaluations, ModelCounts};
use crate::scenario::{BuiltScenario, Scenario, ScenarioError};
use crate::sim::{LevelAccount, Summary, TimingStats};

/// Batches of a primitive's timing (the median batch is kept).
const BATCHES: usize = 15;
/// Shortest batch of a primitive's timing, seconds.
const BATCH_SECONDS: f64 = 2e-3;

/// Model work per control step, averaged over the steps of one closed loop.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EvaluationsPerStep {
    /// `F(x, u)` in `f64`.
    pub steps: f64,
    /// Steps with forward sensitivities (dual-number passes).
    pub tangent_passes: f64,
    /// Tangent directions per pass (mean; 0 without passes).
    pub directions_per_pass: f64,
    /// `A`, `B` Jacobian evaluations.
    pub jacobians: f64,
}

impl EvaluationsPerStep {
    fn of(e: &Evaluations, samples: usize) -> Self {
        let per = |v: u64| v as f64 / samples.max(1) as f64;
        Self {
            steps: per(e.steps),
            tangent_passes: per(e.tangent_passes),
            directions_per_pass: if e.tangent_passes == 0 {
                0.0
            } else {
                e.tangent_directions as f64 / e.tangent_passes as f64
            },
            jacobians: per(e.jacobians),
        }
    }
}

/// The model primitives of a case, timed back to back on the controller's prediction model
/// at the initial state and input, µs per call.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PrimitiveTimes {
    /// One `F(x, u)`.
    pub step_us: f64,
    /// One step with forward sensitivities along [`directions`](Self::directions) directions.
    pub tangent_pass_us: f64,
    /// Directions of that pass (the case's mean, rounded; at least 1).
    pub directions: usize,
    /// One `A`, `B` evaluation.
    pub jacobians_us: f64,
    /// One rollout of the prediction horizon (`N2` steps from the initial state, the initial
    /// input held).
    pub rollout_us: f64,
}

/// What one case measured.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The case.
    pub case: BenchCase,
    /// The scenario's name.
    pub scenario: String,
    /// The controller's name (`nmpc_sqp`, `epsac`, `lmga`, …).
    pub controller: String,
    /// Prediction horizon `N2`.
    pub prediction_horizon: usize,
    /// Samples per closed loop.
    pub samples: usize,
    /// Timed closed loops.
    pub runs: usize,
    /// Controller time per step over every timed step, µs.
    pub step_time_us: TimingStats,
    /// The feedback phase per step, µs, when the controller prepares its samples (a real-time
    /// iteration: the step is the feedback plus the preparation after it).
    pub feedback_time_us: Option<TimingStats>,
    /// Steps of the timed loops that did not end `solved` (or `open`).
    pub unsolved_steps: usize,
    /// Whether every timed loop ran to its end.
    pub completed: bool,
    /// Model work per step (from one counted closed loop).
    pub evaluations: EvaluationsPerStep,
    /// The model primitives.
    pub primitives: PrimitiveTimes,
    /// With priority levels: what each level got over the first timed loop (the speed is
    /// worth only as much as the levels' costs at it; empty without levels).
    pub levels: Vec<LevelAccount>,
}

impl CaseResult {
    /// The counted model evaluations of a step at the primitives' times, back to back, µs: an
    /// estimate of the step's model work (the sensitivity passes are timed with every seed
    /// non-zero, so sparse seeds in the controller make it an overestimate).
    pub fn model_work_us(&self) -> f64 {
        let (e, p) = (&self.evaluations, &self.primitives);
        e.steps * p.step_us + e.tangent_passes * p.tangent_pass_us + e.jacobians * p.jacobians_us
    }

    /// The bare cost of the step's work, a lower bound, µs: for a controller that only
    /// evaluates `F` in `f64` (the GA: its `M × generations` rollouts) those evaluations back
    /// to back; for the others one rollout of the horizon.
    pub fn bare_cost_us(&self) -> f64 {
        let e = &self.evaluations;
        if e.tangent_passes == 0.0 && e.jacobians == 0.0 {
            e.steps * self.primitives.step_us
        } else {
            self.primitives.rollout_us
        }
    }

    /// Rollouts of the horizon per step (`f64` model steps over `N2`).
    pub fn rollouts_per_step(&self) -> f64 {
        self.evaluations.steps / self.prediction_horizon.max(1) as f64
    }
}

/// The per-step time of one point of the scaling curve.
#[derive(Debug, Clone)]
pub struct ScalingPoint {
    /// The controller (`nmpc`, `nmpc_forward`, `epsac`).
    pub controller: String,
    /// Prediction horizon `N2`.
    pub prediction_horizon: usize,
    /// Timed closed loops.
    pub runs: usize,
    /// Controller time per step, µs.
    pub step_time_us: TimingStats,
}

fn build(text: &str, file: &str) -> Result<BuiltScenario, ScenarioError> {
    Scenario::from_toml_str(text, file)?.build()
}

/// One timed closed loop: the controller's time per step and the feedback phase's (µs; NaN
/// where nothing was prepared), the unsolved steps, and whether it completed.
struct TimedLoop {
    times: Vec<f64>,
    feedback: Vec<f64>,
    unsolved: usize,
    completed: bool,
    levels: Vec<LevelAccount>,
}

/// Runs one closed loop.
fn timed_loop(mut built: BuiltScenario) -> TimedLoop {
    let outcome = built.run(&mut |_, _| {});
    let steps = &outcome.trajectory.steps;
    TimedLoop {
        times: steps.iter().map(|s| s.compute_time_us).collect(),
        feedback: steps
            .iter()
            .map(|s| {
                if s.preparation_time_us.is_finite() {
                    s.feedback_time_us()
                } else {
                    f64::NAN
                }
            })
            .collect(),
        unsolved: UnsolvedSteps::of(&outcome.trajectory).total(),
        completed: outcome.error.is_none(),
        levels: Summary::levels_of(&outcome.trajectory),
    }
}

/// Seconds per call of `f`: batches of at least [`BATCH_SECONDS`], the median of
/// [`BATCHES`].
fn per_call(mut f: impl FnMut()) -> f64 {
    let mut calls = 1usize;
    loop {
        let start = Instant::now();
        for _ in 0..calls {
            f();
        }
        if start.elapsed().as_secs_f64() >= BATCH_SECONDS || calls >= 1 << 24 {
            break;
        }
        calls *= 2;
    }
    let mut batches: Vec<f64> = (0..BATCHES)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..calls {
                f();
            }
            start.elapsed().as_secs_f64() / calls as f64
        })
        .collect();
    batches.sort_by(f64::total_cmp);
    batches[BATCHES / 2]
}

fn primitives(
    model: &dyn DiscreteModel,
    x0: &[f64],
    u0: &[f64],
    horizon: usize,
    directions: usize,
) -> PrimitiveTimes {
    let (n, m) = (x0.len(), u0.len());
    let mut x = x0.to_vec();
    let mut next = x0.to_vec();
    let step = per_call(|| {
        model.step(black_box(x0), black_box(u0), &mut next);
        black_box(&next);
    });
    let rollout = per_call(|| {
        x.copy_from_slice(x0);
        for _ in 0..horizon {
            model.step(&x, u0, &mut next);
            std::mem::swap(&mut x, &mut next);
        }
        black_box(&x);
    });
    let d = directions.max(1);
    // Non-zero seeds: an all-zero tangent would take the plain-value shortcut.
    let state_tangents = vec![1.0; n * d];
    let input_tangents = vec![1.0; m * d];
    let mut next_tangents = vec![0.0; n * d];
    let tangent = per_call(|| {
        model.step_tangents(
            black_box(x0),
            u0,
            &state_tangents,
            &input_tangents,
            d,
            &mut next,
            &mut next_tangents,
        );
        black_box(&next_tangents);
    });
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
    let jacobians = per_call(|| {
        model.jacobians(black_box(x0), u0, &mut a, &mut b);
        black_box(&a);
    });
    PrimitiveTimes {
        step_us: step * 1e6,
        tangent_pass_us: tangent * 1e6,
        directions: d,
        jacobians_us: jacobians * 1e6,
        rollout_us: rollout * 1e6,
    }
}

/// How many loops to time: enough for about `seconds` of stepping, from 1 to 5, given the
/// first loop's duration.
fn repetitions(first_loop_seconds: f64, seconds: f64) -> usize {
    ((seconds / first_loop_seconds.max(1e-9)).ceil() as usize).clamp(1, 5)
}

/// Measures `case`: one counted closed loop (which also warms the caches), then timed closed
/// loops for about `seconds` (1 to 5 loops), then the model primitives.
pub fn measure_case(case: &BenchCase, seconds: f64) -> Result<CaseResult, ScenarioError> {
    let counts = Arc::new(ModelCounts::default());
    let counted = {
        let counts = Arc::clone(&counts);
        Scenario::from_toml_str(&case.text, &case.source)?.build_with_model(&move |model| {
            Box::new(Counted::new(model, Arc::clone(&counts))) as Box<dyn DiscreteModel>
        })?
    };
    let samples = counted.simulation.steps();
    let before = counts.snapshot();
    let _counted = timed_loop(counted);
    let evaluations = EvaluationsPerStep::of(&counts.snapshot().since(&before), samples);

    let start = Instant::now();
    let mut timed = timed_loop(build(&case.text, &case.source)?);
    let runs = repetitions(start.elapsed().as_secs_f64(), seconds);
    for _ in 1..runs {
        let next = timed_loop(build(&case.text, &case.source)?);
        timed.times.extend(next.times);
        timed.feedback.extend(next.feedback);
        timed.unsolved += next.unsolved;
        timed.completed &= next.completed;
    }
    let prepared: Vec<f64> = timed
        .feedback
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();

    let built = build(&case.text, &case.source)?;
    let problem = built.problem.as_ref();
    let horizon = problem.map_or(1, |p| p.horizon.prediction);
    let sim = &built.simulation;
    let model = problem.map_or(sim.plant(), |p| p.model.as_ref());
    let primitives = primitives(
        model,
        sim.initial_state(),
        sim.initial_input(),
        horizon,
        evaluations.directions_per_pass.round() as usize,
    );
    Ok(CaseResult {
        case: case.clone(),
        scenario: built.name.clone(),
        controller: built.controller.name().to_string(),
        prediction_horizon: horizon,
        samples,
        runs,
        step_time_us: TimingStats::of(&timed.times),
        feedback_time_us: (!prepared.is_empty()).then(|| TimingStats::of(&prepared)),
        unsolved_steps: timed.unsolved,
        completed: timed.completed,
        evaluations,
        primitives,
        levels: timed.levels,
    })
}

/// Times the closed loop of one scaling point `runs` times (after one untimed loop).
pub fn measure_scaling(case: &ScalingCase, runs: usize) -> Result<ScalingPoint, ScenarioError> {
    let file = format!("{} N2 = {}", case.controller, case.prediction_horizon);
    let _untimed = timed_loop(build(&case.text, &file)?);
    let mut times = Vec::new();
    for _ in 0..runs.max(1) {
        times.extend(timed_loop(build(&case.text, &file)?).times);
    }
    Ok(ScalingPoint {
        controller: case.controller.clone(),
        prediction_horizon: case.prediction_horizon,
        runs: runs.max(1),
        step_time_us: TimingStats::of(&times),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_counts_its_model_work_and_the_ga_does_m_times_generations_rollouts() {
        let list = super::super::cases(true);
        let lmga = list.iter().find(|c| c.id == "two_tank/lmga").expect("case");
        let r = measure_case(lmga, 0.0).expect("measures");
        assert_eq!(r.runs, 1);
        // M = 10 individuals, 20 generations: about M × generations rollouts per step (the
        // individuals carried over unchanged are not evaluated again), nothing else.
        let rollouts = r.rollouts_per_step();
        assert!((150.0..=210.0).contains(&rollouts), "{:?}", r.evaluations);
        assert_eq!(r.evaluations.tangent_passes.to_bits(), 0.0_f64.to_bits());
        assert!(r.primitives.step_us > 0.0 && r.primitives.rollout_us > r.primitives.step_us);
        let bare = r.evaluations.steps * r.primitives.step_us;
        assert_eq!(r.bare_cost_us().to_bits(), bare.to_bits());
        let robot = list.iter().find(|c| c.id == "robot/nmpc").expect("case");
        let r = measure_case(robot, 0.0).expect("measures");
        assert!(r.evaluations.tangent_passes > 0.0, "{:?}", r.evaluations);
        assert!(r.evaluations.directions_per_pass >= 1.0);
        assert_eq!(
            r.bare_cost_us().to_bits(),
            r.primitives.rollout_us.to_bits()
        );
        assert!(r.model_work_us() > r.bare_cost_us());
    }
}
