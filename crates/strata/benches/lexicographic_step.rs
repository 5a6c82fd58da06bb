//! The chapter's Fig. 6 problem (order [A], p = 20, stair-like β = 0.85) solved two ways over
//! the same 150-sample closed loop, reported per control step:
//!
//! - `lmga/fig06`: the LMGA of `scenarios/two_tank/fig06.toml` (M = 10, 20 generations);
//! - `epsac/fig06`: lexicographic EPSAC on the same problem and predictions (the GA's
//!   one-step compensation), the lexicographic QP of the goals' residuals in each iteration;
//! - `nmpc/fig06`: lexicographic NMPC (hierarchical Gauss–Newton steps, lexicographic line
//!   search) on the same problem;
//! - `epsac_fig06_qp`, `nmpc_fig06_qp`: the same with `level_solver = "qp"`, every level by its
//!   QP instead of exactly over the plan's one decision;
//!
//! and the CSTR's three levels over two inputs (`scenarios/cstr/lmga_two_inputs_prioritised.toml`,
//! 90 samples) by the LMGA as shipped and by lexicographic NMPC over the same stair-like plan
//! (`nmpc_cstr`) and over a control horizon of 3 (`nmpc_cstr_nu3`).
//!
//! `cargo bench -p strata --bench lexicographic_step`; the per-step medians and the ratios to
//! the LMGA are printed at the end from criterion's estimates (targets: EPSAC on Fig. 6 ≤ 0.1
//! of the LMGA's step, NMPC on the CSTR ≤ 2 ms per step).

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput};
use strata::scenario::Scenario;

const FIG06: &str = include_str!("../../../scenarios/two_tank/fig06.toml");
const CSTR: &str = include_str!("../../../scenarios/cstr/lmga_two_inputs_prioritised.toml");

/// `text` with its `[controller]` replaced by `controller` (and `estimator` appended).
fn with_controller(text: &str, controller: &str, estimator: &str) -> String {
    let head = text.split("[controller]").next().expect("a [controller]");
    format!("{head}[controller]\n{controller}\n{estimator}")
}

/// The cases: name, scenario text, closed-loop steps.
fn cases() -> Vec<(&'static str, String, usize)> {
    let ga_estimator = "\n[estimator]\nkind = \"one_step_compensation\"\n";
    let nu3 = CSTR.replace(
        "stair_constant = 0.85            # beta for both inputs",
        "control_horizon = 3",
    );
    vec![
        ("lmga_fig06", FIG06.to_string(), 150),
        (
            "epsac_fig06",
            with_controller(FIG06, "kind = \"epsac\"", ga_estimator),
            150,
        ),
        (
            "nmpc_fig06",
            with_controller(FIG06, "kind = \"nmpc\"", ga_estimator),
            150,
        ),
        (
            "epsac_fig06_qp",
            with_controller(
                FIG06,
                "kind = \"epsac\"\nlevel_solver = \"qp\"",
                ga_estimator,
            ),
            150,
        ),
        (
            "nmpc_fig06_qp",
            with_controller(
                FIG06,
                "kind = \"nmpc\"\nlevel_solver = \"qp\"",
                ga_estimator,
            ),
            150,
        ),
        ("lmga_cstr", CSTR.to_string(), 90),
        (
            "nmpc_cstr",
            with_controller(CSTR, "kind = \"nmpc\"", ""),
            90,
        ),
        (
            "nmpc_cstr_nu3",
            with_controller(&nu3, "kind = \"nmpc\"", ""),
            90,
        ),
    ]
}

fn closed_loops(c: &mut Criterion) {
    let mut group = c.benchmark_group("lexicographic-loop");
    group.sample_size(20);
    for (name, text, steps) in cases() {
        group.throughput(Throughput::Elements(steps as u64));
        let scenario = Scenario::from_toml_str(&text, "case.toml").expect(name);
        assert_eq!(scenario.build().expect("builds").simulation.steps(), steps);
        group.bench_function(name, |b| {
            b.iter_batched(
                || scenario.build().expect("builds"),
                |mut built| {
                    let outcome = built.run(&mut |_, _| {});
                    assert!(outcome.error.is_none(), "{:?}", outcome.error);
                    black_box(outcome.trajectory.len())
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

fn median_ns(id: &str) -> Option<f64> {
    let path = format!("target/criterion/lexicographic-loop/{id}/new/estimates.json");
    let text = std::fs::read_to_string(&path)
        .or_else(|_| std::fs::read_to_string(format!("../../{path}")))
        .ok()?;
    let at = text.find("\"median\"")?;
    let rest = &text[at..];
    let key = "\"point_estimate\":";
    let start = rest.find(key)? + key.len();
    let end = rest[start..].find(',')? + start;
    rest[start..end].trim().parse().ok()
}

fn main() {
    let mut criterion = Criterion::default().configure_from_args();
    closed_loops(&mut criterion);
    criterion.final_summary();
    let per_step = |name: &str, steps: usize| median_ns(name).map(|ns| ns / steps as f64 / 1e3);
    for (name, _, steps) in cases() {
        let reference = if name.contains("fig06") {
            "lmga_fig06"
        } else {
            "lmga_cstr"
        };
        if let (Some(us), Some(lmga)) = (per_step(name, steps), per_step(reference, steps)) {
            println!(
                "{name} per step (median): {us:.1} µs, ratio to {reference} {:.3}",
                us / lmga
            );
        }
    }
}
