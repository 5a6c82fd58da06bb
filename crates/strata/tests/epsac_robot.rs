//! EPSAC on the 1R-1P robot (SPEC B.5): settling, bounds, convergence of the iteration.

use std::f64::consts::FRAC_PI_2;

use strata::control::{ControlStatus, EpsacController, EpsacSettings, SensitivityMethod};
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{
    Bounds, ControlProblem, Horizon, Interval, Objective, OutputLimit, Tracking,
};
use strata::sim::{SimOutcome, Simulation, Summary};

/// The settling requirement: within 1 % of the setpoint at the end of 10 s.
const SETTLING: f64 = 0.01;

fn robot_bounds() -> Bounds {
    strata::catalogue::robot_bounds()
}

fn robot_settings(method: SensitivityMethod) -> EpsacSettings {
    EpsacSettings {
        sensitivity: method,
        ..EpsacSettings::default()
    }
}

/// The study's robot problem (N2 = 10, Nu = 2, λ = 0.01) with `bounds`.
fn robot_problem(bounds: Bounds) -> ControlProblem {
    let model = PlantSpec::new(PlantKind::Robot).build().expect("robot");
    let tracking = Tracking {
        move_weights: vec![0.01, 0.01],
        ..Tracking::default()
    };
    let mut problem = ControlProblem::new(model, Objective::Tracking(tracking));
    problem.horizon = Horizon::new(10, 2);
    problem.bounds = bounds;
    problem
}

/// The robot from rest at `r0` for `steps` samples, references φ = π/2, r = `r`.
fn simulation(r0: f64, r: f64, steps: usize) -> Simulation {
    let plant = PlantSpec::new(PlantKind::Robot).build().expect("robot");
    Simulation::new(plant, vec![0.0, r0, 0.0, 0.0], vec![0.0, 0.0], steps)
        .and_then(|s| s.with_references(&[Some(FRAC_PI_2), Some(r)]))
        .expect("simulation")
}

fn run(method: SensitivityMethod, r0: f64, steps: usize) -> (SimOutcome, Bounds) {
    let bounds = robot_bounds();
    let sim = simulation(r0, 0.8, steps);
    let mut c = EpsacController::new(
        robot_problem(bounds.clone()),
        robot_settings(method),
        vec![0.0, r0, 0.0, 0.0],
    )
    .expect("valid");
    (sim.run(&mut c), bounds)
}

fn check_settles(method: SensitivityMethod, r0: f64) {
    let (out, bounds) = run(method, r0, 100);
    assert!(out.error.is_none(), "{:?}", out.error);
    let t = &out.trajectory;
    let last = &t.steps[t.len() - 1];
    let (phi, r) = (last.outputs[0], last.outputs[1]);
    assert!(
        (phi - FRAC_PI_2).abs() <= SETTLING * FRAC_PI_2,
        "{method:?}, r0 = {r0}: phi {phi}"
    );
    assert!(
        (r - 0.8).abs() <= SETTLING * 0.8,
        "{method:?}, r0 = {r0}: r {r}"
    );
    let summary = Summary::of(t, &bounds);
    assert_eq!(summary.total_violations(), 0, "{:?}", summary.violations);
}

#[test]
fn robot_settles_from_rest_lti() {
    check_settles(SensitivityMethod::Lti, 0.5);
}

#[test]
fn robot_settles_from_rest_ltv() {
    check_settles(SensitivityMethod::Ltv, 0.5);
}

#[test]
fn robot_settles_from_rest_perturbation() {
    check_settles(SensitivityMethod::Perturbation, 0.5);
}

#[test]
fn robot_settles_from_rest_ltv_directional() {
    check_settles(SensitivityMethod::LtvDirectional, 0.5);
}

#[test]
fn robot_settles_from_the_inner_end_of_the_slide() {
    check_settles(SensitivityMethod::Ltv, 0.27);
}

#[test]
fn the_iteration_converges_on_the_robot() {
    // With the exact sensitivity (LTV) the iteration is a Gauss–Newton-like scheme: it should
    // converge at every sample within the default cap of 10 iterations.
    let (out, _) = run(SensitivityMethod::Ltv, 0.5, 100);
    let t = &out.trajectory;
    for s in &t.steps {
        assert_eq!(
            s.status,
            ControlStatus::Solved,
            "t = {}: {:?} after {} iterations",
            s.time,
            s.status,
            s.iterations
        );
        let du2 = s
            .diagnostics
            .iter()
            .find(|(n, _)| *n == "final_du2")
            .map(|d| d.1)
            .expect("diagnostic");
        assert!(du2 < 1e-8);
    }
    let max = t.steps.iter().map(|s| s.iterations).max().unwrap_or(0);
    assert!(max <= 10);
    // Near the setpoint the shifted plan is already (almost) optimal: one iteration.
    let late = &t.steps[90..];
    assert!(
        late.iter().all(|s| s.iterations <= 2),
        "{:?}",
        late.iter().map(|s| s.iterations).collect::<Vec<_>>()
    );
}

#[test]
fn identical_runs_give_identical_trajectories() {
    let (a, _) = run(SensitivityMethod::Lti, 0.5, 30);
    let (b, _) = run(SensitivityMethod::Lti, 0.5, 30);
    assert!(a.trajectory.same_signals(&b.trajectory));
}

fn run_with_output_bounds(output: Vec<Interval>, reference_r: f64, steps: usize) -> SimOutcome {
    run_with_limits(output, Vec::new(), reference_r, steps)
}

fn run_with_limits(
    output: Vec<Interval>,
    limits: Vec<OutputLimit>,
    reference_r: f64,
    steps: usize,
) -> SimOutcome {
    let bounds = Bounds {
        output,
        ..robot_bounds()
    };
    let mut problem = robot_problem(bounds);
    problem.output_limits = limits;
    let sim = simulation(0.5, reference_r, steps);
    let mut c = EpsacController::new(
        problem,
        robot_settings(SensitivityMethod::Lti),
        vec![0.0, 0.5, 0.0, 0.0],
    )
    .expect("valid");
    sim.run(&mut c)
}

#[test]
fn unreachable_output_bounds_leave_the_qp_unchanged() {
    // Bounds no torque sequence inside the input box can reach are left out of the QP, so
    // the run is bit-identical to one without output bounds.
    let far = run_with_output_bounds(
        vec![
            Interval {
                low: -100.0,
                high: 100.0
            };
            2
        ],
        0.8,
        30,
    );
    let none = run_with_output_bounds(vec![Interval::UNBOUNDED; 2], 0.8, 30);
    assert!(far.trajectory.same_signals(&none.trajectory));
}

#[test]
fn a_reachable_output_bound_is_respected() {
    // Reference r = 0.95 beyond the bound r ≤ 0.85: the softened bound holds r near 0.85.
    let bounds = vec![
        Interval {
            low: 0.0,
            high: 270f64.to_radians(),
        },
        Interval {
            low: 0.27,
            high: 0.85,
        },
    ];
    let out = run_with_output_bounds(bounds, 0.95, 60);
    assert!(out.error.is_none());
    let r_max = out
        .trajectory
        .steps
        .iter()
        .map(|s| s.outputs[1])
        .fold(f64::NEG_INFINITY, f64::max);
    // The slack penalty (ρ = 1e6) allows violations of order 1e-4 m at most here.
    assert!(r_max <= 0.85 + 1e-3, "r reached {r_max}");
    let last = out
        .trajectory
        .steps
        .last()
        .map_or(f64::NAN, |s| s.outputs[1]);
    assert!(
        (last - 0.85).abs() < 5e-3,
        "r settles at the bound, not at {last}"
    );
    let unconstrained = run_with_output_bounds(vec![Interval::UNBOUNDED; 2], 0.95, 60);
    let r_free = unconstrained
        .trajectory
        .steps
        .iter()
        .map(|s| s.outputs[1])
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        r_free > 0.9,
        "without the bound r goes to the reference ({r_free})"
    );
}

#[test]
fn both_qp_backends_give_the_same_closed_loop() {
    use strata::solve::qp::QpBackend;
    let sim = simulation(0.5, 0.8, 20);
    let mut runs = Vec::new();
    for backend in [QpBackend::ActiveSet, QpBackend::Clarabel] {
        let mut settings = robot_settings(SensitivityMethod::Ltv);
        settings.tracking.qp_backend = backend;
        let mut c = EpsacController::new(
            robot_problem(robot_bounds()),
            settings,
            vec![0.0, 0.5, 0.0, 0.0],
        )
        .expect("valid");
        let out = sim.run(&mut c);
        assert!(out.error.is_none());
        assert!(
            out.trajectory
                .steps
                .iter()
                .all(|s| s.status == ControlStatus::Solved)
        );
        runs.push(out.trajectory);
    }
    // The QPs agree to about 1e-7 in scaled moves (40 N m and 20 N m per unit).
    for (a, b) in runs[0].steps.iter().zip(&runs[1].steps) {
        for (u, v) in a.input.iter().zip(&b.input) {
            assert!((u - v).abs() < 1e-4, "t = {}: {u} vs {v}", a.time);
        }
    }
}

#[test]
fn a_hard_output_bound_is_a_constraint_without_slack() {
    // The same reachable bound r ≤ 0.85 as above, declared hard: no slack variable exists,
    // and the bound holds up to the linearisation error of the prediction.
    let bounds = vec![
        Interval {
            low: 0.0,
            high: 270f64.to_radians(),
        },
        Interval {
            low: 0.27,
            high: 0.85,
        },
    ];
    let out = run_with_limits(bounds, vec![OutputLimit::Hard; 2], 0.95, 60);
    assert!(out.error.is_none());
    let r_max = out
        .trajectory
        .steps
        .iter()
        .map(|s| s.outputs[1])
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(r_max <= 0.85 + 1e-3, "r reached {r_max}");
    for s in &out.trajectory.steps {
        let slack = s
            .diagnostics
            .iter()
            .find(|(n, _)| *n == "output_slack")
            .map_or(f64::NAN, |d| d.1);
        assert_eq!(slack.to_bits(), 0.0f64.to_bits(), "t = {}", s.time);
    }
}
