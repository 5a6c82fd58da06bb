//! Sweeps: every variant is the scenario with the swept values, results do not depend on the
//! number of threads, and bad `[sweep]` sections are refused naming the key.

use strata::sweep::{Sweep, run_sweep};

const BASE: &str = include_str!("../../../scenarios/cstr/epsac_ekf_sweep.toml");

/// The campaign cut to 8 plants and 1200 s, with two noise seeds: 16 runs.
fn small() -> String {
    BASE.replace("duration = 3600.0", "duration = 1200.0")
        .replace(
            "plant = { k10 = [\"+\", \"-\"], k20 = [\"+\", \"-\"], k30 = [\"+\", \"-\"], dh_ab = [\"+\", \"-\"], dh_bc = [\"+\", \"-\"], dh_ad = [\"+\", \"-\"] }",
            "plant = { k10 = [\"+\", \"-\"], k20 = [\"+\", \"-\"], dh_ab = [\"+\", 4.0] }\nnoise_seeds = { from = 1, to = 2 }",
        )
}

#[test]
fn the_results_do_not_depend_on_the_number_of_threads() {
    let text = small();
    assert_ne!(text, BASE);
    let sweep = Sweep::from_toml_str(&text, "small.toml").expect("sweep");
    assert_eq!(sweep.len(), 16);
    let all: Vec<usize> = (0..sweep.len()).collect();
    let one = run_sweep(&sweep, &all, 1, &|_| {}).expect("one thread");
    let two = run_sweep(&sweep, &all, 2, &|_| {}).expect("two threads");
    assert_eq!(one.len(), 16);
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(a.index, b.index);
        assert_eq!(a.values, b.values);
        assert_eq!(a.passed, b.passed);
        assert_eq!(a.trajectory.len(), b.trajectory.len());
        for (s, t) in a.trajectory.steps.iter().zip(&b.trajectory.steps) {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&s.state),
                bits(&t.state),
                "run {} at t = {}",
                a.index,
                s.time
            );
            assert_eq!(bits(&s.outputs), bits(&t.outputs));
            assert_eq!(bits(&s.input), bits(&t.input));
        }
        for (o, p) in a.offsets.iter().zip(&b.offsets) {
            assert_eq!(o.offset.to_bits(), p.offset.to_bits());
        }
    }
    // The swept values reach the runs: two seeds give two noise draws, two plants differ.
    let y = |i: usize| one[i].trajectory.steps[5].outputs[2];
    assert_ne!(y(0).to_bits(), y(1).to_bits(), "noise seeds 1 and 2");
    assert_eq!(one[0].values[0], ("dh_ab".to_string(), "+".to_string()));
    assert_eq!(one[8].values[0].1, "4.0");
    assert_eq!(
        one[1].values[3],
        ("noise_seed".to_string(), "2".to_string())
    );
    let x = |i: usize| one[i].trajectory.steps[30].state[1];
    assert_ne!(x(0).to_bits(), x(2).to_bits(), "k20 + and -");
}

#[test]
fn a_variant_is_a_complete_scenario() {
    let sweep = Sweep::from_toml_str(&small(), "small.toml").expect("sweep");
    let variant = sweep.variant(3).expect("variant");
    assert!(!variant.text.contains("[sweep]"));
    let scenario =
        strata::scenario::Scenario::from_toml_str(&variant.text, "v.toml").expect("toml");
    assert_eq!(scenario.name(), "cstr_epsac_ekf_sweep_0003");
    let built = scenario.build().expect("build");
    let k20 = built
        .simulation
        .plant()
        .parameters()
        .into_iter()
        .find(|p| p.name == "k20")
        .expect("k20");
    // Variant 3: dh_ab = +, k10 = +, k20 = −, noise seed 2 (the last axis varies fastest).
    assert_eq!(k20.value.to_bits(), (1.287e12f64 - 0.04e12).to_bits());
}

#[test]
fn bad_sweeps_are_refused_naming_the_key() {
    let base = small();
    let cases = [
        (
            "dh_ab = [\"+\", 4.0]",
            "dh_xy = [\"+\"]",
            "plant.parameters.dh_xy",
        ),
        ("dh_ab = [\"+\", 4.0]", "dh_ab = []", "sweep.plant.dh_ab"),
        (
            "noise_seeds = { from = 1, to = 2 }",
            "noise_seeds = [-1]",
            "sweep.noise_seeds",
        ),
        (
            "tolerance = { c_B = 0.02 }",
            "tolerance = { c_X = 0.02 }",
            "sweep.tolerance.c_X",
        ),
        (
            "tolerance = { c_B = 0.02 }",
            "tolerance = { c_B = 0.02 }\nrepeat = 2",
            "sweep.repeat",
        ),
        (
            "tolerance = { c_B = 0.02 }",
            "tolerance = { c_B = 0.02 }\nkeys = { \"problem.prediction_horizon\" = [3, 0] }",
            "problem.prediction_horizon",
        ),
        (
            "tolerance = { c_B = 0.02 }",
            "tolerance = { c_B = 0.02 }\nkeys = { \"nothing.here\" = [1] }",
            "the scenario has no [nothing]",
        ),
    ];
    for (from, to, expected) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let message = match Sweep::from_toml_str(&text, "bad.toml") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted: {to}"),
        };
        assert!(message.contains(expected), "{expected} in: {message}");
    }
    let no_sweep = base[..base.find("[sweep]").expect("[sweep]")].to_string();
    assert!(Sweep::from_toml_str(&no_sweep, "x.toml").is_err());
    let no_noise = base.replace("[noise]", "[unused]");
    assert!(Sweep::from_toml_str(&no_noise, "x.toml").is_err());
}
