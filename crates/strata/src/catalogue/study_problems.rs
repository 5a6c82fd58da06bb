//! The EPSAC study's problem data (SPEC B.5, B.6), shared by the experiments, tests and
//! benchmarks: the CSTR operating point and the bounds of both plants.

use crate::problem::{Bounds, Interval};

/// CSTR steady state `(c_A, c_B, ϑ, ϑ_K)` at the operating point, as solved by Newton's method
/// from the rounded published values (SPEC B.6).
pub const CSTR_OPERATING_STATE: [f64; 4] = super::model_checks::CSTR_STEADY_STATES[0].1;

/// CSTR inputs `(V̇/V_R, Q̇_K)` at the operating point.
pub const CSTR_OPERATING_INPUT: [f64; 2] = super::model_checks::CSTR_STEADY_STATES[0].0;

/// CSTR: `3 ≤ V̇/V_R ≤ 35 1/h`, `−9000 ≤ Q̇_K ≤ 0 kJ/h`; no rate or output bounds.
pub fn cstr_bounds() -> Bounds {
    Bounds {
        input: vec![
            Interval {
                low: 3.0,
                high: 35.0,
            },
            Interval {
                low: -9000.0,
                high: 0.0,
            },
        ],
        input_rate: vec![Interval::UNBOUNDED; 2],
        output: vec![Interval::UNBOUNDED; 4],
    }
}

/// Robot: `|T1| ≤ 20 N m`, `|T2| ≤ 10 N m`, `φ ∈ [0°, 270°]`, `r ∈ [0.27, 1] m`.
pub fn robot_bounds() -> Bounds {
    Bounds {
        input: vec![
            Interval {
                low: -20.0,
                high: 20.0,
            },
            Interval {
                low: -10.0,
                high: 10.0,
            },
        ],
        input_rate: vec![Interval::UNBOUNDED; 2],
        output: vec![
            Interval {
                low: 0.0,
                high: 270f64.to_radians(),
            },
            Interval {
                low: 0.27,
                high: 1.0,
            },
        ],
    }
}
