//! Shared setup of the LMGA integration tests: the chapter's two-tank problem (SPEC A.7).
#![allow(dead_code)]

use strata::control::lmga::{LmgaController, LmgaSettings};
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{Bounds, Goal, GoalSignal, Interval, Priorities};
use strata::sim::{Simulation, Trajectory};

/// u ∈ [20, 80] %, Δu ∈ [−5, 5] %/s, y ∈ [0, 100] %.
pub fn bounds() -> Bounds {
    Bounds {
        input: vec![Interval {
            low: 20.0,
            high: 80.0,
        }],
        input_rate: vec![Interval {
            low: -5.0,
            high: 5.0,
        }],
        output: vec![
            Interval {
                low: 0.0,
                high: 100.0
            };
            2
        ],
    }
}

pub fn g1() -> Goal {
    Goal::range("g1", GoalSignal::Output(0), 40.0, 60.0)
}
pub fn g2() -> Goal {
    Goal::range("g2", GoalSignal::Output(1), 20.0, 40.0)
}
pub fn g3() -> Goal {
    Goal::setpoint("g3", GoalSignal::Output(1), 30.0, 0.95)
}
pub fn g4() -> Goal {
    Goal::setpoint("g4", GoalSignal::Output(0), 50.0, 0.95)
}

/// Order [A]: g1 ≻ g2 ≻ g3.
pub fn order_a() -> Priorities {
    Priorities::lexicographic(vec![g1(), g2(), g3()])
}
/// Order [B]: g2 ≻ g1 ≻ g3.
pub fn order_b() -> Priorities {
    Priorities::lexicographic(vec![g2(), g1(), g3()])
}

/// The chapter's settings with horizon `p` and `seed`.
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
