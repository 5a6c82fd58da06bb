//! Validations of the three plant models against the numbers of the specification: CSTR steady
//! states, linearisation and step responses; the two-tank equilibrium relation; the robot's
//! step responses from rest.

use super::{Check, Experiment, ExperimentResult};
use crate::analysis::reduce::max_abs;
use crate::analysis::{NewtonSettings, discrete_step_response, steady_state, zoh_step_response};
use crate::control::HoldController;
use crate::figure::Figure;
use crate::model::{ContinuousDynamics, continuous_jacobians};
use crate::plants::{Cstr, PlantKind, PlantSpec, TwoTank};
use crate::problem::Bounds;
use crate::sim::Simulation;
use crate::strata_error::StrataError;

/// The CSTR validations.
pub(super) const CSTR: Experiment = Experiment {
    id: "cstr-model",
    title: "Van de Vusse CSTR: steady states, linearisation, step responses",
    run: run_cstr,
};

/// The two-tank validation.
pub(super) const TWO_TANK: Experiment = Experiment {
    id: "two-tank-model",
    title: "Two-tank plant: equilibrium relation y1 = (1 + (a/b)^2) y2",
    run: run_two_tank,
};

/// The robot validation.
pub(super) const ROBOT: Experiment = Experiment {
    id: "robot-model",
    title: "1R-1P robot: step responses from rest against the double-integrator formulas",
    run: run_robot,
};

/// The rounded published operating point (c_A, c_B, ϑ, ϑ_K), Newton's starting point.
pub const CSTR_ROUNDED_OPERATING_POINT: [f64; 4] = [2.14, 1.09, 114.2, 112.9];

/// Steady states of the specification, B.6: `(u, x)`.
pub const CSTR_STEADY_STATES: [([f64; 2], [f64; 4]); 4] = [
    (
        [14.19, -1113.5],
        [
            2.140210530131945,
            1.0903043613295518,
            114.1910844205971,
            112.90659291081488,
        ],
    ),
    (
        [13.66640639, -3999.58908628],
        [
            2.7151680961974756,
            1.02349152381595,
            105.50585060677527,
            100.89207582101484,
        ],
    ),
    (
        [12.980148, -5162.95653026],
        [
            2.9749698948511534,
            0.9538445887871554,
            101.14965441367445,
            95.19386291974219,
        ],
    ),
    (
        [32.4, -4730.0],
        [
            3.472779003121984,
            0.7995287859475921,
            107.85195693003712,
            102.39560772368792,
        ],
    ),
];

/// Continuous linearisation at the exact operating point (1/h), specification B.6.
pub const CSTR_A: [[f64; 4]; 4] = [
    [-38.701925, 0.0, -2.64813, 0.0],
    [14.736002, -28.926002, 1.006276, 0.0],
    [123.484476, 57.645576, -35.111444, 30.828516],
    [0.0, 0.0, 86.688, -86.688],
];

/// Input matrix at the exact operating point, specification B.6.
pub const CSTR_B: [[f64; 2]; 4] = [
    [2.959789, 0.0],
    [-1.090304, 0.0],
    [-9.291084, 0.0],
    [0.0, 0.1],
];

/// Unit-step response of c_B at Ts = 20 s (zero-order hold), k = 1..5, to V̇/V_R then Q̇_K.
pub const CSTR_STEP_CB: [[f64; 5]; 2] = [
    [-0.005114, -0.008611, -0.010848, -0.012124, -0.012679],
    [6.849e-08, 4.275e-07, 1.136e-06, 2.138e-06, 3.340e-06],
];

/// Steady-state tolerance: relative error of each state against SPEC B.6 (given to 16 digits;
/// Newton in double precision reaches about 1e-15).
const STEADY_RELATIVE_TOLERANCE: f64 = 1e-9;
/// Residual tolerance: every component of |f| (SPEC B.6 reports below 1e-12; terms are of
/// order 100).
const STEADY_RESIDUAL_TOLERANCE: f64 = 1e-9;
/// Linearisation: the published entries have 6 decimals, so 1e-5 relative is tight but fair.
const LINEARISATION_RELATIVE_TOLERANCE: f64 = 1e-5;
/// Step coefficients are published with 4 significant digits.
const STEP_RELATIVE_TOLERANCE: f64 = 1e-3;

/// Largest relative error `|m − e|/|e|` (absolute `|m|` where `e = 0`); NaN if any measured
/// value is NaN, and NaN when the lengths differ (a missing value must not pass).
fn max_relative_error(measured: &[f64], expected: &[f64]) -> f64 {
    if measured.len() != expected.len() {
        return f64::NAN;
    }
    max_abs(measured.iter().zip(expected).map(|(m, e)| {
        if e.abs() > 0.0 {
            (m - e).abs() / e.abs()
        } else {
            m.abs()
        }
    }))
}

fn run_cstr() -> Result<ExperimentResult, StrataError> {
    let model = Cstr::default();
    let mut result = ExperimentResult::default();
    for (i, (u, expected)) in CSTR_STEADY_STATES.iter().enumerate() {
        let ss = steady_state(
            &model,
            u,
            &CSTR_ROUNDED_OPERATING_POINT,
            NewtonSettings::default(),
        );
        let label = format!("u = ({}, {})", u[0], u[1]);
        result.checks.push(
            Check::at_most(
                &format!("cstr/steady-state-{}/relative-error", i + 1),
                STEADY_RELATIVE_TOLERANCE,
                max_relative_error(&ss.state, expected),
            )
            .with_detail(format!(
                "{label}: Newton from (2.14, 1.09, 114.2, 112.9), {} iterations; max over states of |x − x_SPEC|/|x_SPEC|",
                ss.iterations
            ))
            .chosen("limit 1e-9 on the relative error against the SPEC B.6 steady state (derived there by Newton from the published rounded operating point, given to 16 digits)"),
        );
        result.checks.push(
            Check::at_most(
                &format!("cstr/steady-state-{}/residual", i + 1),
                STEADY_RESIDUAL_TOLERANCE,
                ss.residual,
            )
            .with_detail(format!("{label}: max_i |f_i(x, u)| in 1/h units"))
            .chosen("limit 1e-9 (1/h); SPEC B.6 reaches below 1e-12 with terms of order 100"),
        );
    }
    let (u0, x0) = CSTR_STEADY_STATES[0];
    let (a, b) = continuous_jacobians(&model, &x0, &u0);
    let a_flat: Vec<f64> = (0..4)
        .flat_map(|i| (0..4).map(move |j| (i, j)))
        .map(|(i, j)| a[(i, j)])
        .collect();
    let a_pub: Vec<f64> = CSTR_A.iter().flatten().copied().collect();
    let b_flat: Vec<f64> = (0..4)
        .flat_map(|i| (0..2).map(move |j| (i, j)))
        .map(|(i, j)| b[(i, j)])
        .collect();
    let b_pub: Vec<f64> = CSTR_B.iter().flatten().copied().collect();
    result.checks.push(
        Check::at_most(
            "cstr/linearisation/A",
            LINEARISATION_RELATIVE_TOLERANCE,
            max_relative_error(&a_flat, &a_pub),
        )
        .with_detail("max relative error over the entries of A = ∂f/∂x at the exact operating point (absolute for the zero entries)")
        .chosen("limit 1e-5 relative against the SPEC B.6 test vector A (derived there from the published model, given to 6 decimals)"),
    );
    result.checks.push(
        Check::at_most(
            "cstr/linearisation/B",
            LINEARISATION_RELATIVE_TOLERANCE,
            max_relative_error(&b_flat, &b_pub),
        )
        .with_detail("max relative error over the entries of B = ∂f/∂u")
        .chosen("limit 1e-5 relative against the SPEC B.6 test vector B (derived there from the published model, given to 6 decimals)"),
    );
    let ts_hours = 20.0 / model.info().seconds_per_time_unit;
    let c_b = [0.0, 1.0, 0.0, 0.0];
    for (input, name) in [(0, "dilution"), (1, "Q_K")] {
        let g = zoh_step_response(&a, &b, &c_b, input, ts_hours, 5);
        result.checks.push(
            Check::at_most(
                &format!("cstr/step-response-c_B/{name}"),
                STEP_RELATIVE_TOLERANCE,
                max_relative_error(&g, &CSTR_STEP_CB[input]),
            )
            .with_detail(format!(
                "k = 1..5 at Ts = 20 s, zero-order hold of the linearisation; measured {}",
                format_list(&g)
            ))
            .chosen("limit 1e-3 relative against the SPEC B.6 unit-step coefficients (derived there from the linearisation, given to 4 significant digits)"),
        );
    }
    let mut eig: Vec<f64> = a.complex_eigenvalues().iter().map(|z| z.re).collect();
    eig.sort_by(f64::total_cmp);
    result.notes.push(format!(
        "Eigenvalues of A at the operating point (1/h): {} (specification: −117.8, −37.44, −20.52, −13.66).",
        format_list(&eig)
    ));
    Ok(result)
}

fn format_list(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v:.4e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Simulated samples for the two-tank to settle at its equilibrium (slowest time constant is a
/// few hundred samples).
const TWO_TANK_SETTLE_STEPS: usize = 6000;

fn run_two_tank() -> Result<ExperimentResult, StrataError> {
    let tank = TwoTank::default();
    let y2_target = 30.0;
    let u_ss = tank.equilibrium_input(y2_target);
    let plant = PlantSpec::new(PlantKind::TwoTank).build()?;
    let bounds = Bounds::unbounded(plant.info());
    let sim = Simulation::new(plant, vec![80.0, 0.0], vec![u_ss], TWO_TANK_SETTLE_STEPS)?;
    let mut hold = HoldController::new(vec![u_ss])?;
    let outcome = sim.run(&mut hold);
    if let Some(e) = outcome.error {
        return Err(e.into());
    }
    let last = &outcome.trajectory.final_state;
    let mut result = ExperimentResult::default();
    result.checks.push(
        Check::absolute("two-tank/equilibrium/y2", y2_target, last[1], 0.005).with_detail(format!(
            "hold u = a·√30/c = {u_ss:.4} % for {TWO_TANK_SETTLE_STEPS} s from (80, 0); a = 0.1911"
        ))
        .derived("y2 = 30 % is the equilibrium of the held input a·√30/c (eq. 5-2 at rest, SPEC A.1); tolerance 0.005 % chosen for a settled simulation"),
    );
    result.checks.push(
        Check::absolute("two-tank/equilibrium/y1", 51.991, last[0], 0.005)
            .with_detail("relation y1 = (1 + (a/b)²)·y2 at y2 = 30 with a = 0.1911, b = 0.2232")
            .derived("SPEC A.1: the equilibrium relation at y2 = 30 gives y1 = 51.991 (the chapter prints 51.99, Fig. 13); tolerance 0.005 % chosen"),
    );
    result.checks.push(
        Check::relative(
            "two-tank/equilibrium/relation",
            tank.equilibrium_y1(last[1]),
            last[0],
            1e-6,
        )
        .with_detail("simulated y1 against (1 + (a/b)²)·(simulated y2)")
        .derived("SPEC A.1 equilibrium relation evaluated at the simulated y2; 1e-6 relative chosen for a settled simulation"),
    );
    let mut printed = TwoTank::default();
    printed.outflow_coefficient = crate::plants::OUTFLOW_COEFFICIENT_AS_PRINTED;
    let y1_printed = printed.equilibrium_y1(y2_target);
    result.checks.push(
        Check::holds("two-tank/printed-a-contradicts-g1", y1_printed < 40.0).with_detail(format!(
            "with the printed a = 0.1191, y2 = 30 needs y1 = {y1_printed:.3} %, outside g1 = [40, 60] %, so the chapter's results need a = 0.1911"
        ))
        .derived("SPEC A.1: with a = 0.1191 the equilibrium at y2 = 30 is y1 = 38.5, outside g1 = [40, 60]"),
    );
    let mut figure = Figure::standard(
        "two_tank_equilibrium",
        "Two-tank plant, constant valve opening to y2 = 30 %",
        outcome.trajectory,
        &bounds,
        &[],
    );
    figure.trajectory.steps.truncate(1500);
    result.figures.push(figure);
    Ok(result)
}

/// Samples compared for the rotational channel: r barely moves there, so the nonlinear response
/// stays within 1e-3 of the double integrator.
const ROBOT_PHI_SAMPLES: usize = 5;
/// Samples compared for the radial channel (exact double integrator with T1 = 0).
const ROBOT_R_SAMPLES: usize = 10;

fn run_robot() -> Result<ExperimentResult, StrataError> {
    let robot = PlantSpec::new(PlantKind::Robot).build()?;
    let ts = robot.sample_time();
    let r0 = 0.8;
    let x0 = [0.0, r0, 0.0, 0.0];
    let u0 = [0.0, 0.0];
    let (m, j, rho) = (1.0, 6.4314, 1.0);
    let mut result = ExperimentResult::default();
    let phi = discrete_step_response(robot.as_ref(), &x0, &u0, 0, 0, 1.0, ROBOT_PHI_SAMPLES);
    let phi_ref: Vec<f64> = (1..=ROBOT_PHI_SAMPLES)
        .map(|k| (k as f64 * ts).powi(2) / (2.0 * (j + m * r0 * r0)))
        .collect();
    result.checks.push(
        Check::relative("robot/step-phi/g1", 7.0707e-4, phi[0], 1e-4)
            .with_detail("φ after one sample of a unit T1 step from rest at r0 = 0.8")
            .derived("SPEC B.5: double integrator g_1 = Ts²/(2 (J + m r0²)) = 7.0707e-4 at r0 = 0.8, Ts = 0.1; 1e-4 relative chosen (5 printed digits)"),
    );
    result.checks.push(
        Check::at_most(
            "robot/step-phi/k1-5",
            1e-3,
            max_relative_error(&phi, &phi_ref),
        )
        .with_detail("max relative deviation of the nonlinear φ response from (k Ts)²/(2 (J + m r0²)), k = 1..5")
        .chosen("limit 1e-3: over 5 samples r barely moves, so the nonlinear φ channel stays close to the SPEC B.5 double integrator"),
    );
    let r = discrete_step_response(robot.as_ref(), &x0, &u0, 1, 1, 1.0, ROBOT_R_SAMPLES);
    let r_ref: Vec<f64> = (1..=ROBOT_R_SAMPLES)
        .map(|k| (k as f64 * ts).powi(2) / (2.0 * rho * m))
        .collect();
    result.checks.push(
        Check::relative("robot/step-r/g1", 5e-3, r[0], 1e-9)
            .with_detail("r − r0 after one sample of a unit T2 step from rest")
            .derived("SPEC B.5: double integrator g_1 = Ts²/(2 ρ m) = 5e-3 at Ts = 0.1; exact for the r channel with T1 = 0, so 1e-9 relative"),
    );
    result.checks.push(
        Check::at_most("robot/step-r/k1-10", 1e-9, max_relative_error(&r, &r_ref)).with_detail(
            "with T1 = 0 the radial channel is exactly a double integrator; RK4 integrates it exactly",
        )
        .chosen("limit 1e-9: SPEC B.5, the r channel is exactly the double integrator (k Ts)²/(2 ρ m), so only rounding remains"),
    );
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_relative_error_propagates_nan() {
        let expected = [1.0, 2.0, 0.0];
        assert!(max_relative_error(&[f64::NAN, 2.0, 0.0], &expected).is_nan());
        assert!(max_relative_error(&[1.0, 2.0, f64::NAN], &expected).is_nan());
        assert!(max_relative_error(&[1.0, 2.0], &expected).is_nan());
        assert!((max_relative_error(&[1.1, 2.0, 0.0], &expected) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_nan_steady_state_fails_its_checks() {
        let ss = steady_state(
            &Cstr::default(),
            &CSTR_STEADY_STATES[0].0,
            &[f64::NAN, 1.09, 114.2, 112.9],
            NewtonSettings::default(),
        );
        let error = max_relative_error(&ss.state, &CSTR_STEADY_STATES[0].1);
        assert!(!Check::at_most("x", STEADY_RELATIVE_TOLERANCE, error).pass);
        assert!(!Check::at_most("x", STEADY_RESIDUAL_TOLERANCE, ss.residual).pass);
    }
}
