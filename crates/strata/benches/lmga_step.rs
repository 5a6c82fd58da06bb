//! The chapter's Fig. 6 setting (LMGA, order [A], p = 20, M = 10, 20 generations: 210
//! predictions per step), timed two ways:
//!
//! - `closed-loop/fig06`: the whole 150-sample closed loop of `scenarios/two_tank/fig06.toml`
//!   (controller and plant, as `strata run` does), reported per control step. This is the
//!   realistic figure: the model error is zero until the loop has a history, and the
//!   compensation `e(k) = y(k) − ŷ(k|k−1)` (SPEC A.4) is whatever the loop produces.
//! - `step-compensated/*`: one controller called again and again with the same observation at
//!   three states of the Fig. 6 run. Its own previous prediction then differs from the repeated
//!   measurement, so every call takes the error-compensated path; the names say so.
//!
//! Both are set against the bare cost of the same number of model predictions, as a ratio
//! (targets chosen here: ≤ 100 µs median per step, ratio ≤ 1.5).
//!
//! The bare cost is measured twice: the predictions one after the other, and in the GA's
//! batches of M advanced in lockstep (as the controller evaluates each generation's offspring).
//! `cargo bench -p strata --bench lmga_step`; the ratios are printed at the end from the
//! medians of criterion's estimates (`target/criterion/lmga/*/new/estimates.json`).

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput};
use strata::control::lmga::{LmgaController, LmgaSettings};
use strata::control::{Controller, Observation};
use strata::model::{DiscreteModel, ExactDiscrete};
use strata::parametrize::{Parametrization, StairLike};
use strata::plants::TwoTank;
use strata::problem::{Bounds, ControlProblem, Horizon, Objective, Priorities};
use strata::scenario::Scenario;

const HORIZON: usize = 20;

/// The chapter's Fig. 6 scenario, run as a whole closed loop.
const FIG06: &str = include_str!("../../../scenarios/two_tank/fig06.toml");
/// Samples of the Fig. 6 run (150 s at Ts = 1 s).
const FIG06_STEPS: usize = 150;

fn bounds() -> Bounds {
    strata::catalogue::two_tank_bounds()
}

fn order_a() -> Priorities {
    strata::catalogue::two_tank_order_a()
}

/// The Fig. 6 problem on `model`: order [A], p = 20, stair-like β = 0.85.
fn problem<M: DiscreteModel + ?Sized>(model: Box<M>) -> ControlProblem<M> {
    let mut problem = ControlProblem::new(model, Objective::Prioritised(order_a()));
    problem.horizon = Horizon::new(HORIZON, 1);
    problem.parametrization = Parametrization::stair_like(0.85);
    problem.bounds = bounds();
    problem
}

/// Sample states of the Fig. 6 run: the start, the transient, near the steady state.
const POINTS: [([f64; 2], f64); 3] = [
    ([80.0, 0.0], 20.0),
    ([55.0, 20.0], 45.0),
    ([52.0, 29.9], 66.5),
];

fn observation<'a>(x: &'a [f64; 2], u: &'a [f64; 1]) -> Observation<'a> {
    Observation {
        step: 1,
        time: 1.0,
        outputs: x,
        plant_state: strata::observation::PlantState::new(x),
        previous_input: u,
        reference: &[f64::NAN, f64::NAN],
        measured_disturbances: &[],
    }
}

fn step_benches(c: &mut Criterion) {
    let settings = LmgaSettings::default();
    let evaluations = settings.ga.evaluations_per_run();
    let mut group = c.benchmark_group("lmga");
    for (name, (x, u)) in ["start", "transient", "steady"].iter().zip(POINTS) {
        let mut concrete = LmgaController::new(
            problem(Box::new(ExactDiscrete::new(TwoTank::default()))),
            settings.clone(),
        )
        .expect("controller");
        let u = [u];
        group.bench_function(format!("step-compensated/{name}"), |b| {
            b.iter(|| concrete.compute(black_box(&observation(&x, &u))))
        });
    }
    let boxed: Box<dyn DiscreteModel> = Box::new(ExactDiscrete::new(TwoTank::default()));
    let mut dynamic = LmgaController::new(problem(boxed), settings.clone()).expect("controller");
    let (x, u) = POINTS[1];
    let u = [u];
    group.bench_function("step-compensated-dyn-model/transient", |b| {
        b.iter(|| dynamic.compute(black_box(&observation(&x, &u))))
    });
    // The bare cost: the same number of p-step predictions (model step + output) from the
    // transient point, with planned inputs precomputed outside the timing.
    let model = ExactDiscrete::new(TwoTank::default());
    let stair = Parametrization::StairLike(StairLike::default());
    let plans: Vec<Vec<f64>> = (0..evaluations)
        .map(|i| {
            let du = -5.0 + 10.0 * i as f64 / (evaluations - 1) as f64;
            let mut plan = vec![0.0; HORIZON];
            stair.plan(1, &[du], &u, &bounds(), HORIZON, &mut plan);
            plan
        })
        .collect();
    let mut state = [0.0; 2];
    let mut next = [0.0; 2];
    let mut y = [0.0; 2];
    group.bench_function("bare-predictions/transient", |b| {
        b.iter(|| {
            let mut total = 0.0;
            for plan in &plans {
                state.copy_from_slice(&x);
                for uj in plan {
                    model.step(&state, std::slice::from_ref(uj), &mut next);
                    model.output(&next, &mut y);
                    total += y[0] + y[1];
                    std::mem::swap(&mut state, &mut next);
                }
            }
            black_box(total)
        })
    });
    // The same predictions in the GA's batches of M = 10 advanced in lockstep (the order the
    // controller evaluates them in), without the planning, goals and GA bookkeeping.
    let m = settings.ga.population;
    let mut xs = vec![0.0; 2 * m];
    let mut xs_next = vec![0.0; 2 * m];
    group.bench_function("bare-predictions-batched/transient", |b| {
        b.iter(|| {
            let mut total = 0.0;
            for batch in plans.chunks(m) {
                for a in 0..batch.len() {
                    xs[2 * a..2 * a + 2].copy_from_slice(&x);
                }
                for j in 0..HORIZON {
                    for (a, plan) in batch.iter().enumerate() {
                        let next = &mut xs_next[2 * a..2 * a + 2];
                        model.step(&xs[2 * a..2 * a + 2], std::slice::from_ref(&plan[j]), next);
                        model.output(next, &mut y);
                        total += y[0] + y[1];
                    }
                    std::mem::swap(&mut xs, &mut xs_next);
                }
            }
            black_box(total)
        })
    });
    group.finish();
}

/// The Fig. 6 closed loop, built from its scenario file outside the timing; criterion reports
/// the time per loop, `main` divides it by the number of control steps.
fn closed_loop_benches(c: &mut Criterion) {
    let scenario = Scenario::from_toml_str(FIG06, "scenarios/two_tank/fig06.toml").expect("fig06");
    let steps = scenario.build().expect("fig06 builds").simulation.steps();
    assert_eq!(steps, FIG06_STEPS, "fig06.toml should run 150 samples");
    let mut group = c.benchmark_group("lmga-loop");
    group.sample_size(20);
    group.throughput(Throughput::Elements(steps as u64));
    group.bench_function("closed-loop/fig06", |b| {
        b.iter_batched(
            || scenario.build().expect("fig06 builds"),
            |mut built| {
                let outcome = built.run(&mut |_, _| {});
                assert!(outcome.error.is_none(), "{:?}", outcome.error);
                black_box(outcome.trajectory.len())
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn median_ns(id: &str) -> Option<f64> {
    median_ns_in("lmga", id)
}

fn median_ns_in(group: &str, id: &str) -> Option<f64> {
    let path = format!("target/criterion/{group}/{id}/new/estimates.json");
    let text = std::fs::read_to_string(&path)
        .or_else(|_| std::fs::read_to_string(format!("../../{path}")))
        .ok()?;
    let at = text.find("\"median\"")?;
    let rest = &text[at..];
    let key = "\"point_estimate\":";
    let start = rest.find(key)? + key.len();
    let end = rest[start..].find(',')? + start;
    rest[start..end].trim().parse().ok()
}

fn main() {
    let mut criterion = Criterion::default().configure_from_args();
    step_benches(&mut criterion);
    closed_loop_benches(&mut criterion);
    criterion.final_summary();
    let bare = median_ns("bare-predictions_transient");
    let batched = median_ns("bare-predictions-batched_transient");
    let ratio = |step: f64, b: Option<f64>| b.map_or(f64::NAN, |b| step / b);
    if let Some(loop_ns) = median_ns_in("lmga-loop", "closed-loop_fig06") {
        let step = loop_ns / FIG06_STEPS as f64;
        println!(
            "lmga closed loop (Fig. 6, {FIG06_STEPS} steps) median {:.1} µs per step; ratio to the bare predictions: {:.2} (one after the other), {:.2} (in the GA's batches)",
            step / 1e3,
            ratio(step, bare),
            ratio(step, batched)
        );
    }
    for point in ["start", "transient", "steady"] {
        let Some(step) = median_ns(&format!("step-compensated_{point}")) else {
            continue;
        };
        println!(
            "lmga step, error-compensated path ({point}) median {:.1} µs; ratio to the bare predictions: {:.2} (one after the other), {:.2} (in the GA's batches)",
            step / 1e3,
            ratio(step, bare),
            ratio(step, batched)
        );
    }
}
