//! The estimators between plant and controller: what each reads, what it predicts, and how
//! it reports trouble.

use strata::control::Observation;
use strata::estimate::{
    DisturbanceFilter, EstimateStatus, Estimator, OneStepCompensation, OutputDisturbance,
    OutputsAsStates, StateFeedback, StateSource,
};
use strata::plants::{PlantKind, PlantSpec};

fn observation<'a>(
    y: &'a [f64],
    x: &'a [f64],
    u: &'a [f64],
    measured: &'a [(String, f64)],
) -> Observation<'a> {
    Observation {
        step: 0,
        time: 0.0,
        outputs: y,
        plant_state: strata::observation::PlantState::new(x),
        previous_input: u,
        reference: &[],
        measured_disturbances: measured,
    }
}

#[test]
fn one_step_compensation_is_the_error_of_last_samples_prediction() {
    let model = PlantSpec::new(PlantKind::TwoTank).build().expect("plant");
    let mut e = OneStepCompensation::new(model.clone(), StateSource::Outputs).expect("estimator");
    let (y0, u) = ([60.0, 20.0], [40.0]);
    assert_eq!(
        e.estimate(&observation(&y0, &[], &u, &[])),
        Ok(EstimateStatus::Updated)
    );
    assert!(
        e.output_offset().iter().all(|v| v.to_bits() == 0),
        "e = 0 at k = 0"
    );
    let predicted = model.next_state(&y0, &u);
    let y1 = [predicted[0] + 0.5, predicted[1] - 0.25];
    e.estimate(&observation(&y1, &[], &u, &[]))
        .expect("estimate");
    assert!((e.output_offset()[0] - 0.5).abs() < 1e-12);
    assert!((e.output_offset()[1] + 0.25).abs() < 1e-12);
    assert_eq!(e.state(), &y1);
    // A non-finite offset is switched off for the sample, and said so.
    let bad = [f64::INFINITY, 20.0];
    assert_eq!(
        e.estimate(&observation(&bad, &[], &u, &[])),
        Ok(EstimateStatus::NonFiniteMeasurement)
    );
    let mut f = OneStepCompensation::new(model, StateSource::PlantState).expect("estimator");
    f.estimate(&observation(&y0, &y0, &u, &[]))
        .expect("estimate");
    // y − ŷ overflows: −MAX − 0.01573·MAX is −∞.
    let status = f.estimate(&observation(&[-f64::MAX, 20.0], &y0, &[f64::MAX], &[]));
    assert_eq!(status, Ok(EstimateStatus::OffsetDisabled));
    assert!(f.output_offset().iter().all(|v| v.to_bits() == 0));
}

#[test]
fn only_state_feedback_reads_the_plant_state() {
    let robot = PlantSpec::new(PlantKind::Robot).build().expect("plant");
    let truth = [0.1, 0.5, 0.0, 0.0];
    let mut feedback = StateFeedback::new(robot.info());
    feedback
        .estimate(&observation(&[0.1, 0.5], &truth, &[0.0, 0.0], &[]))
        .expect("estimate");
    assert_eq!(feedback.state(), &truth);
    // The model in parallel starts at its own initial state and never looks at the plant's:
    // a NaN plant state changes nothing.
    let start = vec![0.0, 0.5, 0.0, 0.0];
    let mut parallel =
        OutputDisturbance::new(robot.clone(), DisturbanceFilter::Integrating, start.clone())
            .expect("estimator");
    let nan = [f64::NAN; 4];
    assert_eq!(
        parallel.estimate(&observation(&[0.1, 0.5], &nan, &[0.0, 0.0], &[])),
        Ok(EstimateStatus::Updated)
    );
    assert_eq!(parallel.state(), start.as_slice());
    assert!((parallel.output_offset()[0] - 0.1).abs() < 1e-15);
    // The next sample advances the model with the applied input.
    parallel
        .estimate(&observation(&[0.1, 0.5], &nan, &[1.0, 0.0], &[]))
        .expect("estimate");
    assert_eq!(
        parallel.state(),
        robot.next_state(&start, &[1.0, 0.0]).as_slice()
    );
    assert!(
        OutputsAsStates::new(robot.info()).is_err(),
        "the robot's outputs are not its states"
    );
}

#[test]
fn measured_disturbances_hold_from_their_sample_on() {
    let cstr = PlantSpec::new(PlantKind::Cstr).build().expect("plant");
    let x0 = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let u = strata::catalogue::CSTR_OPERATING_INPUT.to_vec();
    let y0 = cstr.output_vec(&x0);
    let mut e = OutputDisturbance::new(cstr.clone(), DisturbanceFilter::Integrating, x0.clone())
        .expect("estimator");
    let theta0 = vec![("theta0".to_string(), 100.0)];
    e.estimate(&observation(&y0, &[], &u, &theta0))
        .expect("estimate");
    // Sample 1: the step from sample 0 used the new feed temperature (it held from sample 0).
    e.estimate(&observation(&y0, &[], &u, &theta0))
        .expect("estimate");
    let mut changed = cstr.clone();
    changed.set_parameter("theta0", 100.0).expect("parameter");
    let expected = changed.next_state(&x0, &u);
    assert_eq!(e.state(), expected.as_slice());
    assert_ne!(e.state(), cstr.next_state(&x0, &u).as_slice());
}
