//! `compare.json` and `summary.json` of one run report the same median and p95 of the step
//! time and the same median of the iterations: both use the nearest-rank percentile of
//! `strata::sim::percentile`.

use serde_json::Value;
use strata::scenario::{Comparison, Scenario};
use strata::sim::{RunComparison, percentile};

const OPEN_LOOP: &str = include_str!("../../../scenarios/two_tank/open_loop.toml");

fn number(document: &Value, path: &[&str]) -> f64 {
    let mut v = document;
    for key in path {
        v = &v[*key];
    }
    v.as_f64()
        .unwrap_or_else(|| panic!("{} is {v}", path.join(".")))
}

#[test]
fn compare_json_and_summary_json_agree_on_the_percentiles_of_one_run() {
    let built = Scenario::from_toml_str(OPEN_LOOP, "open_loop.toml")
        .unwrap()
        .build()
        .unwrap();
    let mut comparison =
        Comparison::run(vec![("open_loop.toml".into(), built)], &mut |_, _, _| {}).unwrap();
    // Step times and iteration counts set by hand (the recorded ones are wall-clock times):
    // an even count, where a median taken at `len/2` or at a rounded `(len−1)·q` differs from
    // the nearest rank.
    let run = &mut comparison.runs[0];
    let steps = &mut run.outcome.trajectory.steps;
    assert_eq!(steps.len(), 600);
    for (k, step) in steps.iter_mut().enumerate() {
        step.compute_time_us = (k % 40) as f64 + 1.0;
        step.iterations = k % 4;
    }
    run.measures = RunComparison::of(
        &run.outcome.trajectory,
        &run.built.bounds,
        &comparison.output_weights,
        &comparison.move_weights,
    );
    let compare: Value = serde_json::from_str(&comparison.json()).unwrap();
    let run = &comparison.runs[0];
    let summary: Value = serde_json::from_str(&run.built.summary_json(&run.outcome)).unwrap();
    let row = &compare["runs"][0];
    // 600 samples of 1..=40 µs, 15 each: rank 300 is 20 µs, rank 570 is 38 µs.
    assert_eq!(
        number(row, &["step_time_us", "median"]).to_bits(),
        20.0f64.to_bits()
    );
    assert_eq!(
        number(row, &["step_time_us", "p95"]).to_bits(),
        38.0f64.to_bits()
    );
    for field in ["median", "p95", "max"] {
        assert_eq!(
            number(row, &["step_time_us", field]).to_bits(),
            number(&summary, &["compute_time_us", field]).to_bits(),
            "step time {field}"
        );
    }
    // Iterations 0..=3, 150 each: rank 300 is 1.
    assert_eq!(
        number(row, &["iterations", "median"]).to_bits(),
        1.0f64.to_bits()
    );
    assert_eq!(
        number(&summary, &["iterations", "median"]).to_bits(),
        1.0f64.to_bits()
    );
}

#[test]
fn the_nearest_rank_percentile_is_one_of_the_values() {
    assert_eq!(percentile(&[1, 2, 3, 4], 0.5), Some(2));
    assert_eq!(percentile(&[1, 2, 3, 4], 0.95), Some(4));
    assert_eq!(percentile(&[7], 0.0), Some(7));
    assert_eq!(percentile::<u8>(&[], 0.5), None);
    let twenty: Vec<u32> = (1..=20).collect();
    assert_eq!(percentile(&twenty, 0.95), Some(19));
}

#[test]
fn summary_json_and_compare_json_give_the_inputs_total_variation_from_the_initial_input() {
    let built = Scenario::from_toml_str(OPEN_LOOP, "open_loop.toml")
        .unwrap()
        .build()
        .unwrap();
    let mut comparison =
        Comparison::run(vec![("open_loop.toml".into(), built)], &mut |_, _, _| {}).unwrap();
    // Inputs set by hand: u(−1) = 20, then 25, 20, 20, 30, then held at 30: Σ|Δu| = 5 + 5 + 0
    // + 10 = 20 (a plan flipping between two values shows, a held input adds nothing).
    let run = &mut comparison.runs[0];
    run.outcome.trajectory.initial_input = vec![20.0];
    for (k, step) in run.outcome.trajectory.steps.iter_mut().enumerate() {
        step.input[0] = [25.0, 20.0, 20.0].get(k).copied().unwrap_or(30.0);
    }
    run.measures = RunComparison::of(
        &run.outcome.trajectory,
        &run.built.bounds,
        &comparison.output_weights,
        &comparison.move_weights,
    );
    let compare: Value = serde_json::from_str(&comparison.json()).unwrap();
    let run = &comparison.runs[0];
    let summary: Value = serde_json::from_str(&run.built.summary_json(&run.outcome)).unwrap();
    let name = run.built.simulation.plant().info().inputs[0].name.clone();
    assert_eq!(
        number(&compare["runs"][0], &["input_total_variation", &name]).to_bits(),
        20.0f64.to_bits()
    );
    assert_eq!(
        number(&summary, &["input_total_variation", &name]).to_bits(),
        20.0f64.to_bits()
    );
}
