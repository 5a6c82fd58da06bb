//! The matrix `G` of nonlinear EPSAC (SPEC B.3): the CSTR step coefficients from the LTI
//! linearisation (SPEC B.6 test vectors); LTI, LTV and perturbation at the operating point with
//! the input held (equal there by construction); and on moving trajectories, where only the
//! LTV matrix is the sensitivity of the nonlinear prediction.

use nalgebra::DMatrix;

use super::epsac_moving::{Horizons, PlanSensitivity, plan_matrix};
use super::{CSTR_OPERATING_INPUT as CSTR_INPUT, CSTR_OPERATING_STATE as CSTR_STATE};
use super::{Check, Experiment, ExperimentResult};
use crate::analysis::reduce::{max_abs, max_of};
use crate::control::SensitivityMethod;
use crate::control::epsac::prediction_matrix;
use crate::plants::{PlantKind, PlantSpec};
use crate::problem::Horizon;
use crate::strata_error::StrataError;

/// The `G` test vectors.
pub(super) const PREDICTION_MATRIX: Experiment = Experiment {
    id: "epsac-g-vectors",
    title: "EPSAC G matrix: CSTR step coefficients from the LTI linearisation; LTI vs LTV vs perturbation",
    run: run_prediction_matrix,
};

/// Unit-step response coefficients of c_B at Ts = 20 s, k = 1..5 (SPEC B.6).
const STEP_DILUTION: [f64; 5] = [-0.005114, -0.008611, -0.010848, -0.012124, -0.012679];
const STEP_COOLING: [f64; 5] = [6.849e-08, 4.275e-07, 1.136e-06, 2.138e-06, 3.340e-06];
/// The SPEC's step coefficients are printed to 4 significant digits.
const STEP_COEFFICIENT_TOLERANCE: f64 = 1e-3;
/// Relative perturbation step of the finite-difference matrices.
const RELATIVE_STEP: f64 = 1e-6;
/// LTV against perturbation on a moving trajectory: both are the sensitivity of the same
/// nonlinear prediction, so they differ only by the finite-difference error (forward
/// differences with a 1e-6 relative step: about 1e-6 relative), checked with a 10× margin.
const LTV_MATCH: f64 = 1e-5;
/// LTI against perturbation on a moving trajectory: the LTI matrix must be measurably wrong
/// there (at least 10 % in its worst entry), otherwise the trajectory is not moving enough to
/// tell the two apart and the LTV check above proves nothing.
const LTI_MISMATCH: f64 = 0.1;

/// Largest relative deviation of `other` from `reference` over all entries; entries below
/// 1e-6 of the largest reference entry are compared against that floor. NaN if any entry is
/// NaN or the shapes differ.
fn relative_deviation(reference: &DMatrix<f64>, other: &DMatrix<f64>) -> f64 {
    if reference.shape() != other.shape() {
        return f64::NAN;
    }
    let scale = max_abs(reference.iter().copied());
    max_of(
        reference
            .iter()
            .zip(other.iter())
            .map(|(a, b)| (a - b).abs() / a.abs().max(1e-6 * scale)),
    )
}

fn run_prediction_matrix() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    step_coefficients(&mut result)?;
    held_input(&mut result)?;
    robot_moving(&mut result)?;
    cstr_moving(&mut result)?;
    Ok(result)
}

fn step_coefficients(result: &mut ExperimentResult) -> Result<(), StrataError> {
    let model = PlantSpec::new(PlantKind::Cstr).build()?;
    let step_cost = Horizon::new(5, 1);
    let g = prediction_matrix(
        model.as_ref(),
        &CSTR_STATE,
        &CSTR_INPUT,
        &step_cost,
        SensitivityMethod::Lti,
        RELATIVE_STEP,
    )?;
    let p = model.info().output_dim();
    let c_b = 1;
    for k in 0..5 {
        let row = k * p + c_b;
        for (input, published, column) in [
            ("dilution", STEP_DILUTION[k], 0),
            ("Q_K", STEP_COOLING[k], 1),
        ] {
            result.checks.push(
                Check::relative(
                    &format!("cstr/g-lti/c_B-{input}/g{}", k + 1),
                    published,
                    g[(row, column)],
                    STEP_COEFFICIENT_TOLERANCE,
                )
                .with_detail("G column of the LTI linearisation (RK4, 4 substeps) at the operating point, N1 = 1, Nu = 1: unit-step coefficients of c_B (SPEC B.6, printed to 4 digits)")
                .derived(format!("SPEC B.6 test vector, computed there from the zero-order hold of the published model's linearisation (the study prints no coefficients): unit-step response of c_B to {input} at Ts = 20 s, k = {}; tolerance 1e-3 relative for 4 given digits (chosen)", k + 1)),
            );
        }
    }
    Ok(())
}

fn held_input(result: &mut ExperimentResult) -> Result<(), StrataError> {
    let model = PlantSpec::new(PlantKind::Cstr).build()?;
    let cost = Horizon::new(5, 2);
    let lti = prediction_matrix(
        model.as_ref(),
        &CSTR_STATE,
        &CSTR_INPUT,
        &cost,
        SensitivityMethod::Lti,
        RELATIVE_STEP,
    )?;
    for (method, label) in [
        (SensitivityMethod::Perturbation, "perturbation"),
        (SensitivityMethod::Ltv, "ltv"),
        (SensitivityMethod::LtvDirectional, "ltv-directional"),
    ] {
        let other = prediction_matrix(
            model.as_ref(),
            &CSTR_STATE,
            &CSTR_INPUT,
            &cost,
            method,
            RELATIVE_STEP,
        )?;
        result.checks.push(
            Check::at_most(&format!("cstr/g-lti-vs-{label}"), STEP_COEFFICIENT_TOLERANCE, relative_deviation(&lti, &other))
                .with_detail("max relative deviation over all entries of G (every output, N2 = 5, Nu = 2) at the operating point with the input held; at a steady state with the input held the base trajectory does not move, so LTI and LTV agree by construction (a consistency check of the constructions, not of LTV)")
                .chosen("limit 1e-3: the precision of the SPEC B.6 step coefficients the LTI matrix is checked against"),
        );
    }
    Ok(())
}

/// The robot moving with nonzero velocity (φ̇ = 2 rad/s, ṙ = 0.5 m/s) and both torques held,
/// through the controller's public construction: the base trajectory sweeps φ and r, so the
/// centrifugal and Coriolis terms change along the horizon.
fn robot_moving(result: &mut ExperimentResult) -> Result<(), StrataError> {
    let model = PlantSpec::new(PlantKind::Robot).build()?;
    let state = [0.5, 0.6, 2.0, 0.5];
    let input = [5.0, 2.0];
    let cost = Horizon::new(10, 2);
    let g =
        |method| prediction_matrix(model.as_ref(), &state, &input, &cost, method, RELATIVE_STEP);
    let perturbation = g(SensitivityMethod::Perturbation)?;
    let ltv = g(SensitivityMethod::Ltv)?;
    let lti = g(SensitivityMethod::Lti)?;
    let what = "robot from (φ, r, φ̇, ṙ) = (0.5, 0.6, 2, 0.5), torques (5, 2) N m held, N2 = 10, Nu = 2, Ts = 0.1 s; max relative deviation over all entries of G from the perturbation matrix (forward differences, step 1e-6)";
    moving_checks(result, "robot/g-moving", what, &perturbation, &ltv, &lti);
    Ok(())
}

/// The CSTR away from its steady state with a plan that is not held: the dilution rate ramps
/// from 14.19 to 24.19 1/h and the cooling from −1113.5 to −4113.5 kJ/h over the horizon, from
/// (c_A, c_B, ϑ, ϑ_K) = (3.0, 0.8, 120, 105). Computed from the model layer (`step`,
/// `jacobians`) because the controller's construction takes a held input.
fn cstr_moving(result: &mut ExperimentResult) -> Result<(), StrataError> {
    let model = PlantSpec::new(PlantKind::Cstr).build()?;
    let state = [3.0, 0.8, 120.0, 105.0];
    let horizons = Horizons {
        prediction: 20,
        control: 3,
    };
    let plan: Vec<Vec<f64>> = (0..horizons.prediction)
        .map(|k| {
            let s = k as f64 / (horizons.prediction - 1) as f64;
            vec![14.19 + 10.0 * s, -1113.5 - 3000.0 * s]
        })
        .collect();
    let g = |method| plan_matrix(model.as_ref(), &state, &plan, horizons, method);
    let perturbation = g(PlanSensitivity::Central {
        relative: RELATIVE_STEP,
    });
    let ltv = g(PlanSensitivity::Ltv);
    let lti = g(PlanSensitivity::Lti);
    let what = "CSTR from (3.0, 0.8, 120, 105), dilution ramp 14.19 → 24.19 1/h and Q̇_K ramp −1113.5 → −4113.5 kJ/h over N2 = 20 samples (Ts = 20 s), Nu = 3; max relative deviation over all entries of G from central differences of the nonlinear model (step 1e-6)";
    moving_checks(result, "cstr/g-moving", what, &perturbation, &ltv, &lti);
    Ok(())
}

fn moving_checks(
    result: &mut ExperimentResult,
    prefix: &str,
    what: &str,
    perturbation: &DMatrix<f64>,
    ltv: &DMatrix<f64>,
    lti: &DMatrix<f64>,
) {
    result.checks.push(
        Check::at_most(
            &format!("{prefix}/ltv-matches-perturbation"),
            LTV_MATCH,
            relative_deviation(perturbation, ltv),
        )
        .with_detail(what)
        .chosen("limit 1e-5: ten times the finite-difference error of a 1e-6 relative step; SPEC B.3: along the base trajectory LTV G is the exact sensitivity"),
    );
    result.checks.push(
        Check::at_least(
            &format!("{prefix}/lti-differs-from-perturbation"),
            LTI_MISMATCH,
            relative_deviation(perturbation, lti),
        )
        .with_detail(what)
        .chosen("at least 10 %: shows the trajectory moves enough for LTI (one linearisation at t) to be wrong, so the LTV check above can tell the two apart (SPEC B.3)"),
    );
}
