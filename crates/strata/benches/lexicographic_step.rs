//! The chapter's Fig. 6 problem (order [A], p = 20, stair-like β = 0.85) solved two ways over
//! the same 150-sample closed loop, reported per control step:
//!
//! - `lmga/fig06`: the LMGA of `scenarios/two_tank/fig06.toml` (M = 10, 20 generations);
//! - `epsac/fig06`: lexicographic EPSAC on the same problem and predictions (the GA's
//!   one-step compensation), the lexicographic QP of the goals' residuals in each iteration.
//!
//! `cargo bench -p strata --bench lexicographic_step`; the ratio EPSAC / LMGA per step is
//! printed at the end from the medians of criterion's estimates (target chosen here: ≤ 0.1).

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput};
use strata::scenario::Scenario;

const FIG06: &str = include_str!("../../../scenarios/two_tank/fig06.toml");
const STEPS: usize = 150;

/// Fig. 6 with its `[controller]` replaced by lexicographic EPSAC.
fn epsac_text() -> String {
    let head = FIG06
        .split("[controller]")
        .next()
        .expect("fig06 has a [controller]");
    format!(
        "{head}[controller]\nkind = \"epsac\"\n\n[estimator]\nkind = \"one_step_compensation\"\n"
    )
}

fn closed_loops(c: &mut Criterion) {
    let epsac = epsac_text();
    let mut group = c.benchmark_group("lexicographic-loop");
    group.sample_size(20);
    group.throughput(Throughput::Elements(STEPS as u64));
    for (name, text) in [("lmga_fig06", FIG06), ("epsac_fig06", epsac.as_str())] {
        let scenario = Scenario::from_toml_str(text, "fig06.toml").expect("fig06");
        assert_eq!(scenario.build().expect("builds").simulation.steps(), STEPS);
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
    if let (Some(lmga), Some(epsac)) = (median_ns("lmga_fig06"), median_ns("epsac_fig06")) {
        let (lmga, epsac) = (lmga / STEPS as f64, epsac / STEPS as f64);
        println!(
            "Fig. 6 per step (median): lmga {:.1} µs, lexicographic epsac {:.1} µs, ratio {:.3}",
            lmga / 1e3,
            epsac / 1e3,
            epsac / lmga
        );
    }
}
