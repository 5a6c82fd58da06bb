//! Properties of compiled expressions on random expressions from the grammar: the exact
//! (dual-number) derivatives of the tape agree with central finite differences, and folding a
//! parameter into the tape gives bit for bit what evaluating it as a variable gives.

use proptest::prelude::*;
use strata::equations::{ContinuousEquations, EquationForm, EquationSystem, ParameterDefinition};
use strata::model::{ContinuousDynamics, Signal, continuous_jacobians};

/// Random expressions over the states `x0`, `x1`, the input `u0`, the parameter `p` and
/// constants: every operator, every function, comparisons and `if`. Arguments are shaped so
/// that most points are inside the functions' domains.
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        (-3.0..3.0f64).prop_map(|v| format!("{v:.3}")),
        Just("x0".to_string()),
        Just("x1".to_string()),
        Just("u0".to_string()),
        Just("p".to_string()),
        Just("pi".to_string()),
        Just("e".to_string()),
    ];
    leaf.prop_recursive(4, 32, 3, |inner| {
        let unary = prop::sample::select(vec![
            "sin", "cos", "atan", "tanh", "exp", "sinh", "cosh", "abs", "tan", "asin", "acos",
        ]);
        prop_oneof![
            (
                inner.clone(),
                inner.clone(),
                prop::sample::select(vec!["+", "-", "*", "/"])
            )
                .prop_map(|(a, b, op)| format!("({a}) {op} ({b})")),
            (inner.clone(), 0..5i32).prop_map(|(a, n)| format!("({a})^{n}")),
            (inner.clone(), -2..0i32).prop_map(|(a, n)| format!("(1.5 + sin({a}))^({n})")),
            inner.clone().prop_map(|a| format!("-({a})")),
            (inner.clone(), unary).prop_map(|(a, f)| match f {
                "asin" | "acos" => format!("{f}(0.9*sin({a}))"),
                "tan" => format!("tan(atan({a})*0.9)"),
                _ => format!("{f}(({a})/4)"),
            }),
            inner.clone().prop_map(|a| format!("sqrt(1 + ({a})^2)")),
            inner
                .clone()
                .prop_map(|a| format!("ln(2 + sin({a})) + log10(3 + cos({a}))")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("atan2({a}, 2 + sin({b}))")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("hypot({a}, {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("min({a}, {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("max({a}, {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("pow(1 + ({a})^2, ({b})/4)")),
            (inner.clone(), inner.clone(), inner.clone())
                .prop_map(|(c, a, b)| format!("if(({c}) >= 0.5, {a}, {b})")),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| format!("(({a}) < ({b})) + (({a}) != ({b}))*2")),
        ]
    })
}

fn signal(name: &str) -> Signal {
    Signal::new(name, "", "")
}

/// `der.x0 = first`, `der.x1 = second`; `p` a parameter (`p_as_state`: a third state instead,
/// with `der.p = 0`).
fn model(first: &str, second: &str, p: f64, p_as_state: bool) -> ContinuousEquations {
    let mut states = vec![signal("x0"), signal("x1")];
    let mut equations = vec![
        ("x0".to_string(), first.to_string()),
        ("x1".to_string(), second.to_string()),
    ];
    let mut parameters = Vec::new();
    if p_as_state {
        states.push(signal("p"));
        equations.push(("p".to_string(), "0".to_string()));
    } else {
        parameters.push(ParameterDefinition {
            name: "p".into(),
            value: p,
            uncertainty: None,
        });
    }
    let system = EquationSystem {
        name: "random".into(),
        form: EquationForm::Continuous,
        seconds_per_time_unit: 1.0,
        states,
        inputs: vec![signal("u0")],
        outputs: None,
        parameters,
        lets: Vec::new(),
        equations,
        output_expressions: Vec::new(),
    };
    ContinuousEquations::new(system.compile().expect("generated expressions compile"))
        .expect("continuous")
}

fn rhs(model: &ContinuousEquations, z: &[f64]) -> Vec<f64> {
    let mut dx = vec![0.0; 2];
    model.rhs(&z[..2], &z[2..], &mut dx);
    dx
}

/// Central difference of the right-hand sides along coordinate `j` of `z = (x0, x1, u0)`.
fn central(model: &ContinuousEquations, z: &[f64], j: usize, h: f64) -> Vec<f64> {
    let (mut zp, mut zm) = (z.to_vec(), z.to_vec());
    zp[j] += h;
    zm[j] -= h;
    rhs(model, &zp)
        .iter()
        .zip(rhs(model, &zm))
        .map(|(a, b)| (a - b) / (2.0 * h))
        .collect()
}

/// Finite-difference step, about the cube root of machine epsilon.
const STEP: f64 = 1e-5;
/// Agreement required of the exact derivative with a finite difference that is itself
/// converged (Richardson: the differences with h and h/2 agree to this much).
const TOLERANCE: f64 = 1e-5;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn tape_derivatives_match_finite_differences(
        first in expression(),
        second in expression(),
        x0 in -2.0..2.0f64,
        x1 in -2.0..2.0f64,
        u0 in -2.0..2.0f64,
        p in -2.0..2.0f64,
    ) {
        let m = model(&first, &second, p, false);
        let z = [x0, x1, u0];
        let value = rhs(&m, &z);
        prop_assume!(value.iter().all(|v| v.is_finite() && v.abs() < 1e6));
        let (a, b) = continuous_jacobians(&m, &z[..2], &z[2..]);
        for j in 0..3 {
            let h = STEP * z[j].abs().max(1.0);
            let coarse = central(&m, &z, j, h);
            let fine = central(&m, &z, j, h / 2.0);
            for i in 0..2 {
                let exact = if j < 2 { a[(i, j)] } else { b[(i, j - 2)] };
                let scale = 1.0 + exact.abs();
                // Skip points where the finite difference has not converged (a kink of abs,
                // min, max, a switch of if or a comparison, or a steep function).
                let converged = (coarse[i] - fine[i]).abs() <= TOLERANCE * scale;
                if converged {
                    prop_assert!(
                        (exact - fine[i]).abs() <= 2.0 * TOLERANCE * scale,
                        "d f{i}/d z{j}: exact {exact}, finite difference {}, f0 = {first}, f1 = {second}",
                        fine[i]
                    );
                }
            }
        }
    }

    #[test]
    fn folding_a_parameter_changes_no_bit(
        first in expression(),
        second in expression(),
        x0 in -2.0..2.0f64,
        x1 in -2.0..2.0f64,
        u0 in -2.0..2.0f64,
        p in -2.0..2.0f64,
    ) {
        let folded = model(&first, &second, p, false);
        let variable = model(&first, &second, p, true);
        let mut a = vec![0.0; 2];
        let mut b = vec![0.0; 3];
        folded.rhs(&[x0, x1], &[u0], &mut a);
        variable.rhs(&[x0, x1, p], &[u0], &mut b);
        for i in 0..2 {
            prop_assert!(
                a[i].to_bits() == b[i].to_bits() || (a[i].is_nan() && b[i].is_nan()),
                "f{i}: folded {} vs variable {}: {}",
                a[i], b[i], if i == 0 { &first } else { &second }
            );
        }
    }
}
