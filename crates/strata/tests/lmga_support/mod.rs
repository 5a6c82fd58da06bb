//! Shared setup of the LMGA integration tests: the chapter's two-tank problem (SPEC A.7).
#![allow(dead_code)]

use strata::control::lmga::{LmgaController, LmgaSettings};
use strata::parametrize::Parametrization;
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{Bounds, ControlProblem, Goal, Horizon, Objective, Priorities};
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

/// The chapter's settings with horizon `p` and GA seed `seed`.
pub fn settings(p: usize, seed: u64) -> (usize, LmgaSettings) {
    let mut s = LmgaSettings::default();
    s.ga.seed = seed;
    (p, s)
}

/// The two-tank problem with `priorities`, horizon `p`, stair-like β = 0.85 and the chapter's
/// bounds.
pub fn problem(priorities: &Priorities, p: usize) -> ControlProblem {
    let model = PlantSpec::new(PlantKind::TwoTank)
        .build()
        .expect("two-tank plant");
    let mut problem = ControlProblem::new(model, Objective::Prioritised(priorities.clone()));
    problem.horizon = Horizon::new(p, 1);
    problem.parametrization = Parametrization::stair_like(0.85);
    problem.bounds = bounds();
    problem
}

/// A closed loop from y = (80, 0), u(−1) = 20 for `steps` samples.
pub fn run(priorities: &Priorities, settings: (usize, LmgaSettings), steps: usize) -> Trajectory {
    let plant = PlantSpec::new(PlantKind::TwoTank)
        .build()
        .expect("two-tank plant");
    let (p, settings) = settings;
    let mut controller =
        LmgaController::new(problem(priorities, p), settings).expect("valid settings");
    let sim = Simulation::new(plant, vec![80.0, 0.0], vec![20.0], steps).expect("simulation");
    let outcome = sim.run(&mut controller);
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.trajectory
}
