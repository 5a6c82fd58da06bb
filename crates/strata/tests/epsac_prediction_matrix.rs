//! Test vectors of the `G` construction (SPEC B.5, B.6).

use strata::control::SensitivityMethod;
use strata::control::epsac::prediction_matrix;
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::Horizon;

/// The SPEC's step coefficients are given to 4 significant digits: 1e-3 relative.
const RELATIVE: f64 = 1e-3;

use strata::catalogue::CSTR_OPERATING_INPUT as CSTR_INPUT;
use strata::catalogue::CSTR_OPERATING_STATE as CSTR_STATE;
/// Unit-step response of c_B at Ts = 20 s, k = 1..5 (SPEC B.6).
const STEP_DILUTION: [f64; 5] = [-0.005114, -0.008611, -0.010848, -0.012124, -0.012679];
const STEP_COOLING: [f64; 5] = [6.849e-08, 4.275e-07, 1.136e-06, 2.138e-06, 3.340e-06];

fn cstr_cost() -> Horizon {
    Horizon::new(5, 1)
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn cstr_lti_g_reproduces_the_published_step_coefficients() {
    let model = PlantSpec::new(PlantKind::Cstr).build().expect("cstr");
    let g = prediction_matrix(
        model.as_ref(),
        &CSTR_STATE,
        &CSTR_INPUT,
        &cstr_cost(),
        SensitivityMethod::Lti,
        1e-6,
    )
    .expect("finite");
    let p = 4;
    let c_b = 1;
    for k in 0..5 {
        let row = k * p + c_b;
        let (gd, gq) = (g[(row, 0)], g[(row, 1)]);
        assert!(
            relative(gd, STEP_DILUTION[k]) < RELATIVE,
            "k = {}: {gd} vs {}",
            k + 1,
            STEP_DILUTION[k]
        );
        assert!(
            relative(gq, STEP_COOLING[k]) < RELATIVE,
            "k = {}: {gq} vs {}",
            k + 1,
            STEP_COOLING[k]
        );
    }
}

#[test]
fn cstr_lti_ltv_and_perturbation_g_agree_at_steady_state() {
    // At a steady state with the input held, LTV equals LTI exactly (same point every
    // sample); the perturbed nonlinear model agrees to first order.
    let model = PlantSpec::new(PlantKind::Cstr).build().expect("cstr");
    let cost = Horizon::new(5, 2);
    let lti = prediction_matrix(
        model.as_ref(),
        &CSTR_STATE,
        &CSTR_INPUT,
        &cost,
        SensitivityMethod::Lti,
        1e-6,
    )
    .expect("lti");
    let ltv = prediction_matrix(
        model.as_ref(),
        &CSTR_STATE,
        &CSTR_INPUT,
        &cost,
        SensitivityMethod::Ltv,
        1e-6,
    )
    .expect("ltv");
    let pert = prediction_matrix(
        model.as_ref(),
        &CSTR_STATE,
        &CSTR_INPUT,
        &cost,
        SensitivityMethod::Perturbation,
        1e-6,
    )
    .expect("pert");
    let directional = prediction_matrix(
        model.as_ref(),
        &CSTR_STATE,
        &CSTR_INPUT,
        &cost,
        SensitivityMethod::LtvDirectional,
        1e-6,
    )
    .expect("directional");
    let scale = lti.abs().max();
    for (idx, a) in lti.iter().enumerate() {
        let (b, c) = (ltv[idx], pert[idx]);
        let e = directional[idx];
        assert!(
            (a - e).abs() <= RELATIVE * a.abs().max(1e-6 * scale),
            "directional entry {idx}: {a} vs {e}"
        );
        // Entries below 1e-6 of the largest are compared absolutely.
        let tol = RELATIVE * a.abs().max(1e-6 * scale);
        assert!((a - b).abs() <= 1e-9 * scale, "LTV entry {idx}: {a} vs {b}");
        assert!((a - c).abs() <= tol, "perturbation entry {idx}: {a} vs {c}");
    }
}

#[test]
fn robot_g_from_rest_is_the_double_integrator() {
    // Linearised at rest the robot is two decoupled double integrators (SPEC B.5):
    // g_k^phi = (k Ts)²/(2 (J + m r0²)), g_k^r = (k Ts)²/(2 ρ m).
    let model = PlantSpec::new(PlantKind::Robot).build().expect("robot");
    let r0 = 0.8;
    let cost = Horizon::new(10, 1);
    let state = [0.3, r0, 0.0, 0.0];
    let lti = prediction_matrix(
        model.as_ref(),
        &state,
        &[0.0, 0.0],
        &cost,
        SensitivityMethod::Lti,
        1e-6,
    )
    .expect("lti");
    let pert = prediction_matrix(
        model.as_ref(),
        &state,
        &[0.0, 0.0],
        &cost,
        SensitivityMethod::Perturbation,
        1e-6,
    )
    .expect("pert");
    let ts = 0.1;
    let inertia = 6.4314 + r0 * r0;
    for k in 1..=10 {
        let t = k as f64 * ts;
        let g_phi = t * t / (2.0 * inertia);
        let g_r = t * t / 2.0;
        let (row_phi, row_r) = ((k - 1) * 2, (k - 1) * 2 + 1);
        assert!(
            relative(lti[(row_phi, 0)], g_phi) < 1e-9,
            "k {k}: {} vs {g_phi}",
            lti[(row_phi, 0)]
        );
        assert!(relative(lti[(row_r, 1)], g_r) < 1e-9);
        assert!(lti[(row_phi, 1)].abs() < 1e-15 && lti[(row_r, 0)].abs() < 1e-15);
        assert!(relative(pert[(row_phi, 0)], g_phi) < RELATIVE);
        assert!(relative(pert[(row_r, 1)], g_r) < RELATIVE);
    }
    assert!(relative(lti[(0, 0)], 7.0707e-4) < 1e-4);
    assert!(relative(lti[(1, 1)], 5e-3) < 1e-9);
}
