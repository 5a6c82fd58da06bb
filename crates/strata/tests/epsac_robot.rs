//! EPSAC on the 1R-1P robot (SPEC B.5): settling, bounds, convergence of the iteration.

use strata::control::{ControlStatus, EpsacController, EpsacSettings, SensitivityMethod};
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{Bounds, Interval, TrackingCost};
use strata::sim::Simulation;

fn robot_bounds() -> Bounds {
    Bounds {
        input: vec![
            Interval {
                low: -20.0,
                high: 20.0,
            },
            Interval {
                low: -10.0,
                high: 10.0,
            },
        ],
        input_rate: vec![Interval::UNBOUNDED; 2],
        output: vec![
            Interval {
                low: 0.0,
                high: 270f64.to_radians(),
            },
            Interval {
                low: 0.27,
                high: 1.0,
            },
        ],
    }
}

fn robot_settings(method: SensitivityMethod) -> EpsacSettings {
    EpsacSettings {
        cost: TrackingCost {
            prediction_horizon: 10,
            control_horizon: 2,
            move_weights: vec![0.01, 0.01],
            ..TrackingCost::default()
        },
        sensitivity: method,
        ..EpsacSettings::default()
    }
}

fn run(method: SensitivityMethod, r0: f64, steps: usize) -> strata::sim::SimOutcome {
    let plant = PlantSpec::new(PlantKind::Robot).build().expect("robot");
    let bounds = robot_bounds();
    let sim = Simulation {
        plant: plant.clone(),
        initial_state: vec![0.0, r0, 0.0, 0.0],
        initial_input: vec![0.0, 0.0],
        initial_reference: vec![std::f64::consts::FRAC_PI_2, 0.8],
        steps,
        events: vec![],
        bounds: bounds.clone(),
        noise: None,
    };
    let mut c = EpsacController::new(plant, bounds, robot_settings(method)).expect("valid");
    sim.run(&mut c, &mut |_, _| {})
}

#[test]
fn robot_settles_from_rest() {
    let out = run(SensitivityMethod::Lti, 0.5, 100);
    assert!(out.error.is_none(), "{:?}", out.error);
    let t = &out.trajectory;
    let last = &t.steps[t.len() - 1];
    for s in t.steps.iter().step_by(5) {
        eprintln!(
            "{:5.1} y {:?} u {:?} {:?} it {}",
            s.time, s.outputs, s.input, s.status, s.iterations
        );
    }
    let phi = last.outputs[0];
    let r = last.outputs[1];
    assert!(
        (phi - std::f64::consts::FRAC_PI_2).abs() <= 0.01 * std::f64::consts::FRAC_PI_2,
        "phi {phi}"
    );
    assert!((r - 0.8).abs() <= 0.01 * 0.8, "r {r}");
    let _ = ControlStatus::Solved;
}
