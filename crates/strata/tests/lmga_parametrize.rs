//! Properties of the parametrisations: β = 1 is a constant-increment plan; clipping never
//! yields an infeasible planned input.

use proptest::prelude::*;
use strata::parametrize::{ControlHorizon, Parametrization, StairLike};
use strata::problem::{Bounds, Interval};

fn bounds(low: f64, width: f64, rate: f64) -> Bounds {
    Bounds {
        input: vec![Interval {
            low,
            high: low + width,
        }],
        input_rate: vec![Interval {
            low: -rate,
            high: rate,
        }],
        output: vec![],
    }
}

/// Round-off allowed when comparing sums of a few increments (inputs of order 100).
const TOLERANCE: f64 = 1e-9;

proptest! {
    #[test]
    fn beta_one_gives_constant_increments(
        previous in -50.0..50.0f64,
        first in -5.0..5.0f64,
        horizon in 1usize..30,
    ) {
        let stair = Parametrization::StairLike(StairLike { stair_constant: vec![1.0] });
        let unbounded = Bounds {
            input: vec![Interval::UNBOUNDED],
            input_rate: vec![Interval::UNBOUNDED],
            output: vec![],
        };
        let mut plan = vec![0.0; horizon];
        stair.plan(1, &[first], &[previous], &unbounded, horizon, &mut plan);
        let mut before = previous;
        for u in &plan {
            prop_assert!((u - before - first).abs() < TOLERANCE, "{plan:?}");
            before = *u;
        }
    }

    #[test]
    fn clipped_stair_plans_are_feasible(
        low in -10.0..10.0f64,
        width in 1.0..100.0f64,
        rate in 0.1..10.0f64,
        at in 0.0..=1.0f64,
        first in -20.0..20.0f64,
        beta in 0.05..3.0f64,
        horizon in 1usize..40,
    ) {
        let b = bounds(low, width, rate);
        let previous = low + at * width;
        let stair = Parametrization::StairLike(StairLike { stair_constant: vec![beta] });
        let mut plan = vec![0.0; horizon];
        stair.plan(1, &[first], &[previous], &b, horizon, &mut plan);
        let mut before = previous;
        for u in &plan {
            prop_assert!(b.input[0].contains(*u, 0.0), "input {u} outside {:?}", b.input[0]);
            prop_assert!(b.input_rate[0].contains(u - before, TOLERANCE), "move {} outside ±{rate}", u - before);
            // Stair-like moves never change sign.
            prop_assert!((u - before) * first >= -TOLERANCE);
            before = *u;
        }
    }

    #[test]
    fn clipped_control_horizon_plans_are_feasible(
        moves in proptest::collection::vec(-20.0..20.0f64, 1..5),
        at in 0.0..=1.0f64,
        horizon in 1usize..20,
        block in 1usize..4,
    ) {
        let b = bounds(20.0, 60.0, 5.0);
        let previous = 20.0 + at * 60.0;
        let ch = Parametrization::ControlHorizon(ControlHorizon { block });
        let mut plan = vec![0.0; horizon];
        ch.plan(moves.len(), &moves, &[previous], &b, horizon, &mut plan);
        let mut before = previous;
        for (j, u) in plan.iter().enumerate() {
            prop_assert!(b.input[0].contains(*u, 0.0));
            prop_assert!(b.input_rate[0].contains(u - before, TOLERANCE));
            if j % block != 0 || j / block >= moves.len() {
                prop_assert!((u - before).abs() < TOLERANCE, "held inside a block and after Nu");
            }
            before = *u;
        }
    }
}
