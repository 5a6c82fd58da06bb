//! Standard NMPC: settings errors name the field; the Hessian and gradient choices solve the
//! same problem; PANOC's augmented Lagrangian keeps a hard output bound and reaches the SQP's
//! cost; time budgets and bad measurements end a step with a status and a safe input.

use strata::control::{ControlStatus, Observation};
use strata::scenario::{Scenario, ScenarioError};
use strata::sim::{RunComparison, Trajectory, comparison_weights};

const ROBOT: &str = include_str!("../../../scenarios/robot/nmpc_setpoint.toml");

fn replaced(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the scenario");
    text.replacen(from, to, 1)
}

fn with_keys(keys: &str) -> String {
    replaced(
        ROBOT,
        "[controller.epsac]",
        &format!("{keys}\n[controller.epsac]"),
    )
}

fn field(text: &str) -> String {
    match Scenario::from_toml_str(text, "nmpc.toml").and_then(|s| s.build()) {
        Ok(_) => panic!("the scenario should be rejected"),
        Err(ScenarioError::Invalid { field, .. }) => field,
        Err(other) => format!("parse: {other}"),
    }
}

fn run(text: &str) -> Trajectory {
    let mut built = Scenario::from_toml_str(text, "nmpc.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.trajectory
}

fn cost(t: &Trajectory) -> f64 {
    let bounds = strata::catalogue::robot_bounds();
    let (gamma, _) = comparison_weights(None, 2, 2);
    RunComparison::of(t, &bounds, &gamma, &[0.01, 0.01]).cost
}

/// The largest difference of two CSTR runs' inputs, as a fraction of each input's range
/// (V̇/V_R 32 1/h, Q̇_K 9000 kJ/h).
fn cstr_input_difference(a: &Trajectory, b: &Trajectory) -> f64 {
    let ranges = [32.0, 9000.0];
    a.steps
        .iter()
        .zip(&b.steps)
        .flat_map(|(a, b)| {
            a.input
                .iter()
                .zip(&b.input)
                .zip(ranges)
                .map(|((x, y), r)| (x - y).abs() / r)
        })
        .fold(0.0f64, f64::max)
}

/// `(time, status, iterations)` of the steps that did not end `solved`.
fn unsolved(t: &Trajectory) -> Vec<(f64, ControlStatus, usize)> {
    t.steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .map(|s| (s.time, s.status, s.iterations))
        .collect()
}

#[test]
fn bad_settings_name_the_field() {
    for (keys, expected) in [
        ("gradient = \"reverse\"", "controller.gradient"),
        ("hessian = \"newton\"", "controller.hessian"),
        ("step_test = \"residual\"", "controller.step_test"),
        ("tolerance = 0.0", "controller.tolerance"),
        ("kkt_tolerance = -1.0", "controller.kkt_tolerance"),
        ("hybrid_switch = 1.0", "controller.hybrid_switch"),
        ("hybrid_switch = 0.0", "controller.hybrid_switch"),
        ("hybrid_rate = 1.0", "controller.hybrid_rate"),
        ("proximal_weight = -1e-6", "controller.proximal_weight"),
        ("proximal_weight = nan", "controller.proximal_weight"),
        ("armijo = 0.7", "controller.armijo"),
        ("max_iterations = 0", "controller.max_iterations"),
        ("max_duration = -1.0", "controller.max_duration"),
        (
            "nlp_solver = \"panoc\"\npanoc_constraint_tolerance = 0.0",
            "controller.panoc_constraint_tolerance",
        ),
        (
            "nlp_solver = \"panoc\"\npanoc_max_outer_iterations = 0",
            "controller.panoc_max_outer_iterations",
        ),
    ] {
        assert_eq!(field(&with_keys(keys)), expected, "{keys}");
    }
    let long = replaced(ROBOT, "control_horizon = 2 ", "control_horizon = 11 ");
    assert_eq!(field(&long), "problem.control_horizon");
    let blocks = replaced(
        ROBOT,
        "control_horizon = 2 ",
        "control_horizon = 2\nblock = 6 ",
    );
    assert_eq!(field(&blocks), "problem.block");
    let stair = replaced(ROBOT, "control_horizon = 2 ", "stair_constant = 0.85 ");
    assert_eq!(field(&stair), "problem.parametrization");
}

#[test]
fn hessians_and_gradients_solve_the_same_problem() {
    let gauss_newton = run(ROBOT);
    let bfgs = run(&with_keys("hessian = \"bfgs\""));
    let forward = run(&with_keys("gradient = \"forward\""));
    assert!(
        gauss_newton
            .steps
            .iter()
            .all(|s| s.status == ControlStatus::Solved)
    );
    let (cg, cb, cf) = (cost(&gauss_newton), cost(&bfgs), cost(&forward));
    assert!(
        (cb - cg).abs() < 1e-2 * cg,
        "BFGS {cb} against Gauss-Newton {cg}"
    );
    // The two gradients are equal to rounding: the loops agree closely.
    assert!(
        (cf - cg).abs() < 1e-9 * cg,
        "forward {cf} against adjoint {cg}"
    );
    let largest = gauss_newton
        .steps
        .iter()
        .zip(&forward.steps)
        .flat_map(|(a, b)| a.input.iter().zip(&b.input).map(|(x, y)| (x - y).abs()))
        .fold(0.0f64, f64::max);
    assert!(largest < 1e-6, "inputs differ by {largest}");
}

/// The robot with a hard bound r ≤ 0.75 below the reference 0.8, which binds in closed loop.
fn with_hard_bound(text: &str) -> String {
    replaced(
        text,
        "r = [0.27, 1.0] ",
        "r = { range = [0.27, 0.75], soft = false } ",
    )
}

#[test]
fn the_sqp_solves_every_step_on_an_active_hard_output_bound() {
    // At the bound the QP leaves its linearised row within its feasibility tolerance; the
    // merit does not count that, so the line search accepts the QP's steps there.
    let sqp = run(&with_hard_bound(ROBOT));
    let unsolved = unsolved(&sqp);
    assert!(unsolved.is_empty(), "unsolved: {unsolved:?}");
    let highest = sqp
        .steps
        .iter()
        .map(|s| s.outputs[1])
        .fold(0.0f64, f64::max);
    assert!(
        highest > 0.749 && highest <= 0.75 + 1e-8,
        "r up to {highest}"
    );
}

#[test]
fn panoc_keeps_a_hard_output_bound_and_reaches_the_sqp_cost() {
    let hard = with_hard_bound(&replaced(ROBOT, "duration = 10.0", "duration = 3.0"));
    let sqp = run(&hard);
    let panoc = run(&replaced(
        &hard,
        "[controller.epsac]",
        "nlp_solver = \"panoc\"\ntolerance = 1e-9\n[controller.epsac]",
    ));
    let highest = |t: &Trajectory| t.steps.iter().map(|s| s.outputs[1]).fold(0.0f64, f64::max);
    assert!(
        highest(&sqp) > 0.749,
        "the bound does not bind: r ≤ {}",
        highest(&sqp)
    );
    assert!(
        highest(&panoc) <= 0.75 + 1e-6,
        "PANOC leaves the bound: r = {}",
        highest(&panoc)
    );
    // Every step ends with an iterate: solved, or at PANOC's iteration cap.
    assert!(
        panoc.steps.iter().all(|s| matches!(
            s.status,
            ControlStatus::Solved | ControlStatus::MaxIterations
        )),
        "a PANOC step failed"
    );
    let (cs, cp) = (cost(&sqp), cost(&panoc));
    assert!(
        (cp - cs).abs() < 1e-3 * cs,
        "PANOC {cp} against the SQP {cs}"
    );
}

#[test]
fn a_time_budget_that_runs_out_is_a_status_with_a_feasible_input() {
    let t = run(&with_keys("max_duration = 1e-9"));
    assert!(t.steps.iter().any(|s| s.status == ControlStatus::OutOfTime));
    let bounds = strata::catalogue::robot_bounds();
    for s in &t.steps {
        for (u, b) in s.input.iter().zip(&bounds.input) {
            assert!(b.contains(*u, 1e-12), "{u} outside {b:?}");
        }
    }
}

#[test]
fn a_non_finite_measurement_holds_the_input() {
    let mut built = Scenario::from_toml_str(ROBOT, "nmpc.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let x = [0.0, 0.5, 0.0, 0.0];
    let w = [std::f64::consts::FRAC_PI_2, 0.8];
    let obs = Observation {
        step: 0,
        time: 0.0,
        outputs: &[0.0, 0.5],
        plant_state: strata::observation::PlantState::new(&x),
        previous_input: &[0.0, 0.0],
        reference: &w,
        measured_disturbances: &[],
    };
    let first = built.controller.compute(&obs).expect("step");
    assert_eq!(first.status, ControlStatus::Solved);
    let bad = Observation {
        outputs: &[f64::NAN, 0.5],
        previous_input: &[3.0, -2.0],
        ..obs
    };
    let out = built
        .controller
        .compute(&bad)
        .expect("a status, not an error");
    assert_eq!(out.status, ControlStatus::NumericalFailure);
    assert_eq!(out.input, vec![3.0, -2.0]);
}

/// do-mpc's CSTR example with no move weights (λ = 0) and no Hessian regularisation.
fn rank_deficient_do_mpc(keys: &str) -> String {
    let text = include_str!("../../../bench/peers/dompc_cstr.toml")
        .replace("move_weights = { dilution = 1e-5, Q_K = 2.5e-10 }", "")
        .replace(
            "[controller.nmpc]\ntolerance = 1e-8",
            &format!("[controller.nmpc]\ntolerance = 1e-8\nhessian_regularisation = 0.0\n{keys}"),
        );
    assert!(!text.contains("move_weights") && text.contains("hessian_regularisation = 0.0"));
    text
}

/// do-mpc's CSTR example with λ = 0, no Hessian regularisation and no proximal term: 40 free
/// moves for one tracked output make the Gauss–Newton Hessian `GᵀG` singular, and the dense
/// QP stops with `not_convex` (without the rescue every step failed, c_B stuck at 0.31). The
/// QP rescue (more regularisation, then the interior-point backend) must carry every step.
#[test]
fn nmpc_solves_every_step_of_the_rank_deficient_do_mpc_example_through_the_qp_rescue() {
    let text = rank_deficient_do_mpc("proximal_weight = 0.0");
    let trajectory = run(&text);
    assert_eq!(trajectory.len(), 50);
    let not_numerical: Vec<_> = trajectory
        .steps
        .iter()
        .filter(|s| {
            !matches!(
                s.status,
                ControlStatus::Solved | ControlStatus::MaxIterations | ControlStatus::NotConverged
            )
        })
        .map(|s| (s.time, s.status))
        .collect();
    assert!(not_numerical.is_empty(), "failed steps: {not_numerical:?}");
    let rescued = trajectory
        .steps
        .iter()
        .filter(|s| {
            s.diagnostics
                .iter()
                .any(|(name, v)| *name == "qp_rescue" && *v > 0.0)
        })
        .count();
    assert!(
        rescued > 0,
        "no step needed the rescue: the case is not rank deficient"
    );
    let final_c_b = trajectory
        .steps
        .last()
        .map(|s| s.outputs[1])
        .unwrap_or(f64::NAN);
    assert!((final_c_b - 0.6).abs() < 1e-3, "c_B ends at {final_c_b}");
}

/// The rank-deficient cases with the default settings (λ = 0, N2 = Nu = 20, two inputs for one
/// tracked output, no Hessian regularisation): the proximal term makes each sample's optimum
/// unique, and every step ends `solved` — CSTR (a) and do-mpc's example.
#[test]
fn nmpc_solves_every_step_of_the_rank_deficient_cases_with_its_defaults() {
    let cstr_a = replaced(
        include_str!("../../../scenarios/cstr/nmpc_setpoint_n20.toml"),
        "[controller.nmpc]\n",
        "[controller.nmpc]\nhessian_regularisation = 0.0\n",
    );
    for (label, text) in [
        ("CSTR (a)", cstr_a),
        ("do-mpc's example", rank_deficient_do_mpc("")),
    ] {
        let trajectory = run(&text);
        let unsolved = unsolved(&trajectory);
        assert!(unsolved.is_empty(), "{label}: {unsolved:?}");
        assert!(
            trajectory.len() >= 30,
            "{label}: {} steps",
            trajectory.len()
        );
    }
}

/// The NMPC + EKF campaign's plant with every uncertain parameter at its "+" extreme: Gauss–
/// Newton alone zigzags to the 50-iteration cap in some steps (nonzero residuals: the plant is
/// not the model); the default hybrid Hessian (BFGS from Gauss–Newton once it is slow) ends
/// every step `solved`, and its BFGS is what did it.
#[test]
fn the_hybrid_hessian_solves_the_steps_gauss_newton_leaves_at_the_cap() {
    let sweep = strata::sweep::Sweep::from_toml_str(
        include_str!("../../../scenarios/cstr/nmpc_ekf_sweep.toml"),
        "nmpc_ekf_sweep.toml",
    )
    .expect("the campaign reads");
    let plant = sweep.variant(0).expect("variant 0");
    assert!(
        plant.values.iter().all(|(_, v)| v == "+"),
        "{:?}",
        plant.values
    );
    let gauss_newton = strata::sweep::with_keys(
        &plant.text,
        &[("controller.hessian".into(), "gauss_newton".into())],
    )
    .expect("the key sets");
    let at_cap = |t: &Trajectory| {
        t.steps
            .iter()
            .filter(|s| s.status == ControlStatus::MaxIterations)
            .count()
    };
    let plain = run(&gauss_newton);
    let hybrid = run(&plant.text);
    assert!(at_cap(&plain) > 0, "Gauss-Newton alone reached no cap here");
    let unsolved = unsolved(&hybrid);
    assert!(unsolved.is_empty(), "hybrid: {unsolved:?}");
    let bfgs: f64 = hybrid
        .steps
        .iter()
        .flat_map(|s| s.diagnostics.iter())
        .filter(|(n, _)| *n == "bfgs_iterations")
        .map(|(_, v)| v)
        .sum();
    assert!(bfgs > 0.0, "the hybrid never switched to BFGS");
}

/// With λ = 0 on the EKF's estimate (the study's Fig. 2 events), Gauss–Newton's plan slides
/// along the valley of near-optimal plans and Q̇_K swings between its bounds from sample to
/// sample; the default proximal term keeps each sample's plan near the previous one: the input's
/// total variation Σ|ΔQ̇_K| at least halves, at about the same tracking (IAE of c_B within 10 %).
#[test]
fn the_proximal_term_keeps_the_plan_near_the_previous_one() {
    let text = include_str!("../../../scenarios/cstr/nmpc_ekf_fig2.toml");
    let without = run(&replaced(
        text,
        "[controller]\n",
        "[controller]\nproximal_weight = 0.0\n",
    ));
    let with = run(text);
    let variation = |t: &Trajectory| {
        t.steps
            .windows(2)
            .map(|w| (w[1].input[1] - w[0].input[1]).abs())
            .sum::<f64>()
    };
    let iae = |t: &Trajectory| {
        t.steps
            .iter()
            .map(|s| (s.outputs[1] - s.reference[1]).abs())
            .sum::<f64>()
    };
    let (tv0, tv1) = (variation(&without), variation(&with));
    assert!(tv1 < 0.5 * tv0, "Σ|ΔQ_K| {tv1} with against {tv0} without");
    let (e0, e1) = (iae(&without), iae(&with));
    assert!(e1 < 1.1 * e0, "IAE {e1} with against {e0} without");
}

/// The stationarity residual `‖H·Ũ‖∞` is reported at every SQP step, and `kkt_tolerance`
/// stops on it: on CSTR (b) (N2 = 200, Nu = 3, λ = 0) the run takes fewer SQP iterations
/// with it.
#[test]
fn the_sqp_reports_its_stationarity_and_can_stop_on_it() {
    let text = include_str!("../../../scenarios/cstr/nmpc_setpoint_n200.toml");
    let iterations = |t: &Trajectory| t.steps.iter().map(|s| s.iterations).sum::<usize>();
    let plain = run(text);
    let stopped = run(&text.replacen(
        "[controller.nmpc]\n",
        "[controller.nmpc]\nkkt_tolerance = 1e-6\n",
        1,
    ));
    let stationarity = |t: &Trajectory, k: usize| {
        t.steps[k]
            .diagnostics
            .iter()
            .find(|(n, _)| *n == "stationarity")
            .map_or(f64::NAN, |(_, v)| *v)
    };
    assert!((0..plain.len()).all(|k| stationarity(&plain, k).is_finite()));
    assert!(
        iterations(&stopped) < iterations(&plain),
        "{} against {}",
        iterations(&stopped),
        iterations(&plain)
    );
}

/// The contraction step test (the default) stops once two full steps foretell that the new
/// iterate is within the tolerance of the solution: on CSTR (b) (N2 = 200, Nu = 3, λ = 0,
/// tolerance 1e-8), where Gauss–Newton converges linearly, the run takes fewer SQP iterations
/// than with the step test alone, every step still `solved`, the inputs the same to 1e-6 of
/// their ranges.
#[test]
fn the_contraction_test_saves_the_confirming_iteration() {
    let text = include_str!("../../../scenarios/cstr/nmpc_setpoint_n200.toml");
    let iterations = |t: &Trajectory| t.steps.iter().map(|s| s.iterations).sum::<usize>();
    let contraction = run(text);
    let step = run(&text.replacen(
        "[controller.nmpc]\n",
        "[controller.nmpc]\nstep_test = \"step\"\n",
        1,
    ));
    for t in [&contraction, &step] {
        assert!(unsolved(t).is_empty(), "{:?}", unsolved(t));
    }
    assert!(
        iterations(&contraction) < iterations(&step),
        "{} against {}",
        iterations(&contraction),
        iterations(&step)
    );
    let largest = cstr_input_difference(&contraction, &step);
    assert!(largest < 1e-6, "inputs differ by {largest} of the range");
}

/// do-mpc's CSTR example as the peers run it: T_R ≤ 140 is soft with the linear weight 100,
/// and T_R rides on it. The QP's slack may end a rounding step below zero (its sign row holds
/// to the feasibility tolerance); counted at its linear weight that slack once predicted a
/// decrease of 4.7e-8 that no plan gives, and the line search failed the step
/// (`not_converged` at 594 s). The prediction counts a negative slack as zero: every step
/// ends `solved`.
#[test]
fn a_slack_below_zero_predicts_no_decrease() {
    let trajectory = run(include_str!("../../../bench/peers/dompc_cstr.toml"));
    let unsolved = unsolved(&trajectory);
    assert!(unsolved.is_empty(), "{unsolved:?}");
}

/// Two first-order lags in series, linear: the SQP's QP is the problem itself (Gauss–Newton is
/// exact for linear residuals), so one full step reaches the optimum.
const LINEAR_LAGS: &str = r#"
name = "linear_lags"
duration = 30.0

[plant]
kind = "equations"
name = "linear_lags"
sample_time = 1.0
substeps = 4
states = [{ name = "x1" }, { name = "x2" }]
inputs = [{ name = "u1" }, { name = "u2" }]
outputs = [{ name = "y1" }, { name = "y2" }]
[plant.der]
x1 = "-x1 + u1"
x2 = "0.5*x1 - 0.5*x2 + u2"
[plant.output]
y1 = "x1"
y2 = "x2"

[initial]
state = { x1 = 0.0, x2 = 0.0 }
input = { u1 = 0.0, u2 = 0.0 }
reference = { y1 = 1.0, y2 = 2.5 }

[bounds.input]
u1 = [-2.0, 2.0]
u2 = [-0.8, 0.8]

[problem]
prediction_horizon = 10
control_horizon = 3
[problem.tracking]
output_weights = { y1 = 1.0, y2 = 1.0 }
move_weights = { u1 = 0.1, u2 = 0.1 }

[controller]
kind = "nmpc"
[controller.nmpc]
tolerance = 1e-10
hessian_regularisation = 0.0     # the QP's Hessian exact: its step is the Newton step
"#;

/// The KKT test before the QP (`kkt_tolerance`): after a full step of a QP whose rows are the
/// moves' own (input bounds), the last QP's multipliers certify the new iterate without a new
/// QP. On a linear problem the first step is the solution, so every sample ends after one QP
/// (the step test alone needs the second, confirming one), with the same inputs, the input
/// bounds active in some samples.
#[test]
fn the_kkt_test_before_the_qp_ends_a_linear_problem_after_one_qp() {
    let plain = run(LINEAR_LAGS);
    let kkt = run(&replaced(
        LINEAR_LAGS,
        "tolerance = 1e-10",
        "tolerance = 1e-10\nkkt_tolerance = 1e-10",
    ));
    for t in [&plain, &kkt] {
        assert!(unsolved(t).is_empty(), "{:?}", unsolved(t));
    }
    assert!(kkt.steps.iter().all(|s| s.iterations == 1), "{:?}", {
        kkt.steps.iter().map(|s| s.iterations).collect::<Vec<_>>()
    });
    let confirmed = plain.steps.iter().filter(|s| s.iterations >= 2).count();
    assert!(confirmed >= 10, "{confirmed} samples took a confirming QP");
    assert!(
        plain.steps.iter().any(|s| (s.input[1] - 0.8).abs() < 1e-12),
        "an input bound is active"
    );
    let largest = plain
        .steps
        .iter()
        .zip(&kkt.steps)
        .flat_map(|(a, b)| a.input.iter().zip(&b.input).map(|(x, y)| (x - y).abs()))
        .fold(0.0f64, f64::max);
    assert!(largest < 1e-9, "inputs differ by {largest}");
}

/// The same test on CSTR (a) (N2 = Nu = 20, λ = 0, tolerance 1e-8 on the step): with
/// `kkt_tolerance = 1e-8` the SQP stops where acados stops, before the QP that would confirm
/// the iterate: fewer QPs, every step `solved`, the same closed loop to rounding.
#[test]
fn the_kkt_test_before_the_qp_saves_the_confirming_qp_on_the_cstr() {
    let text = include_str!("../../../scenarios/cstr/nmpc_setpoint_n20.toml");
    let iterations = |t: &Trajectory| t.steps.iter().map(|s| s.iterations).sum::<usize>();
    let plain = run(text);
    let kkt = run(&replaced(
        text,
        "[controller.nmpc]\n",
        "[controller.nmpc]\nkkt_tolerance = 1e-8\n",
    ));
    for t in [&plain, &kkt] {
        assert!(unsolved(t).is_empty(), "{:?}", unsolved(t));
    }
    assert!(
        10 * iterations(&kkt) <= 7 * iterations(&plain),
        "{} QPs against {}",
        iterations(&kkt),
        iterations(&plain)
    );
    let largest = cstr_input_difference(&plain, &kkt);
    // The stop leaves the plan a few 1e-6 (scaled) along the weak directions of λ = 0.
    assert!(largest < 1e-4, "inputs differ by {largest} of the range");
    let c_b = |t: &Trajectory| t.steps.iter().map(|s| s.outputs[1]).collect::<Vec<_>>();
    let output_difference = c_b(&plain)
        .iter()
        .zip(c_b(&kkt))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    assert!(
        output_difference < 1e-7,
        "c_B differs by {output_difference}"
    );
}
