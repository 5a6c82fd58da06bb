//! Every operator, function and constant of the expression language evaluates as the same
//! formula written in Rust.

use strata::equations::{EquationForm, EquationSystem, ParameterDefinition};
use strata::model::Signal;

/// Evaluates `expression` at `x = (a, b)`, `u = (c)`, parameter `k = 1.5`.
fn eval(expression: &str, a: f64, b: f64, c: f64) -> f64 {
    let system = EquationSystem {
        name: "f".into(),
        form: EquationForm::Difference,
        seconds_per_time_unit: 1.0,
        states: vec![Signal::new("a", "", ""), Signal::new("b", "", "")],
        inputs: vec![Signal::new("c", "", "")],
        outputs: None,
        parameters: vec![ParameterDefinition {
            name: "k".into(),
            value: 1.5,
            uncertainty: None,
        }],
        lets: vec![("twice".into(), "2*a".into())],
        equations: vec![("a".into(), expression.into()), ("b".into(), "0".into())],
        output_expressions: Vec::new(),
    };
    let model = system.compile().unwrap();
    let mut out = [0.0; 2];
    model.evaluate(&[a, b], &[c], &mut out);
    out[0]
}

fn same(expression: &str, expected: f64) {
    let (a, b, c) = (0.3, -1.7, 2.5);
    let got = eval(expression, a, b, c);
    assert!(
        got.to_bits() == expected.to_bits() || (got - expected).abs() <= 1e-15 * expected.abs(),
        "{expression}: {got} vs {expected}"
    );
}

#[test]
fn operators_precedence_and_constants() {
    let (a, b, c, k) = (0.3f64, -1.7f64, 2.5f64, 1.5f64);
    same("a + b*c - c/k", a + b * c - c / k);
    same("-a^2", -(a * a));
    same("2^3^2", 512.0);
    same("a^-1", a.powi(-1));
    same("(a + b)*(c - k)", (a + b) * (c - k));
    same("c^0.5 + c^1.5 + c^3", c.sqrt() + c.powf(1.5) + c.powi(3));
    same("pi*e", std::f64::consts::PI * std::f64::consts::E);
    same("twice + 1", 2.0 * a + 1.0);
    same("1.287e12*a", 1.287e12 * a);
    same(".5*c", 0.5 * c);
}

#[test]
fn functions() {
    let (a, b, c) = (0.3f64, -1.7f64, 2.5f64);
    same("sqrt(c)", c.sqrt());
    same("exp(a)", a.exp());
    same("ln(c)", c.ln());
    same("log10(c)", c.log10());
    same("sin(b) + cos(b) + tan(a)", b.sin() + b.cos() + a.tan());
    same(
        "asin(a) + acos(a) + atan(b)",
        a.asin() + a.acos() + b.atan(),
    );
    same("atan2(b, c)", b.atan2(c));
    same(
        "sinh(a) + cosh(a) + tanh(b)",
        a.sinh() + a.cosh() + b.tanh(),
    );
    same("abs(b)", b.abs());
    same("min(a, b) + 10*max(a, b)", b + 10.0 * a);
    same("pow(c, a)", c.powf(a));
    same("hypot(b, c)", (b * b + c * c).sqrt());
}

#[test]
fn comparisons_and_if() {
    same(
        "(a < b) + 2*(a <= a) + 4*(a > b) + 8*(b >= b) + 16*(a == a) + 32*(a != b)",
        62.0,
    );
    same("if(a > 0, c, b)", 2.5);
    same("if(a < 0, c, b)", -1.7);
    // A NaN condition gives NaN, never a branch.
    assert!(eval("if(sqrt(b) > 0, 1, 2)", 0.3, -1.7, 2.5).is_nan());
    // min and max do not hide NaN.
    assert!(eval("min(sqrt(b), 1)", 0.3, -1.7, 2.5).is_nan());
    assert!(eval("max(1, sqrt(b))", 0.3, -1.7, 2.5).is_nan());
}

#[test]
fn a_parameter_change_recompiles() {
    let system = EquationSystem {
        name: "f".into(),
        form: EquationForm::Difference,
        seconds_per_time_unit: 1.0,
        states: vec![Signal::new("x", "", "")],
        inputs: Vec::new(),
        outputs: None,
        parameters: vec![ParameterDefinition {
            name: "k".into(),
            value: 2.0,
            uncertainty: None,
        }],
        lets: Vec::new(),
        equations: vec![("x".into(), "k*x".into())],
        output_expressions: Vec::new(),
    };
    let mut model = system.compile().unwrap();
    let mut out = [0.0f64];
    model.evaluate(&[3.0], &[], &mut out);
    assert!((out[0] - 6.0).abs() < 1e-15);
    model.set_parameter("k", 5.0).unwrap();
    model.evaluate(&[3.0], &[], &mut out);
    assert!((out[0] - 15.0).abs() < 1e-15);
    assert!(model.set_parameter("k", f64::NAN).is_err());
    assert!(model.set_parameter("q", 1.0).is_err());
}

/// A chain `next.x_i = x_{i−1}·k + sin(x_i)` of `n` states, evaluated at `x_i = i/n`.
fn chain(n: usize) -> Vec<f64> {
    let states = (0..n)
        .map(|i| Signal::new(&format!("x{i}"), "", ""))
        .collect();
    let equations = (0..n)
        .map(|i| {
            let previous = if i == 0 {
                "u".to_string()
            } else {
                format!("x{}", i - 1)
            };
            (format!("x{i}"), format!("{previous}*k + sin(x{i})"))
        })
        .collect();
    let system = EquationSystem {
        name: "chain".into(),
        form: EquationForm::Difference,
        seconds_per_time_unit: 1.0,
        states,
        inputs: vec![Signal::new("u", "", "")],
        outputs: None,
        parameters: vec![ParameterDefinition {
            name: "k".into(),
            value: 0.5,
            uncertainty: None,
        }],
        lets: Vec::new(),
        equations,
        output_expressions: Vec::new(),
    };
    let model = system.compile().unwrap();
    let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
    let mut out = vec![0.0; n];
    model.evaluate(&x, &[1.0], &mut out);
    out
}

#[test]
fn models_larger_than_the_stack_registers_evaluate_alike() {
    // 5 states fit the first stack tier, 30 the second, 100 need the heap.
    for n in [5, 30, 100] {
        let out = chain(n);
        for (i, v) in out.iter().enumerate() {
            let previous = if i == 0 {
                1.0
            } else {
                (i - 1) as f64 / n as f64
            };
            let x = i as f64 / n as f64;
            let expected = previous * 0.5 + x.sin();
            assert!(
                v.to_bits() == expected.to_bits(),
                "n = {n}, i = {i}: {v} vs {expected}"
            );
        }
    }
}
