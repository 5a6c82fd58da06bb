//! The QP rescue on a nearly singular Hessian: EPSAC on the van de Vusse CSTR (SPEC B.6) with
//! zero move weights and Nu = N2 = 20, at the second steady state of the catalogue,
//! u = (13.66640639, −3999.58908628). `H = 2·GᵀG` then has rank ≤ N2 = 20 for 40 moves; the
//! dense active-set solver alone, with no Hessian regularisation, fails at every step.

use strata::control::ControlStatus;
use strata::scenario::Scenario;

const CSTR: &str = include_str!("../../../scenarios/cstr/epsac_fig2.toml");

/// The scenario with the second steady state, a reference step of c_B to 1.0 mol/l at 0 s,
/// Nu = N2 = 20, zero move weights (the study's λ = 0), `hessian_regularisation = 0` and no
/// events; `backend` names the QP backend.
fn scenario(backend: &str) -> String {
    let head = CSTR.split("[[events]]").next().expect("events");
    let tail = CSTR.split("[problem]").nth(1).expect("problem");
    let text = format!("{head}[problem]{tail}")
        .replace(
            "state = { c_A = 2.140210530131945, c_B = 1.0903043613295518, theta = 114.1910844205971, theta_K = 112.90659291081488 }",
            "state = { c_A = 2.7151680961974756, c_B = 1.02349152381595, theta = 105.50585060677527, theta_K = 100.89207582101484 }",
        )
        .replace(
            "input = { dilution = 14.19, Q_K = -1113.5 }",
            "input = { dilution = 13.66640639, Q_K = -3999.58908628 }",
        )
        .replace("reference = { c_B = 1.09 }", "reference = { c_B = 1.0 }")
        .replace("duration = 3600.0", "duration = 600.0")
        .replace("prediction_horizon = 3 ", "prediction_horizon = 20")
        .replace("control_horizon = 1 ", "control_horizon = 20")
        .replace(
            "max_iterations = 10",
            &format!("max_iterations = 10\nhessian_regularisation = 0.0\nqp_backend = \"{backend}\""),
        );
    for key in [
        "prediction_horizon = 20",
        "control_horizon = 20",
        "c_B = 1.0 }",
        "13.666",
    ] {
        assert!(text.contains(key), "`{key}` not in the scenario");
    }
    text
}

fn run(text: &str) -> strata::sim::Trajectory {
    let mut built = Scenario::from_toml_str(text, "rescue.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.trajectory
}

fn diagnostic(step: &strata::sim::StepRecord, name: &str) -> f64 {
    step.diagnostics
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| *v)
        .unwrap_or(f64::NAN)
}

#[test]
fn every_step_is_solved_after_a_rescue() {
    let t = run(&scenario("active_set"));
    assert_eq!(t.len(), 30);
    for (k, step) in t.steps.iter().enumerate() {
        assert_eq!(step.status, ControlStatus::Solved, "step {k}");
        // The plain dense solve failed: a rescue (1..=4) produced the solution.
        let code = diagnostic(step, "qp_rescue");
        assert!((1.0..=4.0).contains(&code), "step {k}: qp_rescue = {code}");
    }
    // Tracking: c_B reaches the new reference 1.0 within the study's 0.02 mol/l.
    let c_b = t.output("c_B").expect("c_B");
    let last = c_b[c_b.len() - 1];
    assert!((last - 1.0).abs() < 0.02, "c_B = {last}");
}

#[test]
fn the_automatic_backend_solves_every_step_too() {
    let t = run(&scenario("automatic"));
    assert!(t.steps.iter().all(|s| s.status == ControlStatus::Solved));
}
