//! No heap allocation inside a control step after the first, for the optimising controllers:
//! a counting global allocator (`allocation-counter`, counting the calling thread only) counts
//! the allocations made while `compute_into` and `prepare` run, over closed loops of the shipped scenarios:
//! every controller kind (LMGA, PSMGA, EPSAC, NMPC with each gradient and Hessian) and the
//! estimators in front of them. PANOC, the cross-check backend, is covered on its plain path
//! (no rate or output bounds), which allocates exactly once per step inside Optimization
//! Engine; its augmented-Lagrangian path (rate or output bounds) allocates inside Optimization
//! Engine at every cost evaluation (`AlmFactory::psi`) and is not held to this rule.

use strata::control::{ControlOutput, Observation};
use strata::scenario::Scenario;

/// Runs the scenario's loop by hand and returns the allocations made inside each control
/// step.
fn allocations_per_step(text: &str, steps: usize) -> Vec<usize> {
    let built = Scenario::from_toml_str(text, "scenario.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let mut controller = built.controller;
    let sim = &built.simulation;
    let plant = sim.plant().clone_box();
    let info = plant.info().clone();
    let mut x = sim.initial_state().to_vec();
    let mut x_next = x.clone();
    let mut u = sim.initial_input().to_vec();
    let mut y = vec![0.0; info.output_dim()];
    let reference = sim.initial_reference().to_vec();
    let mut output = ControlOutput::default();
    let mut counts = Vec::with_capacity(steps);
    for k in 0..steps {
        plant.output(&x, &mut y);
        let observation = Observation {
            step: k,
            time: k as f64 * plant.sample_time(),
            outputs: &y,
            plant_state: strata::observation::PlantState::new(&x),
            previous_input: &u,
            reference: &reference,
            measured_disturbances: &[],
        };
        let mut result = Ok(());
        let info = allocation_counter::measure(|| {
            result = controller.compute_into(&observation, &mut output);
        });
        result.expect("step");
        plant.step(&x, &output.input, &mut x_next);
        // The preparation of the next sample (a real-time iteration's first phase; nothing
        // for the other controllers) belongs to the step.
        let mut prepared = Ok(false);
        let preparation = allocation_counter::measure(|| {
            prepared = controller.prepare();
        });
        prepared.expect("prepare");
        counts.push(
            usize::try_from(info.count_total + preparation.count_total).unwrap_or(usize::MAX),
        );
        std::mem::swap(&mut x, &mut x_next);
        u.copy_from_slice(&output.input);
    }
    counts
}

/// `text` with `setting` (a `key = value` line) added to its `[controller.nmpc]` table.
fn with_nmpc_setting(text: &str, setting: &str) -> String {
    assert!(
        text.contains("[controller.nmpc]\n"),
        "the scenario has [controller.nmpc]"
    );
    text.replacen(
        "[controller.nmpc]\n",
        &format!("[controller.nmpc]\n{setting}\n"),
        1,
    )
}

fn assert_none_after_the_first(name: &str, counts: &[usize]) {
    assert!(
        counts[1..].iter().all(|c| *c == 0),
        "{name}: allocations per step {counts:?}"
    );
}

/// Every case's counts, for the message of a failure.
fn summary(counted: &[(&str, Vec<usize>)]) -> String {
    counted
        .iter()
        .map(|(n, c)| format!("{n}: {:?}", &c[..c.len().min(8)]))
        .collect::<Vec<_>>()
        .join("; ")
}

#[test]
fn optimising_controllers_do_not_allocate_after_the_first_step() {
    let cases = [
        (
            "lmga fig06",
            include_str!("../../../scenarios/two_tank/fig06.toml"),
            40,
        ),
        (
            "psmga fig15",
            include_str!("../../../scenarios/two_tank/fig15.toml"),
            40,
        ),
        (
            "lmga two inputs, prioritised",
            include_str!("../../../scenarios/cstr/lmga_two_inputs_prioritised.toml"),
            10,
        ),
        (
            "lmga grid",
            include_str!("../../../scenarios/two_tank/fig06_grid.toml"),
            5,
        ),
        (
            "epsac robot (output bounds)",
            include_str!("../../../scenarios/robot/epsac_setpoint.toml"),
            60,
        ),
        (
            "epsac cstr",
            include_str!("../../../scenarios/cstr/epsac_fig2.toml"),
            40,
        ),
        (
            "nmpc robot (sqp, output bounds)",
            include_str!("../../../scenarios/robot/nmpc_setpoint.toml"),
            60,
        ),
        (
            "nmpc cstr fig2",
            include_str!("../../../scenarios/cstr/nmpc_fig2.toml"),
            40,
        ),
        (
            "nmpc cstr N2 = 20, Nu = 20",
            include_str!("../../../scenarios/cstr/nmpc_setpoint_n20.toml"),
            15,
        ),
    ];
    let n20 = include_str!("../../../scenarios/cstr/nmpc_setpoint_n20.toml");
    let variants = [
        (
            "nmpc cstr N2 = 20, bfgs",
            with_nmpc_setting(n20, "hessian = \"bfgs\""),
            15,
        ),
        (
            "nmpc cstr N2 = 20, the KKT test before the QP",
            with_nmpc_setting(n20, "kkt_tolerance = 1e-8"),
            15,
        ),
        (
            "nmpc cstr N2 = 20, rti",
            with_nmpc_setting(n20, "nlp_solver = \"rti\""),
            15,
        ),
        (
            "nmpc cstr ekf, rti",
            format!(
                "{}\n[controller.nmpc]\nnlp_solver = \"rti\"\n",
                include_str!("../../../scenarios/cstr/nmpc_ekf_fig2.toml")
            ),
            40,
        ),
        (
            "nmpc cstr N2 = 20, forward gradient",
            with_nmpc_setting(n20, "gradient = \"forward\""),
            15,
        ),
        (
            "epsac cstr fig2, one iteration (prepared)",
            include_str!("../../../scenarios/cstr/epsac_fig2.toml").replacen(
                "max_iterations = 10",
                "max_iterations = 1",
                1,
            ),
            40,
        ),
        (
            "nmpc cstr N2 = 20, gauss_newton without the proximal term",
            with_nmpc_setting(n20, "hessian = \"gauss_newton\"\nproximal_weight = 0.0"),
            15,
        ),
        (
            "epsac cstr N2 = 20, ltv iterated",
            n20.replacen("kind = \"nmpc\"", "kind = \"epsac\"", 1),
            15,
        ),
        (
            "nmpc cstr ekf",
            include_str!("../../../scenarios/cstr/nmpc_ekf_fig2.toml").to_string(),
            40,
        ),
        (
            "epsac cstr ekf",
            include_str!("../../../scenarios/cstr/epsac_ekf_fig2.toml").to_string(),
            40,
        ),
    ];
    let counted: Vec<(&str, Vec<usize>)> = cases
        .iter()
        .map(|(name, text, steps)| (*name, allocations_per_step(text, *steps)))
        .chain(
            variants
                .iter()
                .map(|(name, text, steps)| (*name, allocations_per_step(text, *steps))),
        )
        .collect();
    eprintln!("{}", summary(&counted));
    // The counter does count: the first steps size their buffers.
    assert!(
        counted.iter().all(|(_, c)| c[0] > 0),
        "no allocation counted at all: {}",
        summary(&counted)
    );
    for (name, counts) in &counted {
        assert_none_after_the_first(name, counts);
    }
}

/// The PANOC backend allocates exactly once per solve, inside Optimization Engine: its
/// `PANOCEngine::init` builds a `LipschitzEstimator`, whose constructor allocates a workspace
/// vector (optimization_engine 0.12, `lipschitz_estimator.rs`); nothing in strata's part of
/// the step allocates.
#[test]
fn the_panoc_backend_allocates_once_per_step_inside_optimization_engine() {
    let n20 = include_str!("../../../scenarios/cstr/nmpc_setpoint_n20.toml");
    let counts = allocations_per_step(&with_nmpc_setting(n20, "nlp_solver = \"panoc\""), 8);
    assert!(
        counts[0] > 1,
        "the first step sizes its buffers: {counts:?}"
    );
    assert!(
        counts[1..].iter().all(|c| *c == 1),
        "allocations per step {counts:?}"
    );
}
