//! One EPSAC step on the robot (N2 = 10, Nu = 2, LTI and LTV) and on the CSTR (N2 = 3,
//! Nu = 1, LTV), at representative samples of the closed loop: the controller is run up to
//! sample k, then its step k is timed on a clone (same warm start). Also prints the
//! iterations per step (median, max) of the whole closed-loop run.

use std::f64::consts::FRAC_PI_2;
use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use strata::control::{Controller, EpsacController, EpsacSettings, Observation, SensitivityMethod};
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{ControlProblem, Horizon, Objective, Tracking};
use strata::sim::{Simulation, percentile};

struct Case {
    name: String,
    sim: Simulation,
    controller: EpsacController,
    samples: Vec<usize>,
}

fn robot(method: SensitivityMethod) -> Case {
    let plant = PlantSpec::new(PlantKind::Robot).build().expect("robot");
    let bounds = strata::catalogue::robot_bounds();
    let tracking = Tracking {
        move_weights: vec![0.01, 0.01],
        ..Tracking::default()
    };
    let mut problem = ControlProblem::new(plant.clone(), Objective::Tracking(tracking));
    problem.horizon = Horizon::new(10, 2);
    problem.bounds = bounds;
    let settings = EpsacSettings {
        sensitivity: method,
        ..EpsacSettings::default()
    };
    let x0 = vec![0.0, 0.5, 0.0, 0.0];
    let controller = EpsacController::new(problem, settings, x0.clone()).expect("valid");
    let sim = Simulation::new(plant, x0, vec![0.0, 0.0], 100)
        .and_then(|s| s.with_references(&[Some(FRAC_PI_2), Some(0.8)]))
        .expect("simulation");
    Case {
        name: format!("epsac_step/robot_{}_n2_10_nu_2", method.as_str()),
        sim,
        controller,
        samples: vec![0, 10, 30, 80],
    }
}

fn cstr(method: SensitivityMethod) -> Case {
    let model = PlantSpec::new(PlantKind::Cstr).build().expect("cstr");
    let bounds = strata::catalogue::cstr_bounds();
    let mut problem = ControlProblem::new(model, Objective::Tracking(Tracking::default()));
    problem.horizon = Horizon::new(3, 1);
    problem.bounds = bounds;
    let settings = EpsacSettings {
        sensitivity: method,
        ..EpsacSettings::default()
    };
    let x0 = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let controller = EpsacController::new(problem, settings, x0.clone()).expect("valid");
    let plant = PlantSpec::new(PlantKind::Cstr)
        .with_parameter("k10", 1.327e12)
        .build()
        .expect("plant");
    let sim = Simulation::new(plant, x0, vec![14.19, -1113.5], 60)
        .and_then(|s| s.with_reference("c_B", 0.8))
        .expect("simulation");
    Case {
        name: format!("epsac_step/cstr_{}_n2_3_nu_1", method.as_str()),
        sim,
        controller,
        samples: vec![0, 3, 30],
    }
}

/// Runs the loop by hand to sample k and returns the controller before step k plus the
/// observation data of step k.
fn state_at(case: &Case, k: usize) -> (EpsacController, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let plant = case.sim.plant().clone_box();
    let mut c = case.controller.clone();
    let mut x = case.sim.initial_state().to_vec();
    let mut u = case.sim.initial_input().to_vec();
    let w = case.sim.initial_reference().to_vec();
    for step in 0..=k {
        let y = plant.output_vec(&x);
        if step == k {
            return (c, y, x, u, w);
        }
        let obs = Observation {
            step,
            time: 0.0,
            outputs: &y,
            plant_state: strata::observation::PlantState::new(&x),
            previous_input: &u,
            reference: &w,
            measured_disturbances: &[],
        };
        let out = c.compute(&obs).expect("step");
        x = plant.next_state(&x, &out.input);
        u = out.input;
    }
    unreachable!("the loop returns at step k")
}

fn bench(c: &mut Criterion) {
    let cases = [
        robot(SensitivityMethod::Lti),
        robot(SensitivityMethod::Ltv),
        robot(SensitivityMethod::LtvDirectional),
        cstr(SensitivityMethod::Ltv),
        cstr(SensitivityMethod::LtvDirectional),
        cstr(SensitivityMethod::Perturbation),
    ];
    for case in cases {
        let mut controller = case.controller.clone();
        let outcome = case.sim.run(&mut controller);
        let mut iterations: Vec<usize> = outcome
            .trajectory
            .steps
            .iter()
            .map(|s| s.iterations)
            .collect();
        iterations.sort_unstable();
        let mut times: Vec<f64> = outcome
            .trajectory
            .steps
            .iter()
            .map(|s| s.compute_time_us)
            .collect();
        times.sort_by(f64::total_cmp);
        println!(
            "{}: closed loop of {} steps: iterations per step median {} max {}; step time median {:.1} µs, max {:.1} µs (wall clock inside the simulator)",
            case.name,
            iterations.len(),
            percentile(&iterations, 0.5).unwrap_or(0),
            iterations[iterations.len() - 1],
            percentile(&times, 0.5).unwrap_or(f64::NAN),
            times[times.len() - 1],
        );
        for &k in &case.samples {
            let (base, y, x, u, w) = state_at(&case, k);
            c.bench_function(&format!("{}/sample_{k}", case.name), |b| {
                b.iter_batched_ref(
                    || base.clone(),
                    |ctrl| {
                        let obs = Observation {
                            step: k,
                            time: 0.0,
                            outputs: &y,
                            plant_state: strata::observation::PlantState::new(&x),
                            previous_input: &u,
                            reference: &w,
                            measured_disturbances: &[],
                        };
                        black_box(ctrl.compute(&obs).map(|o| o.input[0]).ok())
                    },
                    BatchSize::SmallInput,
                )
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
