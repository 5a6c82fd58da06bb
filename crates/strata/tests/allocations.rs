//! No heap allocation inside a control step after the first, for the optimising controllers:
//! a counting global allocator (`allocation-counter`, counting the calling thread only) counts
//! the allocations made while `compute_into` runs, over closed loops of the shipped scenarios.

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
            state: &x,
            previous_input: &u,
            reference: &reference,
            measured_disturbances: &[],
        };
        let mut result = Ok(());
        let info = allocation_counter::measure(|| {
            result = controller.compute_into(&observation, &mut output);
        });
        result.expect("step");
        counts.push(usize::try_from(info.count_total).unwrap_or(usize::MAX));
        plant.step(&x, &output.input, &mut x_next);
        std::mem::swap(&mut x, &mut x_next);
        u.copy_from_slice(&output.input);
    }
    counts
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
    ];
    let counted: Vec<(&str, Vec<usize>)> = cases
        .iter()
        .map(|(name, text, steps)| (*name, allocations_per_step(text, *steps)))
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
