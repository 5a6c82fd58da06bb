//! Shared setup of the LMGA integration tests: the chapter's two-tank problem (SPEC A.7).
#![allow(dead_code)]

use strata::control::lmga::{LmgaController, LmgaSettings};
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{Bounds, Goal, Priorities};
use strata::sim::{Simulation, Trajectory};

/// u ∈ [20, 80] %, Δu ∈ [−5, 5] %/s, y ∈ [0, 100] %.
pub fn bounds() -> Bounds {
    strata::catalogue::two_tank_bounds()
}

pub fn g1() -> Goal {
    strata::catalogue::two_tank_goals()[0].clone()
}
pub fn g2() -> Goal {
    strata::catalogue::two_tank_goals()[1].clone()
}
pub fn g3() -> Goal {
    strata::catalogue::two_tank_goals()[2].clone()
}
pub fn g4() -> Goal {
    strata::catalogue::two_tank_goals()[3].clone()
}

pub fn order_a() -> Priorities {
    strata::catalogue::two_tank_order_a()
}

pub fn order_b() -> Priorities {
    strata::catalogue::two_tank_order_b()
}

pub fn settings(p: usize, seed: u64) -> LmgaSettings {
    let mut s = LmgaSettings {
        prediction_horizon: p,
        ..LmgaSettings::default()
    };
    s.ga.seed = seed;
    s
}

/// A closed loop from y = (80, 0), u(−1) = 20 for `steps` samples.
pub fn run(priorities: &Priorities, settings: LmgaSettings, steps: usize) -> Trajectory {
    let plant = PlantSpec::new(PlantKind::TwoTank)
        .build()
        .expect("two-tank plant");
    let model = plant.clone();
    let mut controller =
        LmgaController::new(model, bounds(), priorities, settings).expect("valid settings");
    let sim = Simulation {
        plant,
        initial_state: vec![80.0, 0.0],
        initial_input: vec![20.0],
        initial_reference: vec![f64::NAN; 2],
        steps,
        events: vec![],
        bounds: bounds(),
        noise: None,
    };
    let outcome = sim.run(&mut controller, &mut |_, _| {});
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.trajectory
}
