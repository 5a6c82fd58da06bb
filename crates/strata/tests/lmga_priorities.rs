//! Lexicographic behaviour of the LMGA: swapping levels changes the opening moves as in
//! Figs 5-8; a goal below a never-met setpoint goal changes nothing (Figs 11, 12).

mod lmga_support;

use lmga_support::{g1, g2, g3, g4, order_a, order_b, run, settings};
use proptest::prelude::*;
use strata::problem::{ExtremumSense, Goal, GoalSignal, Priorities, combined_fitness, is_met};

#[test]
fn order_a_holds_u_low_and_order_b_opens_at_full_rate() {
    // Fig. 6: y1(0) = 80 is above g1, so [A] keeps u at 20 %; Fig. 8: y2(0) = 0 is below g2,
    // so [B] raises u as fast as allowed.
    let a = run(&order_a(), settings(20, 1), 8);
    let b = run(&order_b(), settings(20, 1), 8);
    let ua = a.input("u").expect("u");
    let ub = b.input("u").expect("u");
    assert!(ua.iter().all(|u| *u < 20.25), "order [A]: {ua:?}");
    let mut previous = 20.0;
    for u in &ub {
        assert!(u - previous > 4.5, "order [B]: {ub:?}");
        previous = *u;
    }
}

#[test]
fn a_goal_below_g3_is_never_considered() {
    let three = run(&order_a(), settings(20, 5), 20);
    let four = run(
        &Priorities::lexicographic(vec![g1(), g2(), g3(), g4()]),
        settings(20, 5),
        20,
    );
    assert!(three.same_signals(&four));
}

#[test]
fn grid_reference_is_never_beaten_by_much() {
    use strata::control::Controller;
    use strata::control::Observation;
    use strata::control::lmga::LmgaController;
    let (p, settings) = settings(20, 2);
    let mut c =
        LmgaController::new(lmga_support::problem(&order_b(), p), settings).expect("controller");
    let obs = Observation {
        step: 0,
        time: 0.0,
        outputs: &[80.0, 0.0],
        plant_state: strata::observation::PlantState::new(&[80.0, 0.0]),
        previous_input: &[20.0],
        reference: &[f64::NAN; 2],
        measured_disturbances: &[],
    };
    let grid = c.grid_optimum(&obs, 2001).expect("grid");
    let out = c.compute(&obs).expect("step");
    let ga = out
        .diagnostics
        .iter()
        .find(|(n, _)| *n == "fitness")
        .map(|(_, v)| *v)
        .expect("fitness diagnostic");
    assert!(grid.feasible);
    // The grid's refinement resolves Δu to ~1e-5 %, far below the GA's resolution.
    assert!(
        ga <= grid.fitness + 1e-9,
        "GA {ga} above the grid optimum {}",
        grid.fitness
    );
    assert!(grid.fitness - ga < 1e-2, "GA {ga}, grid {}", grid.fitness);
}

fn lower_goal() -> impl Strategy<Value = Goal> {
    prop_oneof![
        (0.0..100.0f64, 0.0..50.0f64).prop_map(|(low, w)| Goal::range(
            "extra",
            GoalSignal::Output(0),
            low,
            low + w
        )),
        (0.0..100.0f64, 0.0..0.99f64).prop_map(|(s, a)| Goal::setpoint(
            "extra",
            GoalSignal::Output(0),
            s,
            a
        )),
        (20.0..80.0f64).prop_map(|t| Goal::extremum(
            "extra",
            GoalSignal::Input(0),
            ExtremumSense::Minimize,
            Some(t)
        )),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The pure rule: appending a level never changes the combined fitness when some level is
    /// unmet (bit for bit).
    #[test]
    fn appending_a_level_below_an_unmet_one_changes_nothing(
        levels in proptest::collection::vec(0.0..1.0f64, 1..5),
        extra in 0.0..=1.0f64,
    ) {
        prop_assume!(levels.iter().any(|f| !is_met(*f)));
        let before = combined_fitness(levels.iter().copied());
        let after = combined_fitness(levels.iter().copied().chain([extra]));
        prop_assert_eq!(before.to_bits(), after.to_bits());
    }
}

proptest! {
    // Closed loops are costly in debug builds: few cases, short runs, short horizon.
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// The closed loop: a lower-priority goal of any kind below the setpoint goal g3 leaves
    /// the lexicographic result bit-identical.
    #[test]
    fn adding_a_lower_priority_goal_never_changes_the_lexicographic_result(
        extra in lower_goal(),
        seed in 0u64..1000,
    ) {
        let settings = settings(5, seed);
        let three = run(&order_a(), settings.clone(), 12);
        let four = run(&Priorities::lexicographic(vec![g1(), g2(), g3(), extra]), settings, 12);
        prop_assert!(three.same_signals(&four));
    }
}
