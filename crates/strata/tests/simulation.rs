//! Closed-loop simulator: event timing, seeded noise, recorded signals, violation counts.

use strata::control::{HoldController, ScheduleController};
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{Bounds, Interval};
use strata::sim::{Event, EventAction, MeasurementNoise, Simulation, Summary};

fn two_tank(steps: usize) -> Simulation {
    let plant = PlantSpec::new(PlantKind::TwoTank).build().unwrap();
    Simulation::new(plant, vec![80.0, 0.0], vec![20.0], steps)
        .unwrap()
        .with_reference("y2", 30.0)
        .unwrap()
}

#[test]
fn events_apply_at_the_first_sample_at_or_after_their_time() {
    let sim = two_tank(10).with_events(vec![
        Event {
            time: 3.0,
            action: EventAction::SetReference {
                output: 1,
                value: 25.0,
            },
        },
        Event {
            time: 5.5,
            action: EventAction::SetPlantParameter {
                name: "b".into(),
                value: 0.25,
                measured: false,
            },
        },
    ]);
    let mut hold = HoldController::new(vec![20.0]).unwrap();
    let outcome = sim.run(&mut hold);
    assert!(outcome.error.is_none());
    let r = outcome.trajectory.reference("y2").unwrap();
    assert!((r[2] - 30.0).abs() < 1e-12 && (r[3] - 25.0).abs() < 1e-12);
    // The parameter change applies at k = 6: the step from x(6) uses b = 0.25.
    let mut reference = PlantSpec::new(PlantKind::TwoTank).build().unwrap();
    reference.set_parameter("b", 0.25).unwrap();
    let x6 = outcome.trajectory.steps[6].state.clone();
    let x7_expected = reference.next_state(&x6, &[20.0]);
    let x7 = &outcome.trajectory.steps[7].state;
    assert!(
        x7.iter()
            .zip(&x7_expected)
            .all(|(a, b)| (a - b).abs() < 1e-12)
    );
    let x6_nominal = two_tank(1)
        .plant()
        .next_state(&outcome.trajectory.steps[5].state, &[20.0]);
    assert!(
        x6.iter()
            .zip(&x6_nominal)
            .all(|(a, b)| (a - b).abs() < 1e-12)
    );
}

#[test]
fn a_bad_event_stops_the_run_and_keeps_the_samples() {
    let sim = two_tank(10).with_events(vec![Event {
        time: 4.0,
        action: EventAction::SetPlantParameter {
            name: "nope".into(),
            value: 1.0,
            measured: false,
        },
    }]);
    let mut hold = HoldController::new(vec![20.0]).unwrap();
    let outcome = sim.run(&mut hold);
    assert!(matches!(
        outcome.error,
        Some(strata::SimError::Event { .. })
    ));
    assert_eq!(outcome.trajectory.len(), 4);
}

/// Samples of the noise-variance check.
const NOISE_SAMPLES: usize = 2000;
/// Two-sided 99.99 % interval of χ²_n / n for n = [`NOISE_SAMPLES`] degrees of freedom:
/// the 0.005 % and 99.995 % quantiles of χ²_2000 are 1763.30 and 2255.54 (regularised
/// incomplete gamma, inverted by bisection; Wilson–Hilferty gives the same to 3 digits). With
/// known zero mean, `Σ e_k² / σ²` over n independent samples is χ²_n, so the sample variance of
/// a correct N(0, σ²) stream falls outside `σ²·[0.88165, 1.12777]` with probability 1e-4.
/// For σ = 0.5 that is (0.2204, 0.2819): a σ/σ² mix-up (variance 0.0625 or 0.5) fails.
const CHI2_OVER_N: (f64, f64) = (0.881_652, 1.127_770);

#[test]
fn seeded_noise_is_reproducible_and_seed_dependent() {
    let run = |seed: u64| {
        let sim = two_tank(NOISE_SAMPLES)
            .with_noise(MeasurementNoise {
                standard_deviation: vec![0.5, 0.0],
                seed,
            })
            .unwrap();
        let mut hold = HoldController::new(vec![40.0]).unwrap();
        sim.run(&mut hold).trajectory
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert!(a.same_signals(&b));
    assert!(!a.same_signals(&c));
    // Noise enters the measurement only: the states agree across seeds, y2 is noise-free.
    for (sa, sc) in a.steps.iter().zip(&c.steps) {
        assert_eq!(sa.state[0].to_bits(), sc.state[0].to_bits());
        assert_eq!(sa.outputs[1].to_bits(), sc.outputs[1].to_bits());
    }
    let deviation: f64 = a
        .steps
        .iter()
        .map(|s| (s.outputs[0] - s.state[0]).powi(2))
        .sum::<f64>()
        / NOISE_SAMPLES as f64;
    let variance = 0.5f64.powi(2);
    assert!(
        deviation > variance * CHI2_OVER_N.0 && deviation < variance * CHI2_OVER_N.1,
        "sample variance {deviation} outside the 99.99 % χ² interval for σ = 0.5"
    );
}

#[test]
fn violations_are_counted_per_bound() {
    let sim = two_tank(6);
    let mut bounds = Bounds::unbounded(sim.plant().info());
    bounds.input[0] = Interval::new(20.0, 80.0).unwrap();
    bounds.input_rate[0] = Interval::new(-5.0, 5.0).unwrap();
    let mut schedule = ScheduleController::new(vec![
        (0.0, vec![20.0]),
        (2.0, vec![90.0]),
        (4.0, vec![85.0]),
    ])
    .unwrap();
    let outcome = sim.run(&mut schedule);
    let summary = Summary::of(&outcome.trajectory, &bounds);
    let count = |name: &str| {
        summary
            .violations
            .iter()
            .find(|v| v.bound == name)
            .unwrap()
            .count
    };
    assert_eq!(count("u.u.high"), 4);
    assert_eq!(count("u.u.low"), 0);
    assert_eq!(count("du.u.high"), 1);
    assert_eq!(count("du.u.low"), 0);
    assert_eq!(summary.total_violations(), 5);
}

#[test]
fn the_builder_rejects_wrong_dimensions_and_names() {
    let plant = || PlantSpec::new(PlantKind::TwoTank).build().unwrap();
    assert!(Simulation::new(plant(), vec![80.0, 0.0, 1.0], vec![20.0], 3).is_err());
    assert!(Simulation::new(plant(), vec![80.0, 0.0], vec![20.0, 1.0], 3).is_err());
    assert!(Simulation::new(plant(), vec![f64::NAN, 0.0], vec![20.0], 3).is_err());
    let sim = Simulation::new(plant(), vec![80.0, 0.0], vec![20.0], 3).unwrap();
    assert!(sim.clone().with_reference("y3", 1.0).is_err());
    assert!(sim.clone().with_reference("y1", f64::NAN).is_err());
    assert!(sim.clone().with_references(&[None]).is_err());
    let noise = MeasurementNoise {
        standard_deviation: vec![0.1],
        seed: 1,
    };
    assert!(sim.clone().with_noise(noise).is_err());
    let with = sim.with_references(&[None, Some(2.0)]).unwrap();
    assert!(with.initial_reference()[0].is_nan());
    assert_eq!(with.initial_reference()[1].to_bits(), 2.0f64.to_bits());
}

#[test]
fn interval_rejects_nan_and_reversed_ends() {
    assert!(Interval::new(f64::NAN, 1.0).is_err());
    assert!(Interval::new(2.0, 1.0).is_err());
    let i = Interval::new(-1.0, 1.0).unwrap();
    assert!((i.clamp(3.0) - 1.0).abs() < 1e-15 && i.contains(1.0, 0.0) && !i.contains(1.1, 0.0));
}

#[test]
fn another_plant_of_the_same_shape_replaces_the_simulated_one() {
    let mismatched = PlantSpec::new(PlantKind::TwoTank)
        .with_parameter("b", 0.3)
        .build()
        .unwrap();
    let mut hold = HoldController::new(vec![20.0]).unwrap();
    let nominal = two_tank(5).run(&mut hold).trajectory;
    let other = two_tank(5)
        .with_plant(mismatched)
        .unwrap()
        .run(&mut hold)
        .trajectory;
    assert_eq!(nominal.steps[0].state, other.steps[0].state);
    assert_ne!(nominal.steps[4].state, other.steps[4].state);
    let robot = PlantSpec::new(PlantKind::Robot).build().unwrap();
    let error = two_tank(5).with_plant(robot).unwrap_err().to_string();
    assert!(error.contains("plant states"), "{error}");
    let cstr = PlantSpec::new(PlantKind::Cstr).build().unwrap();
    let slower = PlantSpec::new(PlantKind::Cstr)
        .with_sample_time(40.0)
        .build()
        .unwrap();
    let x0 = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let u0 = strata::catalogue::CSTR_OPERATING_INPUT.to_vec();
    let error = Simulation::new(cstr, x0, u0, 5)
        .unwrap()
        .with_plant(slower)
        .unwrap_err()
        .to_string();
    assert!(error.contains("sample time"), "{error}");
}
