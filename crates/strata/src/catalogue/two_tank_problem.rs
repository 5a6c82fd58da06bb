//! The chapter's two-tank control problem (SPEC A.7) as data, shared by the experiments,
//! tests and benchmarks.

use crate::problem::{Bounds, Goal, GoalSignal, Interval, Priorities};

/// `u ∈ [20, 80] %`, `Δu ∈ [−5, 5] %` per sample, `y1, y2 ∈ [0, 100] %`.
pub fn two_tank_bounds() -> Bounds {
    Bounds {
        input: vec![Interval {
            low: 20.0,
            high: 80.0,
        }],
        input_rate: vec![Interval {
            low: -5.0,
            high: 5.0,
        }],
        output: vec![
            Interval {
                low: 0.0,
                high: 100.0,
            };
            2
        ],
    }
}

/// The chapter's goals `[g1, g2, g3, g4]`: `g1: y1 ∈ [40, 60] %`, `g2: y2 ∈ [20, 40] %`,
/// `g3: y2 = 30 %`, `g4: y1 = 50 %` (setpoints with reference smoothing α = 0.95).
pub fn two_tank_goals() -> [Goal; 4] {
    [
        Goal::range("g1", GoalSignal::Output(0), 40.0, 60.0),
        Goal::range("g2", GoalSignal::Output(1), 20.0, 40.0),
        Goal::setpoint("g3", GoalSignal::Output(1), 30.0, 0.95),
        Goal::setpoint("g4", GoalSignal::Output(0), 50.0, 0.95),
    ]
}

/// Priority order \[A\] of the chapter: `g1 ≻ g2 ≻ g3`.
pub fn two_tank_order_a() -> Priorities {
    let [g1, g2, g3, _] = two_tank_goals();
    Priorities::lexicographic(vec![g1, g2, g3])
}

/// Priority order \[B\] of the chapter: `g2 ≻ g1 ≻ g3`.
pub fn two_tank_order_b() -> Priorities {
    let [g1, g2, g3, _] = two_tank_goals();
    Priorities::lexicographic(vec![g2, g1, g3])
}
