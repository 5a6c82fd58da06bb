//! The van de Vusse CSTR written as equations against the built-in CSTR in the same run: one
//! model step (4 RK4 substeps) and one exact Jacobian; the two tanks as difference equations
//! against the built-in two-tank plant; and parsing plus compiling a 20-equation model.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use strata::equations::{EquationForm, EquationSystem, ParameterDefinition};
use strata::model::{DiscreteModel, Signal};
use strata::plants::{PlantKind, PlantSpec};
use strata::scenario::Scenario;

const CSTR: &str = include_str!("../../../scenarios/equations/cstr_epsac_fig2.toml");
const TWO_TANK: &str = include_str!("../../../scenarios/equations/two_tank_fig06.toml");

/// The controller's model of an equation scenario (4 RK4 substeps for the CSTR).
fn equation_model(text: &str) -> Box<dyn DiscreteModel> {
    Scenario::from_toml_str(text, "bench.toml")
        .and_then(|s| s.plant())
        .expect("the shipped equation scenarios build")
        .model
}

/// A 20-state chain of tanks with Torricelli outflow, written as equations.
fn twenty_equations() -> EquationSystem {
    let n = 20;
    let states = (0..n)
        .map(|i| Signal::new(&format!("h{i}"), "cm", "level"))
        .collect();
    let mut equations = Vec::new();
    for i in 0..n {
        let inflow = if i == 0 {
            "k*u".to_string()
        } else {
            format!("a{}*sqrt(2*g*max(h{}, 0))", i - 1, i - 1)
        };
        equations.push((
            format!("h{i}"),
            format!("({inflow} - a{i}*sqrt(2*g*max(h{i}, 0)))/A{i}"),
        ));
    }
    let mut parameters = vec![
        ParameterDefinition {
            name: "g".into(),
            value: 981.0,
            uncertainty: None,
        },
        ParameterDefinition {
            name: "k".into(),
            value: 3.3,
            uncertainty: None,
        },
    ];
    for i in 0..n {
        for (prefix, value) in [("a", 0.07), ("A", 28.0)] {
            parameters.push(ParameterDefinition {
                name: format!("{prefix}{i}"),
                value,
                uncertainty: None,
            });
        }
    }
    EquationSystem {
        name: "chain".into(),
        form: EquationForm::Continuous,
        seconds_per_time_unit: 1.0,
        states,
        inputs: vec![Signal::new("u", "V", "pump voltage")],
        outputs: None,
        parameters,
        lets: Vec::new(),
        equations,
        output_expressions: Vec::new(),
    }
}

/// A plant name, the built-in model, the equation model and a point `(x, u)`.
type Case = (
    &'static str,
    Box<dyn DiscreteModel>,
    Box<dyn DiscreteModel>,
    Vec<f64>,
    Vec<f64>,
);

fn bench(c: &mut Criterion) {
    let cases: [Case; 2] = [
        (
            "cstr",
            PlantSpec::new(PlantKind::Cstr)
                .build()
                .expect("the built-in CSTR builds"),
            equation_model(CSTR),
            vec![2.14, 1.09, 114.2, 112.9],
            vec![14.19, -1113.5],
        ),
        (
            "two_tank",
            PlantSpec::new(PlantKind::TwoTank)
                .build()
                .expect("the built-in two-tank plant builds"),
            equation_model(TWO_TANK),
            vec![50.0, 30.0],
            vec![60.0],
        ),
    ];
    for (name, builtin, equations, x, u) in &cases {
        let n = x.len();
        let mut next = vec![0.0; n];
        let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, u.len()));
        for (label, model) in [("builtin", builtin), ("equations", equations)] {
            c.bench_function(&format!("step/{name}/{label}"), |bench| {
                bench.iter(|| model.step(black_box(x), black_box(u), &mut next))
            });
            c.bench_function(&format!("jacobians/{name}/{label}"), |bench| {
                bench.iter(|| model.jacobians(black_box(x), black_box(u), &mut a, &mut b))
            });
        }
    }
    let system = twenty_equations();
    c.bench_function("compile/20_equations", |bench| {
        bench.iter(|| black_box(&system).compile().expect("the chain compiles"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
