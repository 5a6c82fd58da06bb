//! Box bounds on inputs `u`, input moves `Δu` and outputs `y`, part of the problem description
//! and shared by every controller and by the simulator's violation counts. They sit on the
//! floor below the parametrisations, which clip the planned moves to them, and the problem
//! re-exports them (`strata::problem::{Bounds, Interval}`).

use crate::error::ModelError;
use crate::model::ModelInfo;

/// A closed interval `[low, high]`; either end may be infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

impl Interval {
    /// `(−∞, ∞)`.
    pub const UNBOUNDED: Interval = Interval {
        low: f64::NEG_INFINITY,
        high: f64::INFINITY,
    };

    /// `[low, high]`, checked: no NaN and `low ≤ high`.
    pub fn new(low: f64, high: f64) -> Result<Self, String> {
        if low.is_nan() || high.is_nan() {
            return Err(format!(
                "[{low}, {high}] contains NaN; accepted: numbers, ±inf"
            ));
        }
        if low > high {
            return Err(format!(
                "lower bound {low} is above upper bound {high}; accepted: low ≤ high"
            ));
        }
        if low == f64::INFINITY || high == f64::NEG_INFINITY {
            return Err(format!(
                "[{low}, {high}] holds no finite value; accepted: low < inf and high > -inf"
            ));
        }
        Ok(Self { low, high })
    }

    /// Whether `value` lies inside, allowing `tolerance` outside either end.
    pub fn contains(&self, value: f64, tolerance: f64) -> bool {
        value >= self.low - tolerance && value <= self.high + tolerance
    }

    /// The nearest point of the interval.
    pub fn clamp(&self, value: f64) -> f64 {
        value.max(self.low).min(self.high)
    }

    /// Whether both ends are infinite.
    pub fn is_unbounded(&self) -> bool {
        self.low == f64::NEG_INFINITY && self.high == f64::INFINITY
    }

    /// The intersection of two intervals, `None` when empty.
    pub fn intersect(&self, other: &Interval) -> Option<Interval> {
        let low = self.low.max(other.low);
        let high = self.high.min(other.high);
        (low <= high).then_some(Interval { low, high })
    }
}

/// Bounds of a control problem, one interval per signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// `u_min ≤ u ≤ u_max`, per input.
    pub input: Vec<Interval>,
    /// `Δu_min ≤ Δu(k) = u(k) − u(k−1) ≤ Δu_max`, per input, in input units per sample.
    pub input_rate: Vec<Interval>,
    /// `y_min ≤ y ≤ y_max`, per output.
    pub output: Vec<Interval>,
}

impl Bounds {
    /// No bounds at all for a model of these dimensions.
    pub fn unbounded(info: &ModelInfo) -> Self {
        Self {
            input: vec![Interval::UNBOUNDED; info.input_dim()],
            input_rate: vec![Interval::UNBOUNDED; info.input_dim()],
            output: vec![Interval::UNBOUNDED; info.output_dim()],
        }
    }

    /// Checks dimensions against the model and that every interval is valid and the rate
    /// intervals contain 0 (holding the input must always be allowed).
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ModelError> {
        let dims = [
            ("bounds.input", self.input.len(), info.input_dim()),
            ("bounds.input_rate", self.input_rate.len(), info.input_dim()),
            ("bounds.output", self.output.len(), info.output_dim()),
        ];
        for (what, found, expected) in dims {
            if found != expected {
                return Err(ModelError::DimensionMismatch {
                    what: what.into(),
                    expected,
                    found,
                });
            }
        }
        for (i, r) in self.input_rate.iter().enumerate() {
            if !r.contains(0.0, 0.0) {
                return Err(ModelError::InvalidSetting {
                    field: format!("bounds.input_rate.{}", info.inputs[i].name),
                    value: format!("[{}, {}]", r.low, r.high),
                    accepted: "an interval with low ≤ 0 ≤ high (holding the input must be allowed)"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// Projects a candidate input onto the feasible set given `u(k−1)`: each component
    /// clipped to [`feasible_input`](Self::feasible_input), so that the result respects the
    /// `u` and `Δu` bounds whenever they can both be met. The one policy for every safe or
    /// fallback input.
    pub fn project(&self, previous: &[f64], candidate: &[f64], out: &mut [f64]) {
        for (l, (o, c)) in out.iter_mut().zip(candidate).enumerate() {
            *o = self.feasible_input(l, previous[l]).clamp(*c);
        }
    }

    /// The safe input: `u(k−1)` projected with [`project`](Self::project) (held where the
    /// bounds allow, else the nearest feasible input).
    pub fn safe_input(&self, previous: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; previous.len()];
        self.project(previous, previous, &mut out);
        out
    }

    /// The feasible interval of `u(k)` given `u(k−1)`: input bounds intersected with
    /// `u(k−1) + [Δu_min, Δu_max]`. Falls back to the input bounds when the intersection is
    /// empty (the previous input lies far outside them).
    pub fn feasible_input(&self, index: usize, previous: f64) -> Interval {
        let rate = self.input_rate[index];
        let reach = Interval {
            low: previous + rate.low,
            high: previous + rate.high,
        };
        self.input[index]
            .intersect(&reach)
            .unwrap_or(self.input[index])
    }
}
