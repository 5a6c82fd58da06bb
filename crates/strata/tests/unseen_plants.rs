//! The unseen plants: their steady states as derived from the published parameters, and the
//! catalogue lists them.

use strata::model::ContinuousDynamics;
use strata::plants::{Chemostat, ExothermicCstr, PlantKind, QuadrupleTank};

/// Residual limit on `|f(x, u)|` at a derived steady state (the states are given to 16
/// digits; the terms are of order 1–100 per time unit).
const RESIDUAL: f64 = 1e-9;

fn residual<M: ContinuousDynamics>(model: &M, x: &[f64], u: &[f64]) -> f64 {
    let mut dx = vec![0.0; x.len()];
    model.rhs(x, u, &mut dx);
    dx.iter().fold(0.0, |m, v| m.max(v.abs()))
}

#[test]
fn derived_steady_states_are_equilibria() {
    // Chemostat: S = K·D/(μ_m − D) = 2, X = Y·(S_f − S) = 7.2 at D = 0.3 1/h.
    assert!(residual(&Chemostat::default(), &[7.2, 2.0], &[0.3]) < RESIDUAL);
    // And off the steady state the biomass grows or washes out.
    assert!(residual(&Chemostat::default(), &[7.2, 2.0], &[0.35]) > 1e-3);
    // Quadruple tank at v = (3, 3) V: q3 = (1 − γ2)·k2·v2, q4 = (1 − γ1)·k1·v1,
    // q1 = q3 + γ1·k1·v1, q2 = q4 + γ2·k2·v2, h = (q/a)²/(2g).
    let h = [
        12.2629675195507,
        12.783158403008972,
        1.6339411322567796,
        1.409044702533737,
    ];
    assert!(residual(&QuadrupleTank::default(), &h, &[3.0, 3.0]) < RESIDUAL);
    // Johansson's rounded operating point h⁰ = (12.4, 12.7, 1.8, 1.4) cm is near it.
    assert!((h[0] - 12.4).abs() < 0.2 && (h[1] - 12.7).abs() < 0.1);
    // Exothermic CSTR: the published rounded point (C_A, T) = (0.5, 350) at T_c = 300 K
    // (k = 7.2e10·e^−25 = 0.99993 1/min there, so dT/dt ≈ 209·0.5·7e-5 ≈ 0.007 K/min).
    assert!(residual(&ExothermicCstr::default(), &[0.5, 350.0], &[300.0]) < 0.01);
    assert!(
        residual(
            &ExothermicCstr::default(),
            &[0.941466846942617, 315.0],
            &[292.4166846942617]
        ) < RESIDUAL
    );
}

#[test]
fn the_catalogue_builds_the_unseen_plants() {
    for name in ["chemostat", "quadruple_tank", "exothermic_cstr"] {
        let kind = PlantKind::from_name(name).expect(name);
        assert!(kind.is_continuous());
        assert!(kind.description().contains("unseen"));
        let model = strata::plants::PlantSpec::new(kind).build().expect(name);
        assert_eq!(model.info().name, name);
    }
}
