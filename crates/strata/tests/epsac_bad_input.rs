//! Bad input to the EPSAC controller: invalid settings are errors naming the field; numerical
//! trouble is a status with a safe input, never a panic.

use strata::control::{ControlStatus, Controller, EpsacController, EpsacSettings, Observation};
use strata::error::{ControlError, ModelError};
use strata::model::{DiscreteModel, ModelInfo, Parameter, Signal};
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{
    Bounds, ControlProblem, Goal, GoalSignal, Horizon, Interval, Objective, OutputLimit,
    Priorities, Tracking,
};

/// `x(k+1) = x(k) + u(k)`, `y = x`, that returns NaN for `|u| > 1` (a model evaluated
/// outside its domain).
#[derive(Debug, Clone)]
struct FragileIntegrator {
    info: ModelInfo,
}

impl FragileIntegrator {
    fn new() -> Self {
        Self {
            info: ModelInfo {
                name: "fragile".into(),
                states: vec![Signal::new("x", "-", "state")],
                inputs: vec![Signal::new("u", "-", "input")],
                outputs: vec![Signal::new("x", "-", "output")],
                seconds_per_time_unit: 1.0,
            },
        }
    }
}

impl DiscreteModel for FragileIntegrator {
    fn info(&self) -> &ModelInfo {
        &self.info
    }
    fn sample_time(&self) -> f64 {
        1.0
    }
    fn step(&self, x: &[f64], u: &[f64], x_next: &mut [f64]) {
        x_next[0] = if u[0].abs() > 1.0 {
            f64::NAN
        } else {
            x[0] + u[0]
        };
    }
    fn output(&self, x: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
    fn parameters(&self) -> Vec<Parameter> {
        Vec::new()
    }
    fn set_parameter(&mut self, name: &str, _value: f64) -> Result<(), ModelError> {
        Err(ModelError::UnknownParameter {
            model: "fragile".into(),
            name: name.into(),
            known: String::new(),
        })
    }
    fn clone_box(&self) -> Box<dyn DiscreteModel> {
        Box::new(self.clone())
    }
}

fn robot() -> (Box<dyn DiscreteModel>, Bounds) {
    let model = PlantSpec::new(PlantKind::Robot).build().expect("robot");
    let mut bounds = Bounds::unbounded(model.info());
    bounds.input = vec![
        Interval {
            low: -20.0,
            high: 20.0,
        },
        Interval {
            low: -10.0,
            high: 10.0,
        },
    ];
    (model, bounds)
}

/// The robot from rest at r = 0.5.
const ROBOT_START: [f64; 4] = [0.0, 0.5, 0.0, 0.0];

/// EPSAC on `model` with `bounds`, `tracking`, `horizon` and `settings`, its model in parallel
/// started at `x0`.
fn epsac(
    model: Box<dyn DiscreteModel>,
    bounds: Bounds,
    tracking: Tracking,
    horizon: Horizon,
    settings: EpsacSettings,
    x0: &[f64],
) -> Result<EpsacController, ControlError> {
    let mut problem = ControlProblem::new(model, Objective::Tracking(tracking));
    problem.horizon = horizon;
    problem.bounds = bounds;
    EpsacController::new(problem, settings, x0.to_vec())
}

/// The robot with N2 = 10, Nu = 2, default weights and settings.
fn robot_epsac() -> EpsacController {
    let (model, bounds) = robot();
    epsac(
        model,
        bounds,
        Tracking::default(),
        Horizon::new(10, 2),
        EpsacSettings::default(),
        &ROBOT_START,
    )
    .expect("valid")
}

fn field_of(result: Result<EpsacController, ControlError>) -> String {
    match result {
        Err(ControlError::InvalidSetting { field, .. }) => field,
        Err(other) => panic!("expected an invalid setting, got {other}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn invalid_settings_are_errors_naming_the_field() {
    let weights = |moves: Vec<f64>, outputs: Vec<f64>| Tracking {
        move_weights: moves,
        output_weights: outputs,
        ..Tracking::default()
    };
    let cases = [
        (
            Horizon::new(3, 4),
            weights(vec![], vec![]),
            "control_horizon",
        ),
        (
            Horizon {
                first_sample: 0,
                ..Horizon::new(10, 2)
            },
            weights(vec![], vec![]),
            "first_sample",
        ),
        (
            Horizon::new(10, 2),
            weights(vec![-0.01, 0.01], vec![]),
            "move_weights",
        ),
        (
            Horizon::new(10, 2),
            weights(vec![], vec![1.0, -1.0]),
            "output_weights",
        ),
    ];
    for (horizon, tracking, field) in cases {
        let (model, bounds) = robot();
        let result = epsac(
            model,
            bounds,
            tracking,
            horizon,
            EpsacSettings::default(),
            &ROBOT_START,
        );
        assert_eq!(field_of(result), field);
    }
    let settings = |s: EpsacSettings| {
        let (model, bounds) = robot();
        epsac(
            model,
            bounds,
            Tracking::default(),
            Horizon::new(10, 2),
            s,
            &ROBOT_START,
        )
    };
    let tolerance = EpsacSettings {
        tolerance: 0.0,
        ..EpsacSettings::default()
    };
    assert_eq!(field_of(settings(tolerance)), "tolerance");
    let iterations = EpsacSettings {
        max_iterations: 0,
        ..EpsacSettings::default()
    };
    assert_eq!(field_of(settings(iterations)), "max_iterations");
    let budget = EpsacSettings {
        tracking: strata::control::TrackingQpSettings {
            max_duration: Some(std::time::Duration::ZERO),
            ..Default::default()
        },
        ..EpsacSettings::default()
    };
    assert_eq!(field_of(settings(budget)), "max_duration");
}

#[test]
fn objectives_and_limits_epsac_cannot_use_are_errors() {
    let (model, bounds) = robot();
    // Priority levels are solved exactly, but only with the weighted objective inside a
    // level (the weighted mean of fitnesses is no sum of squares).
    let mut priorities = Priorities::lexicographic(vec![]).then_level(vec![
        (Goal::range("g", GoalSignal::Output(0), 0.0, 1.0), 1.0),
        (Goal::range("h", GoalSignal::Output(1), 0.0, 1.0), 1.0),
    ]);
    priorities.rule = strata::problem::InLevelRule::WeightedFitness;
    let mut problem = ControlProblem::new(model, Objective::Prioritised(priorities));
    problem.bounds = bounds.clone();
    let error = field_of(EpsacController::new(
        problem,
        EpsacSettings::default(),
        ROBOT_START.to_vec(),
    ));
    assert_eq!(error, "in_level_rule");
    let (model, _) = robot();
    let mut problem = ControlProblem::new(model, Objective::Tracking(Tracking::default()));
    problem.bounds = bounds.clone();
    problem.parametrization = strata::parametrize::Parametrization::stair_like(0.85);
    assert_eq!(
        field_of(EpsacController::new(
            problem,
            EpsacSettings::default(),
            ROBOT_START.to_vec()
        )),
        "parametrization"
    );
    let (model, _) = robot();
    let mut problem = ControlProblem::new(model, Objective::Tracking(Tracking::default()));
    problem.bounds = bounds;
    problem.output_limits = vec![
        OutputLimit::Soft {
            quadratic: f64::NAN,
            linear: 0.0,
        },
        OutputLimit::Hard,
    ];
    assert_eq!(
        field_of(EpsacController::new(
            problem,
            EpsacSettings::default(),
            ROBOT_START.to_vec()
        )),
        "bounds.output.phi.weight"
    );
}

fn observe<'a>(
    y: &'a [f64],
    x: &'a [f64],
    u: &'a [f64],
    w: &'a [f64],
    step: usize,
) -> Observation<'a> {
    Observation {
        step,
        time: step as f64,
        outputs: y,
        plant_state: strata::observation::PlantState::new(x),
        previous_input: u,
        reference: w,
        measured_disturbances: &[],
    }
}

#[test]
fn non_finite_measurement_holds_the_previous_input() {
    let mut c = robot_epsac();
    let x = [0.0, 0.5, 0.0, 0.0];
    let w = [1.0, 0.8];
    let first = c
        .compute(&observe(&[0.0, 0.5], &x, &[0.0, 0.0], &w, 0))
        .expect("step");
    assert_eq!(first.status, ControlStatus::Solved);
    let held = [3.0, -2.0];
    let out = c
        .compute(&observe(&[f64::NAN, 0.5], &x, &held, &w, 1))
        .expect("step");
    assert_eq!(out.status, ControlStatus::NumericalFailure);
    assert_eq!(out.input, held.to_vec());
    let out = c
        .compute(&observe(&[0.0, f64::INFINITY], &x, &[50.0, -2.0], &w, 2))
        .expect("step");
    assert_eq!(out.status, ControlStatus::NumericalFailure);
    assert_eq!(
        out.input,
        vec![20.0, -2.0],
        "held input clipped to the bounds"
    );
}

#[test]
fn non_finite_model_values_fall_back_to_the_shifted_plan() {
    // The unconstrained optimum asks for u = 5 at once; the model is NaN beyond |u| = 1, so
    // the second base response fails and the clipped shifted plan (hold 0.5) is applied.
    let model: Box<dyn DiscreteModel> = Box::new(FragileIntegrator::new());
    let mut bounds = Bounds::unbounded(model.info());
    bounds.input = vec![Interval {
        low: -10.0,
        high: 10.0,
    }];
    let mut c = epsac(
        model,
        bounds,
        Tracking::default(),
        Horizon::new(3, 1),
        EpsacSettings::default(),
        &[0.0],
    )
    .expect("valid");
    let out = c
        .compute(&observe(&[0.0], &[0.0], &[0.5], &[5.0], 0))
        .expect("step");
    assert_eq!(out.status, ControlStatus::NumericalFailure);
    assert_eq!(out.input, vec![0.5]);
    assert!(out.input.iter().all(|v| v.is_finite()));
}

#[test]
fn infeasible_qp_falls_back_to_the_clipped_shifted_plan() {
    // u(k−1) = 50 lies far outside [−20, 20] and the rate bound ±1 cannot bring it back in
    // one sample: the QP is infeasible.
    let (model, mut bounds) = robot();
    bounds.input_rate = vec![
        Interval {
            low: -1.0,
            high: 1.0
        };
        2
    ];
    let mut c = epsac(
        model,
        bounds,
        Tracking::default(),
        Horizon::new(10, 2),
        EpsacSettings::default(),
        &ROBOT_START,
    )
    .expect("valid");
    let x = [0.0, 0.5, 0.0, 0.0];
    let out = c
        .compute(&observe(&[0.0, 0.5], &x, &[50.0, 0.0], &[1.0, 0.8], 0))
        .expect("step");
    assert_eq!(out.status, ControlStatus::Infeasible);
    assert_eq!(out.input, vec![20.0, 0.0]);
}

#[test]
fn wrong_dimensions_are_errors() {
    let mut c = robot_epsac();
    let x = [0.0, 0.5, 0.0, 0.0];
    let err = c.compute(&observe(&[0.0], &x, &[0.0, 0.0], &[1.0, 0.8], 0));
    assert!(matches!(err, Err(ControlError::DimensionMismatch { .. })));
    let err = c.compute(&observe(&[0.0, 0.5], &x, &[f64::NAN, 0.0], &[1.0, 0.8], 0));
    assert!(
        matches!(err, Err(ControlError::InvalidSetting { ref field, .. }) if field == "previous_input")
    );
}
