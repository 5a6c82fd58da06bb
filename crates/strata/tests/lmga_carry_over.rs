//! Settings of the GA that carry over between plants: the mutation spread relative to the
//! input range (`mutation_scale`), the warm start ("hold" and the shifted previous best in the
//! initial population), and setpoint goals met within a tolerance. The chapter's behaviour is
//! the default: without the new keys nothing changes.

use strata::control::{ControlOutput, ControlStatus, Observation};
use strata::scenario::{Scenario, ScenarioError};
use strata::sim::Trajectory;

const FIG13: &str = include_str!("../../../scenarios/two_tank/fig13.toml");

fn replaced(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the scenario");
    text.replacen(from, to, 1)
}

fn run(text: &str) -> Trajectory {
    let mut built = Scenario::from_toml_str(text, "test.toml")
        .and_then(|s| s.build())
        .expect("builds");
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.trajectory
}

fn build_error(text: &str) -> ScenarioError {
    match Scenario::from_toml_str(text, "test.toml").and_then(|s| s.build()) {
        Ok(_) => panic!("the scenario should be rejected"),
        Err(e) => e,
    }
}

fn field_of(error: &ScenarioError) -> String {
    match error {
        ScenarioError::Invalid { field, .. } => field.clone(),
        other => format!("parse: {other}"),
    }
}

#[test]
fn a_relative_scale_equal_to_the_variance_gives_the_same_trajectory() {
    // u ∈ [20, 80]: σ = 0.125·60 = 7.5 = √56.25, both exact in binary.
    let variance = run(&replaced(
        FIG13,
        "mutation_variance = 5.0 ",
        "mutation_variance = 56.25",
    ));
    let scale = run(&replaced(
        FIG13,
        "mutation_variance = 5.0 ",
        "mutation_scale = 0.125  ",
    ));
    assert!(variance.same_signals(&scale));
    // And the spread matters: the chapter's σ² = 5 gives another trajectory.
    assert!(!run(FIG13).same_signals(&scale));
}

#[test]
fn the_warm_start_is_deterministic_and_changes_the_search() {
    let warm = replaced(FIG13, "seed = 1", "seed = 1\nwarm_start = true");
    let a = run(&warm);
    let b = run(&warm);
    assert!(a.same_signals(&b));
    assert!(!a.same_signals(&run(FIG13)));
    assert!(a.steps.iter().all(|s| s.status == ControlStatus::Solved));
    // The explicit chapter setting is the default.
    let cold = run(&replaced(FIG13, "seed = 1", "seed = 1\nwarm_start = false"));
    assert!(cold.same_signals(&run(FIG13)));
}

#[test]
fn a_warm_started_step_allocates_nothing_after_the_first() {
    for text in [
        replaced(FIG13, "seed = 1", "seed = 1\nwarm_start = true"),
        replaced(
            include_str!("../../../scenarios/cstr/lmga_two_inputs_prioritised.toml"),
            "seed = ",
            "warm_start = true\nseed = ",
        ),
    ] {
        let counts = allocations_per_step(&text, 20);
        assert!(counts[0] > 0, "the counter counts: {counts:?}");
        assert!(counts[1..].iter().all(|c| *c == 0), "{counts:?}");
    }
}

/// The allocations made inside each control step of the scenario's loop.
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
        counts.push(usize::try_from(info.count_total).unwrap_or(usize::MAX));
        plant.step(&x, &output.input, &mut x_next);
        std::mem::swap(&mut x, &mut x_next);
        u.copy_from_slice(&output.input);
    }
    counts
}

/// Fig. 13 with a fourth level, y1 = 50 (g4), below the setpoint goal g3 on y2.
fn with_g4(g3_tolerance: &str) -> String {
    let g3 = "goals = [{ name = \"g3\", output = \"y2\", setpoint = 30.0, smoothing = 0.95 }]";
    replaced(
        FIG13,
        g3,
        &format!(
            "goals = [{{ name = \"g3\", output = \"y2\", setpoint = 30.0, smoothing = 0.95{g3_tolerance} }}]\n[[problem.levels]]\ngoals = [{{ name = \"g4\", output = \"y1\", setpoint = 50.0, smoothing = 0.95 }}]"
        ),
    )
}

#[test]
fn a_setpoint_tolerance_lets_the_lower_level_act() {
    let mean = |t: &Trajectory, name: &str| t.output_mean(name, 100.0, 150.0).expect(name);
    let exact = run(&with_g4(""));
    let tolerant = run(&with_g4(", tolerance = 1.0"));
    let (y1_exact, y1_tol) = (mean(&exact, "y1"), mean(&tolerant, "y1"));
    let y2_tol = mean(&tolerant, "y2");
    eprintln!("y1 exact {y1_exact}, y1 tolerant {y1_tol}, y2 tolerant {y2_tol}");
    // Only one input: in steady state y1 and y2 move together, so y2 = 30 holds y1 near
    // 51.99 % (SPEC A, Fig. 13); with ±1 % on y2, g4 pulls y1 towards 50 %.
    assert!(y1_tol < y1_exact - 0.3, "y1 {y1_exact} -> {y1_tol}");
    // g3 is still met within its tolerance (plus the GA's steady-state ripple, 0.1 %).
    assert!((y2_tol - 30.0).abs() <= 1.0 + 0.1, "y2 = {y2_tol}");
}

#[test]
fn bad_values_of_the_new_keys_name_the_field() {
    let both = replaced(FIG13, "seed = 1", "seed = 1\nmutation_scale = 0.1");
    let cases = [
        (both, "controller.mutation_scale"),
        (
            replaced(FIG13, "mutation_variance = 5.0 ", "mutation_scale = 0.0  "),
            "controller.mutation_scale",
        ),
        (
            replaced(FIG13, "mutation_variance = 5.0 ", "mutation_scale = -1.0 "),
            "controller.mutation_scale",
        ),
        (
            replaced(FIG13, "seed = 1", "seed = 1\nmutation_fine = 0.0"),
            "controller.mutation_fine",
        ),
        (
            replaced(FIG13, "seed = 1", "seed = 1\nmutation_fine = 2.0"),
            "controller.mutation_fine",
        ),
        (
            with_g4(", tolerance = -0.5"),
            "problem.levels[2].goals[0].tolerance",
        ),
        (
            replaced(
                FIG13,
                "range = [40.0, 60.0] }",
                "range = [40.0, 60.0], tolerance = 1.0 }",
            ),
            "problem.levels[0].goals[0].tolerance",
        ),
    ];
    for (text, field) in cases {
        let error = build_error(&text);
        assert_eq!(field_of(&error), field, "{error}");
        let message = error.to_string();
        assert!(message.contains(field), "{message}");
    }
}
