//! Goals as residuals and the exact lexicographic solver: at random plans a goal's residuals
//! add up to its objective (every kind); on random small linearised problems the level-by-level
//! QPs give a point no grid point beats lexicographically (a lower level never improves at the
//! cost of a higher one), conflicts make the lower level give way, and critical goals are hard.

#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use strata::control::ControlStatus;
use strata::problem::{
    ExtremumSense, Goal, GoalKind, GoalSignal, HorizonView, ResidualBand, ResidualOrder, Setpoint,
};
use strata::sim::Trajectory;
use strata::solve::qp::{QpBackend, QpSettings, QpSolver};
use strata::solve::{
    LevelSolver, LexicographicProblem, LexicographicSolver, LexicographicStatus, PriorityTolerance,
};

/// A random goal of kind `kind` (0 range, 1 setpoint, 2 setpoint with tolerance, 3 minimise,
/// 4 maximise, 5-7 kinds 0-2 in the ℓ1 form, `order = 1`) on output 0, output 1 or input 0.
fn random_goal(rng: &mut ChaCha8Rng, kind: usize) -> Goal {
    let signal = match rng.random_range(0..3) {
        0 => GoalSignal::Output(0),
        1 => GoalSignal::Output(1),
        _ => GoalSignal::Input(0),
    };
    let a: f64 = rng.random_range(-5.0..5.0);
    let b: f64 = a + rng.random_range(0.0..4.0);
    let alpha = rng.random_range(0.0..0.99);
    match kind {
        0 => Goal::range("g", signal, a, b),
        1 => Goal::setpoint("g", signal, a, alpha),
        2 => Goal::setpoint("g", signal, a, alpha).with_tolerance(rng.random_range(0.01..2.0)),
        3 => Goal::extremum("g", signal, ExtremumSense::Minimize, Some(a)),
        4 => Goal::extremum("g", signal, ExtremumSense::Maximize, Some(a)),
        _ => random_goal(rng, kind - 5).with_order(ResidualOrder::Linear),
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        rng_seed: RngSeed::Fixed(0x1e5_2026),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn residuals_add_up_to_the_goal_objective(
        seed in 0u64..1_000_000,
        kind in 0usize..8,
        p in 1usize..25,
        nan_reference in proptest::bool::ANY,
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut goal = random_goal(&mut rng, kind);
        if nan_reference
            && let GoalKind::Setpoint { setpoint, .. } = &mut goal.kind
        {
            *setpoint = Setpoint::FollowReference;
        }
        let outputs: Vec<f64> = (0..2 * p).map(|_| rng.random_range(-8.0..8.0)).collect();
        let inputs: Vec<f64> = (0..p).map(|_| rng.random_range(-8.0..8.0)).collect();
        let view = HorizonView { outputs: &outputs, inputs: &inputs, output_dim: 2, input_dim: 1 };
        let mut reference = vec![0.0; p];
        // A NaN closed-loop reference (not yet set) gives a NaN trajectory: no terms.
        goal.reference_trajectory(rng.random_range(-8.0..8.0), f64::NAN, &mut reference);
        let objective = goal.objective(&view, &reference);
        let (mut bands, mut residuals) = (Vec::new(), Vec::new());
        goal.residuals(&view, &reference, &mut bands, &mut residuals);
        let order = goal.residual_order();
        prop_assert_eq!(order == ResidualOrder::Linear, kind >= 3);
        let sum: f64 = residuals.iter().map(|r| order.cost(*r)).sum();
        prop_assert!(
            (sum - objective).abs() <= 1e-12 * (1.0 + objective),
            "Σ r² = {sum}, J = {objective}"
        );
    }
}

/// Levels of a random problem: per level, terms `(constant, gradient, band, order, weight)`.
type Terms = Vec<(usize, f64, Vec<f64>, ResidualBand, ResidualOrder, f64)>;

fn random_problem(seed: u64, n: usize, levels: usize) -> Terms {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut terms = Vec::new();
    for level in 0..levels {
        for _ in 0..rng.random_range(1..4) {
            let gradient: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let constant = rng.random_range(-2.0..2.0);
            let low: f64 = rng.random_range(-2.0..2.0);
            let (low, high, order) = match rng.random_range(0..4) {
                0 => (low, low, ResidualOrder::Squared),
                1 => (
                    low,
                    low + rng.random_range(0.0..1.0),
                    ResidualOrder::Squared,
                ),
                2 => (f64::NEG_INFINITY, low, ResidualOrder::Linear),
                _ => (low, f64::INFINITY, ResidualOrder::Squared),
            };
            let weight = rng.random_range(0.5..3.0);
            terms.push((
                level,
                constant,
                gradient,
                ResidualBand {
                    sample: 0,
                    low,
                    high,
                },
                order,
                weight,
            ));
        }
    }
    terms
}

fn build(n: usize, levels: usize, terms: &Terms, bound: f64) -> LexicographicProblem {
    let mut p = LexicographicProblem::new(n, levels);
    for c in 0..n {
        p.push_hard_row(-bound, bound)[c] = 1.0;
    }
    for (level, constant, gradient, band, order, weight) in terms {
        p.push_term(*level, *constant, *band, *weight, *order, false)
            .copy_from_slice(gradient);
    }
    p
}

/// `J` of every level at `x`.
fn objectives(levels: usize, terms: &Terms, x: &[f64]) -> Vec<f64> {
    let mut j = vec![0.0; levels];
    for (level, constant, gradient, band, order, weight) in terms {
        let v = constant + gradient.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        j[*level] += weight * order.cost(band.residual(v));
    }
    j
}

fn qp() -> QpSolver {
    QpSolver::new(QpSettings::default(), QpBackend::Automatic).expect("default settings")
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        rng_seed: RngSeed::Fixed(0x1e5_0001),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// For every level `k`, no grid point that does at least as well as the solution on every
    /// higher level does better on level `k` (beyond the rounding of the tolerances); in
    /// particular level 1 is never worse than its grid minimum.
    #[test]
    fn no_grid_point_beats_the_solution_lexicographically(
        seed in 0u64..1_000_000,
        n in 1usize..3,
        levels in 1usize..4,
    ) {
        let terms = random_problem(seed, n, levels);
        let bound = 1.0;
        let problem = build(n, levels, &terms, bound);
        let tolerance = PriorityTolerance { relative: 0.0, absolute: 1e-9 };
        let mut solver = LexicographicSolver::new(tolerance);
        let mut qp = qp();
        let solution = solver.solve(&problem, &mut qp, None).clone();
        prop_assert_eq!(solution.status, LexicographicStatus::Solved, "{:?}", solution);
        let x = &solution.point;
        // The hard rows hold to the QP backends' feasibility: rounding for the dense solver,
        // about 1e-8 for the interior-point backend a degenerate level falls back to.
        prop_assert!(x.iter().all(|v| v.abs() <= bound + 1e-7), "{:?}", x);
        let at = objectives(levels, &terms, x);
        for (l, outcome) in solution.levels.iter().enumerate() {
            prop_assert!((outcome.violation - at[l]).abs() <= 1e-9 * (1.0 + at[l]));
        }
        let steps = if n == 1 { 4000 } else { 200 };
        let mut grid = vec![0.0; n];
        let total = (steps + 1usize).pow(n as u32);
        for index in 0..total {
            let mut rest = index;
            for c in 0..n {
                grid[c] = -bound + 2.0 * bound * (rest % (steps + 1)) as f64 / steps as f64;
                rest /= steps + 1;
            }
            let jg = objectives(levels, &terms, &grid);
            for k in 0..levels {
                // Level 1: the μ-regularisation and the QP's feasibility tolerance only. Below
                // it, a grid point as good on the higher levels is within about √(1e-9) of
                // their optimal set (a squared level grows quadratically off it), which moves
                // a lower level's J by far less than 1e-3; an ordering error moves it by O(1).
                let slack = if k == 0 { 1e-6 } else { 1e-3 } * (1.0 + jg[k]);
                prop_assert!(
                    at[k] <= jg[k] + slack,
                    "level {} J = {} but the grid point {:?} gives {} with higher levels {:?} ≤ {:?}",
                    k + 1, at[k], grid, jg[k], &jg[..k], &at[..k]
                );
                // Only points at least as good on level k can constrain the levels below.
                if jg[k] > at[k] + 1e-9 * (1.0 + at[k]) {
                    break;
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        rng_seed: RngSeed::Fixed(0x1e5_0002),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Over one decision with squared goals only, the exact path (the edges of each level's
    /// piecewise linear derivative) and the QPs with one slack per term give every level the
    /// same `J` and the same point; critical terms and hard bounds narrow the interval alike.
    #[test]
    fn one_decision_levels_are_minimised_exactly_as_their_qps(
        seed in 0u64..1_000_000,
        levels in 1usize..5,
        bound in 0.2f64..3.0,
        critical in proptest::bool::ANY,
    ) {
        let mut terms = random_problem(seed, 1, levels);
        for term in &mut terms {
            if term.4 == ResidualOrder::Linear {
                // An upper bound of the same edge, squared.
                term.4 = ResidualOrder::Squared;
            }
        }
        let mut problem = build(1, levels, &terms, bound);
        if critical {
            // A critical band the bounds may or may not meet.
            problem.push_term(0, 0.3, ResidualBand { sample: 0, low: -0.5, high: 0.5 }, 1.0,
                ResidualOrder::Squared, true)[0] = 1.0;
        }
        let tolerance = PriorityTolerance { relative: 1e-6, absolute: 1e-6 };
        let mut exact = LexicographicSolver::new(tolerance);
        let mut by_qp = LexicographicSolver::new(tolerance).with_level_solver(LevelSolver::Qp);
        let (mut qp_a, mut qp_b) = (qp(), qp());
        let a = exact.solve(&problem, &mut qp_a, None).clone();
        let b = by_qp.solve(&problem, &mut qp_b, None).clone();
        prop_assert_eq!(a.status, b.status, "{:?} {:?}", a, b);
        prop_assert_eq!(b.exact_levels, 0);
        prop_assert_eq!(a.qps + a.exact_levels, b.qps, "{:?} {:?}", a, b);
        if a.status != LexicographicStatus::Solved {
            return Ok(());
        }
        for (l, (x, y)) in a.levels.iter().zip(&b.levels).enumerate() {
            prop_assert!(
                (x.violation - y.violation).abs() <= 1e-7 * (1.0 + y.violation),
                "level {}: exact {:?}, QP {:?}", l + 1, a, b
            );
            prop_assert_eq!(x.met, y.met, "level {}: {:?} {:?}", l + 1, a, b);
        }
        prop_assert!((a.point[0] - b.point[0]).abs() <= 1e-5, "{:?} {:?}", a.point, b.point);
        prop_assert!(a.point[0].abs() <= bound * (1.0 + 1e-12), "{:?}", a.point);
    }
}

/// A term that is not a number leaves the exact path to the QP: both paths end alike, and
/// neither panics.
#[test]
fn a_non_finite_term_goes_to_the_qp_as_on_the_qp_path() {
    for bad in [f64::NAN, f64::INFINITY] {
        let mut problem = LexicographicProblem::new(1, 2);
        problem.push_hard_row(-1.0, 1.0)[0] = 1.0;
        let band = ResidualBand {
            sample: 0,
            low: 0.5,
            high: f64::INFINITY,
        };
        problem.push_term(0, 0.0, band, 1.0, ResidualOrder::Squared, false)[0] = 1.0;
        let band = ResidualBand {
            sample: 0,
            low: 0.0,
            high: 0.0,
        };
        problem.push_term(1, bad, band, 1.0, ResidualOrder::Squared, false)[0] = 1.0;
        let tolerance = PriorityTolerance::default();
        let a = LexicographicSolver::new(tolerance)
            .solve(&problem, &mut qp(), None)
            .clone();
        let b = LexicographicSolver::new(tolerance)
            .with_level_solver(LevelSolver::Qp)
            .solve(&problem, &mut qp(), None)
            .clone();
        assert_eq!(a.status, b.status, "{bad}: {a:?} {b:?}");
        assert_eq!(
            a.exact_levels, 1,
            "{bad}: level 1 is finite, level 2 is the QP's"
        );
        assert!((a.point[0] - b.point[0]).abs() < 1e-9, "{bad}: {a:?} {b:?}");
    }
}

/// The exact path is taken where it applies: the stair-like plan of Fig. 6 (one decision,
/// squared goals) minimises its levels without a QP, and its closed loop is the QPs' to
/// rounding; `level_solver = "qp"` keeps the QPs.
#[test]
fn fig06_by_the_exact_one_decision_path_is_the_qps_closed_loop() {
    let run = |controller: &str| run_text(&fig06_with(controller));
    for kind in ["epsac", "nmpc"] {
        let exact = run(&format!("kind = \"{kind}\""));
        let qps = run(&format!("kind = \"{kind}\"\nlevel_solver = \"qp\""));
        assert_eq!(exact.len(), qps.len());
        let mut worst = 0.0f64;
        for (a, b) in exact.steps.iter().zip(&qps.steps) {
            assert_eq!(a.status, b.status, "{kind} at {} s", a.time);
            for (x, y) in a.outputs.iter().zip(&b.outputs) {
                worst = worst.max((x - y).abs());
            }
        }
        // Measured: 7e-15 (EPSAC) and 1.4e-14 (NMPC), the rounding of the two minimisers.
        assert!(worst < 1e-9, "{kind}: outputs differ by {worst:e} %");
        let qp_iterations = |t: &Trajectory| {
            t.diagnostic("qp_iterations")
                .expect("qp_iterations")
                .iter()
                .sum::<f64>()
        };
        assert_eq!(
            qp_iterations(&exact).to_bits(),
            0.0f64.to_bits(),
            "{kind}: a level fell back to its QP"
        );
        assert!(qp_iterations(&qps) > 0.0, "{kind}");
        for t in [&exact, &qps] {
            let met = t.diagnostic("level.2.met").expect("level 2");
            assert_eq!(met.last().copied(), Some(1.0), "{kind}");
        }
    }
}

/// Two goals the plan cannot meet together: x ≥ 0.5 first, x ≤ 0 second. The higher level is
/// met, the lower gives way by exactly the conflict, and swapping the order swaps the answer.
#[test]
fn in_a_conflict_the_lower_level_gives_way() {
    let mut qp = qp();
    let solve = |first: (f64, f64), second: (f64, f64), qp: &mut QpSolver| {
        let mut p = LexicographicProblem::new(1, 2);
        p.push_hard_row(-1.0, 1.0)[0] = 1.0;
        for (level, (low, high)) in [first, second].into_iter().enumerate() {
            p.push_term(
                level,
                0.0,
                ResidualBand {
                    sample: 0,
                    low,
                    high,
                },
                1.0,
                ResidualOrder::Squared,
                false,
            )[0] = 1.0;
        }
        let mut s = LexicographicSolver::new(PriorityTolerance::default());
        s.solve(&p, qp, None).clone()
    };
    let a = solve((0.5, f64::INFINITY), (f64::NEG_INFINITY, 0.0), &mut qp);
    assert_eq!(a.status, LexicographicStatus::Solved);
    assert!((a.point[0] - 0.5).abs() < 1e-5, "{:?}", a.point);
    assert!(a.levels[0].met && !a.levels[1].met);
    assert!((a.levels[1].violation - 0.25).abs() < 1e-5);
    let b = solve((f64::NEG_INFINITY, 0.0), (0.5, f64::INFINITY), &mut qp);
    assert!(b.point[0].abs() < 1e-5, "{:?}", b.point);
    assert!(b.levels[0].met && !b.levels[1].met);
}

/// A critical goal is a hard constraint: it holds even against a higher level, and when the
/// hard rows cannot meet it the solve says infeasible instead of relaxing it.
#[test]
fn a_critical_goal_is_hard_and_its_infeasibility_a_status() {
    let mut qp = qp();
    let mut p = LexicographicProblem::new(1, 2);
    p.push_hard_row(-1.0, 1.0)[0] = 1.0;
    p.push_term(
        0,
        0.0,
        ResidualBand {
            sample: 0,
            low: 0.8,
            high: f64::INFINITY,
        },
        1.0,
        ResidualOrder::Squared,
        false,
    )[0] = 1.0;
    p.push_term(
        1,
        0.0,
        ResidualBand {
            sample: 0,
            low: f64::NEG_INFINITY,
            high: 0.3,
        },
        1.0,
        ResidualOrder::Squared,
        true,
    )[0] = 1.0;
    let mut s = LexicographicSolver::new(PriorityTolerance::default());
    let solution = s.solve(&p, &mut qp, None).clone();
    assert_eq!(solution.status, LexicographicStatus::Solved);
    assert!(solution.point[0] <= 0.3 + 1e-9, "{:?}", solution.point);
    assert!((solution.levels[0].violation - 0.25).abs() < 1e-6);
    // Now out of reach of the hard rows: x ≥ 2 with |x| ≤ 1.
    let mut p = LexicographicProblem::new(1, 1);
    p.push_hard_row(-1.0, 1.0)[0] = 1.0;
    p.push_term(
        0,
        0.0,
        ResidualBand {
            sample: 0,
            low: 2.0,
            high: f64::INFINITY,
        },
        1.0,
        ResidualOrder::Squared,
        true,
    )[0] = 1.0;
    let solution = s.solve(&p, &mut qp, None).clone();
    assert_eq!(solution.status, LexicographicStatus::Infeasible);
}

#[test]
fn a_negative_or_zero_tolerance_is_refused_naming_the_field() {
    let bad = PriorityTolerance {
        relative: -1.0,
        absolute: 0.0,
    };
    let problems = bad.problems("priority_tolerance");
    let text: Vec<String> = problems.iter().map(ToString::to_string).collect();
    assert_eq!(problems.len(), 2, "{text:?}");
    assert!(text[0].contains("priority_tolerance.relative"), "{text:?}");
    assert!(text[1].contains("priority_tolerance.absolute"), "{text:?}");
}

const FIG06: &str = include_str!("../../../scenarios/two_tank/fig06.toml");

/// Fig. 6 with its `[controller]` replaced by `controller` and the GA's estimator.
/// The closed loop of the scenario `text`, run to its end.
fn run_text(text: &str) -> Trajectory {
    let scenario =
        strata::scenario::Scenario::from_toml_str(text, "case.toml").expect("the scenario parses");
    let mut built = scenario.build().expect("it builds");
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.trajectory
}

fn fig06_with(controller: &str) -> String {
    let head = FIG06.split("[controller]").next().expect("a [controller]");
    format!("{head}[controller]\n{controller}\n\n[estimator]\nkind = \"one_step_compensation\"\n")
}

/// Lexicographic EPSAC on the chapter's Fig. 6 problem (stair-like plan, p = 20): every step
/// solved, the steady state of the GA (52.0 / 29.9 %, the chapter's y1 = 51.99 % once g3 is
/// approached), and the account: levels 1 and 2 met at the end, level 3 (an exact setpoint)
/// not.
#[test]
fn epsac_solves_the_fig06_levels_exactly() {
    let text = fig06_with("kind = \"epsac\"");
    let scenario = strata::scenario::Scenario::from_toml_str(&text, "fig06_epsac.toml")
        .expect("the scenario parses");
    let mut built = scenario.build().expect("it builds");
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    let t = &outcome.trajectory;
    let y1 = t.output_mean("y1", 100.0, 150.0).expect("y1");
    let y2 = t.output_mean("y2", 100.0, 150.0).expect("y2");
    assert!(
        (y1 - 52.0).abs() < 0.1 && (y2 - 29.95).abs() < 0.1,
        "{y1} {y2}"
    );
    let last = |name: &str| *t.diagnostic(name).expect(name).last().expect("a sample");
    assert_eq!(last("level.1.met").to_bits(), 1.0f64.to_bits());
    assert_eq!(last("level.2.met").to_bits(), 1.0f64.to_bits());
    assert_eq!(last("level.3.met").to_bits(), 0.0f64.to_bits());
    assert!(last("level.3.violation") > 0.0);
    assert!(t.diagnostic("level.4.met").is_none());
}

/// Lexicographic NMPC (hierarchical Gauss–Newton steps with the lexicographic line search) on
/// the same Fig. 6 problem: every step solved, the same steady state and account as EPSAC, and
/// the two exact controllers' outputs agree along the run.
#[test]
fn nmpc_solves_the_fig06_levels_exactly_as_epsac_does() {
    let run = |controller: &str| run_text(&fig06_with(controller));
    let nmpc = run("kind = \"nmpc\"");
    let epsac = run("kind = \"epsac\"");
    let unsolved: Vec<_> = nmpc
        .steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .map(|s| (s.time, s.status))
        .collect();
    assert!(unsolved.is_empty(), "{unsolved:?}");
    for name in ["y1", "y2"] {
        let a = nmpc.output_mean(name, 100.0, 150.0).expect(name);
        let b = epsac.output_mean(name, 100.0, 150.0).expect(name);
        assert!((a - b).abs() < 0.01, "{name}: nmpc {a} epsac {b}");
    }
    let last = |name: &str| *nmpc.diagnostic(name).expect(name).last().expect("a sample");
    assert_eq!(last("level.1.met").to_bits(), 1.0f64.to_bits());
    assert_eq!(last("level.2.met").to_bits(), 1.0f64.to_bits());
    assert_eq!(last("level.3.met").to_bits(), 0.0f64.to_bits());
}

/// The CSTR's three levels (θ in its safe band, c_B in a band, c_B on its setpoint) over two
/// inputs, by NMPC on a control horizon of 3: every step solved, θ kept in its band, c_B
/// brought into its band and onto the setpoint.
#[test]
fn nmpc_solves_the_cstr_two_input_levels() {
    let text = CSTR_PRIORITISED
        .split("[controller]")
        .next()
        .expect("a [controller]")
        .replace(
            "stair_constant = 0.85            # beta for both inputs",
            "control_horizon = 3",
        )
        + "[controller]\nkind = \"nmpc\"\n";
    let scenario = strata::scenario::Scenario::from_toml_str(&text, "cstr_levels.toml")
        .expect("the scenario parses");
    let mut built = scenario.build().expect("it builds");
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    let t = &outcome.trajectory;
    let unsolved: Vec<_> = t
        .steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .map(|s| (s.time, s.status))
        .collect();
    assert!(unsolved.is_empty(), "{unsolved:?}");
    let c_b = t.output_mean("c_B", 1200.0, 1800.0).expect("c_B");
    assert!((c_b - 1.0).abs() < 0.01, "c_B {c_b}");
    let last = |name: &str| *t.diagnostic(name).expect(name).last().expect("a sample");
    assert_eq!(last("level.1.met").to_bits(), 1.0f64.to_bits());
    assert_eq!(last("level.2.met").to_bits(), 1.0f64.to_bits());
}

/// NMPC solves levels with its SQP and Gauss–Newton steps only: PANOC and BFGS are refused
/// naming the field and what is accepted.
#[test]
fn nmpc_with_levels_refuses_panoc_and_bfgs_naming_the_field() {
    for (setting, field) in [
        ("nlp_solver = \"panoc\"", "nlp_solver"),
        ("nlp_solver = \"rti\"", "nlp_solver"),
        ("hessian = \"bfgs\"", "hessian"),
    ] {
        let text = fig06_with(&format!("kind = \"nmpc\"\n{setting}"));
        let error = strata::scenario::Scenario::from_toml_str(&text, "f.toml")
            .and_then(|s| s.build().map(|_| ()))
            .expect_err(field)
            .to_string();
        assert!(error.contains(field), "{field}: {error}");
        assert!(error.contains("with priority levels"), "{field}: {error}");
    }
}

/// The run's account of the levels (`summary.json`'s `levels`) on Fig. 9's conflict, by NMPC:
/// level 1 (y1 in [60, 80] %) met at every sample, level 3 (y2 = 30 %, out of reach) never,
/// and level 3 gave way exactly where the two levels above it were met; the counts agree with
/// the per-sample columns.
#[test]
fn the_summary_accounts_for_each_level_and_where_it_gave_way() {
    let text = FIG09
        .split("[controller]")
        .next()
        .expect("a [controller]")
        .to_string()
        + "[controller]\nkind = \"nmpc\"\n\n[estimator]\nkind = \"one_step_compensation\"\n";
    let scenario = strata::scenario::Scenario::from_toml_str(&text, "fig09.toml").expect("parses");
    let mut built = scenario.build().expect("it builds");
    let bounds = built.problem.as_ref().expect("a problem").bounds.clone();
    let outcome = built.run(&mut |_, _| {});
    let t = &outcome.trajectory;
    let summary = strata::sim::Summary::of(t, &bounds);
    assert_eq!(summary.levels.len(), 3);
    let met = |l: usize| t.diagnostic(&format!("level.{l}.met")).expect("met");
    let (m1, m2, m3) = (met(1), met(2), met(3));
    let is_met = |x: f64| x.to_bits() == 1.0f64.to_bits();
    let count = |v: &[f64]| v.iter().filter(|x| is_met(**x)).count();
    let [a1, a2, a3] = [&summary.levels[0], &summary.levels[1], &summary.levels[2]];
    assert_eq!((a1.samples, a1.met, a1.gave_way), (150, 150, 0));
    assert_eq!(a2.met, count(&m2));
    assert!(a2.met > 100 && a2.met < 150, "{a2:?}");
    assert_eq!(a3.met, 0);
    let both_above = (0..150).filter(|&k| is_met(m1[k]) && is_met(m2[k])).count();
    assert_eq!(a3.gave_way, both_above);
    assert_eq!(count(&m3), 0);
    let v3 = t.diagnostic("level.3.violation").expect("violation");
    let worst = v3.iter().copied().fold(f64::MIN, f64::max);
    assert_eq!(a3.worst_violation.to_bits(), worst.to_bits());
    let at = v3
        .iter()
        .position(|v| v.to_bits() == worst.to_bits())
        .expect("worst");
    assert_eq!(a3.worst_time.to_bits(), t.steps[at].time.to_bits());
}

const FIG09: &str = include_str!("../../../scenarios/two_tank/fig09.toml");

const CSTR_PRIORITISED: &str =
    include_str!("../../../scenarios/cstr/lmga_two_inputs_prioritised.toml");

/// Bad input names the field and what is accepted.
#[test]
fn bad_priority_settings_are_refused_naming_the_field() {
    let cases = [
        (
            fig06_with("kind = \"epsac\"\npriority_tolerance = { relative = -1.0 }"),
            "controller.priority_tolerance.relative",
        ),
        (
            fig06_with("kind = \"epsac\"\npriority_tolerance = { absolut = 1.0 }"),
            "absolut",
        ),
        (
            fig06_with("kind = \"nmpc\"\npriority_tolerance = { absolute = -1.0 }"),
            "controller.priority_tolerance.absolute",
        ),
        (
            FIG06.replace(
                "range = [40.0, 60.0] }",
                "range = [40.0, 60.0], order = 3 }",
            ),
            "problem.levels[0].goals[0].order",
        ),
        (
            fig06_with("kind = \"nmpc\"\nlevel_solver = \"simplex\""),
            "level_solver",
        ),
        (
            fig06_with("kind = \"epsac\"")
                .replace("smoothing = 0.95 }", "smoothing = 0.95, critical = true }"),
            "problem.levels[2].goals[0].critical",
        ),
        (
            FIG06.replace(
                "range = [40.0, 60.0] }",
                "range = [40.0, 60.0], critical = true }",
            ),
            "problem.levels[0].goals[0].critical",
        ),
    ];
    for (text, field) in cases {
        let error = strata::scenario::Scenario::from_toml_str(&text, "f.toml")
            .and_then(|s| s.build().map(|_| ()))
            .expect_err(field)
            .to_string();
        assert!(error.contains(field), "{field}: {error}");
    }
}

/// `text` with its `[controller]` table (and its sub-tables) replaced by `kind = KIND`; the
/// tables after it (an estimator, events) are kept.
fn with_exact_controller(text: &str, kind: &str) -> String {
    let Some((head, tail)) = text.split_once("[controller]") else {
        return text.to_string();
    };
    let mut rest = String::new();
    let mut keep = false;
    for line in tail.lines() {
        let table = line.trim_start();
        if table.starts_with('[') {
            keep = !(table.starts_with("[controller") || table.starts_with("[[controller"));
        }
        if keep {
            rest.push_str(line);
            rest.push('\n');
        }
    }
    format!("{head}[controller]\nkind = \"{kind}\"\n\n{rest}")
}

/// Every shipped scenario with priority levels runs with `kind = "epsac"` and `kind = "nmpc"`
/// in place of its GA, every step solved.
#[test]
fn every_shipped_scenario_with_levels_runs_with_epsac_and_nmpc() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files = Vec::new();
    let mut folders = vec![root];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).expect("the scenarios folder") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "toml") {
                files.push(path);
            }
        }
    }
    files.sort();
    let mut ran = 0;
    for file in files {
        let text = std::fs::read_to_string(&file).expect("readable");
        if !text.contains("[[problem.levels]]") {
            continue;
        }
        for kind in ["epsac", "nmpc"] {
            let name = format!("{} ({kind})", file.display());
            let exact = with_exact_controller(&text, kind);
            let scenario = strata::scenario::Scenario::from_toml_str(&exact, &name)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let mut built = scenario.build().unwrap_or_else(|e| panic!("{name}: {e}"));
            let outcome = built.run(&mut |_, _| {});
            assert!(outcome.error.is_none(), "{name}: {:?}", outcome.error);
            let unsolved = outcome
                .trajectory
                .steps
                .iter()
                .filter(|s| s.status != ControlStatus::Solved)
                .count();
            assert_eq!(unsolved, 0, "{name}");
            ran += 1;
        }
    }
    assert!(
        ran >= 2 * 18,
        "only {ran} runs: the scenarios folder moved?"
    );
}

/// The ℓ1 form of a goal (`order = 1`): the GA and the exact solvers score `Σ |r|`. On Fig. 6
/// with g3 (y2 = 30 %) in the ℓ1 form, EPSAC and NMPC solve every step and reach the same
/// steady state as each other and as the GA (which scores the same `Σ |r|`: the property test
/// above), and an extremum goal with `order = 2` is refused naming the field.
#[test]
fn the_l1_form_of_a_goal_is_solved_exactly() {
    let l1 = |text: &str| text.replace("smoothing = 0.95 }", "smoothing = 0.95, order = 1 }");
    assert_ne!(l1(FIG06), FIG06, "g3 is in the file");
    let run = |controller: &str| run_text(&l1(&fig06_with(controller)));
    let (epsac, nmpc) = (run("kind = \"epsac\""), run("kind = \"nmpc\""));
    for t in [&epsac, &nmpc] {
        assert!(t.steps.iter().all(|s| s.status == ControlStatus::Solved));
    }
    let (a, b) = (
        epsac.output_mean("y2", 100.0, 150.0).expect("y2"),
        nmpc.output_mean("y2", 100.0, 150.0).expect("y2"),
    );
    assert!((a - b).abs() < 0.01, "epsac {a}, nmpc {b}");
    let ga = run(
        "kind = \"lmga\"\npopulation = 10\ngenerations = 20\ncrossover = 0.9\nmutation_variance = 5.0\nseed = 1",
    );
    let y2 = ga.output_mean("y2", 100.0, 150.0).expect("y2");
    assert!((y2 - a).abs() < 0.1, "GA {y2}, exact {a}");
    let extremum = FIG06.replace(
        "range = [40.0, 60.0] }",
        "extremum = \"minimize\", threshold = 50.0, order = 2 }",
    );
    let error = strata::scenario::Scenario::from_toml_str(&extremum, "f.toml")
        .and_then(|s| s.build().map(|_| ()))
        .expect_err("refused")
        .to_string();
    assert!(
        error.contains("problem.levels[0].goals[0].order"),
        "{error}"
    );
}
