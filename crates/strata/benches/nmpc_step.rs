//! Standard NMPC against EPSAC, per step over whole closed loops (criterion, release): the
//! robot (N2 = 10, Nu = 2) with both controllers in one run, the CSTR setpoint change with
//! N2 = 20, Nu = 20, and the CSTR's per-step time against N2 (Nu = 3) for the adjoint and the
//! forward gradient, and the CSTR problems solved by the SQP against the PANOC backend.
//! `cargo bench -p strata --bench nmpc_step`; the per-step medians and the
//! ratios are printed at the end from criterion's estimates.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BatchSize, Criterion};
use strata::scenario::Scenario;

const ROBOT: &str = include_str!("../../../scenarios/robot/epsac_setpoint.toml");
const ROBOT_NMPC: &str = include_str!("../../../scenarios/robot/nmpc_setpoint.toml");
const CSTR_N20: &str = include_str!("../../../scenarios/cstr/nmpc_setpoint_n20.toml");
const CSTR_N200: &str = include_str!("../../../scenarios/cstr/nmpc_setpoint_n200.toml");
/// Horizons of the scaling curve.
const HORIZONS: [usize; 5] = [10, 20, 50, 100, 200];
/// Samples of each scaling run (the setpoint change and its first settling).
const SCALING_SAMPLES: usize = 10;

fn steps_of(text: &str) -> usize {
    let built = Scenario::from_toml_str(text, "bench.toml")
        .and_then(|s| s.build())
        .expect("scenario builds");
    built.simulation.steps()
}

fn bench_loop(c: &mut Criterion, name: &str, text: &str) -> usize {
    let steps = steps_of(text);
    c.bench_function(name, |b| {
        b.iter_batched(
            || {
                Scenario::from_toml_str(text, "bench.toml")
                    .and_then(|s| s.build())
                    .expect("scenario builds")
            },
            |mut built| black_box(built.run(&mut |_, _| {}).trajectory.len()),
            BatchSize::PerIteration,
        )
    });
    steps
}

/// The CSTR setpoint scenario with horizon `n2`, Nu = 3, `samples` samples and `gradient`.
fn scaling_text(n2: usize, gradient: &str) -> String {
    CSTR_N200
        .replacen(
            "prediction_horizon = 200 ",
            &format!("prediction_horizon = {n2} "),
            1,
        )
        .replacen(
            "duration = 600.0 ",
            &format!("duration = {}.0 ", 20 * SCALING_SAMPLES),
            1,
        )
        .replacen(
            "[controller.nmpc]\n",
            &format!("[controller.nmpc]\ngradient = \"{gradient}\"\n"),
            1,
        )
}

fn median_ns(name: &str) -> Option<f64> {
    let path = format!(
        "{}/../../target/criterion/{}/new/estimates.json",
        env!("CARGO_MANIFEST_DIR"),
        name.replace('/', "_")
    );
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["median"]["point_estimate"].as_f64()
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .configure_from_args();
    let mut per_step = Vec::new();
    for (name, text) in [
        ("nmpc/robot-epsac-lti", ROBOT),
        ("nmpc/robot-nmpc", ROBOT_NMPC),
        ("nmpc/cstr-n20-nu20-nmpc", CSTR_N20),
    ] {
        let steps = bench_loop(&mut c, name, text);
        per_step.push((name.to_string(), steps));
    }
    // The same problems solved by the PANOC backend (same gradient, same tolerance); the
    // CSTR setpoint problems have input bounds only, so PANOC runs without its augmented
    // Lagrangian.
    let panoc = |text: &str| {
        text.replacen(
            "[controller.nmpc]\n",
            "[controller.nmpc]\nnlp_solver = \"panoc\"\n",
            1,
        )
    };
    for (name, text) in [
        ("nmpc/cstr-n20-nu20-panoc", panoc(CSTR_N20)),
        ("nmpc/cstr-n200-sqp", scaling_text(200, "adjoint")),
        ("nmpc/cstr-n200-panoc", panoc(&scaling_text(200, "adjoint"))),
    ] {
        let steps = bench_loop(&mut c, name, &text);
        per_step.push((name.to_string(), steps));
    }
    for gradient in ["adjoint", "forward"] {
        for n2 in HORIZONS {
            let name = format!("nmpc/cstr-scaling-{gradient}/n2-{n2}");
            let steps = bench_loop(&mut c, &name, &scaling_text(n2, gradient));
            per_step.push((name, steps));
        }
    }
    c.final_summary();
    let mut medians = Vec::new();
    for (name, steps) in &per_step {
        let us = median_ns(name).map_or(f64::NAN, |ns| ns / 1e3 / *steps as f64);
        println!("{name}: median {us:.1} µs per step over {steps} steps");
        medians.push((name.clone(), us));
    }
    let get = |n: &str| {
        medians
            .iter()
            .find(|(m, _)| m == n)
            .map_or(f64::NAN, |m| m.1)
    };
    println!(
        "robot: NMPC / EPSAC per-step ratio {:.2} (the study: 18.7)",
        get("nmpc/robot-nmpc") / get("nmpc/robot-epsac-lti")
    );
    for (sqp, panoc) in [
        ("nmpc/cstr-n20-nu20-nmpc", "nmpc/cstr-n20-nu20-panoc"),
        ("nmpc/cstr-n200-sqp", "nmpc/cstr-n200-panoc"),
    ] {
        println!(
            "{sqp}: PANOC / SQP per-step time {:.1} (above 1: the SQP is faster)",
            get(panoc) / get(sqp)
        );
    }
    for gradient in ["adjoint", "forward"] {
        // Least-squares slope of the per-step time against N2.
        let points: Vec<(f64, f64)> = HORIZONS
            .iter()
            .map(|n| {
                (
                    *n as f64,
                    get(&format!("nmpc/cstr-scaling-{gradient}/n2-{n}")),
                )
            })
            .collect();
        let n = points.len() as f64;
        let (sx, sy) = points
            .iter()
            .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let (sxx, sxy) = points
            .iter()
            .fold((0.0, 0.0), |a, p| (a.0 + p.0 * p.0, a.1 + p.0 * p.1));
        let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        println!(
            "cstr scaling ({gradient}): {} → slope {slope:.1} µs per step per unit of N2",
            points
                .iter()
                .map(|(x, y)| format!("N2 {x}: {y:.0} µs"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}
