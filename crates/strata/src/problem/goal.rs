//! Goals of a prioritised control problem (the lexicographic chapter's `g_i`): range goals,
//! setpoint goals with an exponential reference trajectory, and extremum goals. Each goal gives
//! an objective `J ≥ 0` over the prediction horizon and a fitness `F = 1/(1 + J)`, eq. (11);
//! `F = 1` means the goal is completely met.
//!
//! Goals are independent of the optimiser: they read a predicted horizon
//! ([`HorizonView`]) and nothing else.

use super::{Interval, ResidualOrder};

/// The signal a goal is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalSignal {
    /// Predicted output `ŷ_i(k+j|k)`, `j = 1..p`, by index.
    Output(usize),
    /// Planned input `u_i(k+j)`, `j = 0..p−1`, by index.
    Input(usize),
}

/// Where a setpoint goal takes its setpoint from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Setpoint {
    /// A fixed value `set_i`.
    Fixed(f64),
    /// The current reference of the output in the closed loop (changed by reference events);
    /// while it is NaN the goal counts as met.
    FollowReference,
}

/// Whether an extremum goal minimises or maximises its signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtremumSense {
    /// Make the signal small.
    Minimize,
    /// Make the signal large.
    Maximize,
}

/// What a goal asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalKind {
    /// `g_i: y_i ∈ [low_i, high_i]`, eq. (6):
    /// `J = Σ_j [pos(ŷ − high) + neg(ŷ − low)]²`.
    Range(Interval),
    /// `g_i: y_i = set_i` along the reference trajectory of eq. (7),
    /// `w(k) = y(k)`, `w(k+j) = α·w(k+j−1) + (1 − α)·set`, with `J = Σ_j (ŷ − w)²`, eq. (8);
    /// with a tolerance `τ > 0`, `J = Σ_j pos(|ŷ(k+j) − w(k+j)| − (1 − α^j)·τ)²`: a prediction
    /// that stays within ±τ of the setpoint meets the goal (J = 0; the band around `w` grows
    /// as `w` approaches the setpoint), so that lower levels are considered once it is
    /// reached.
    Setpoint {
        /// The setpoint `set_i`.
        setpoint: Setpoint,
        /// Smoothing `α_i ∈ [0, 1)` of the reference trajectory (0: a step to the setpoint).
        smoothing: f64,
        /// Tolerance `τ ≥ 0` around the reference trajectory within which the goal is met
        /// (0: the chapter's eq. (8), met only exactly).
        tolerance: f64,
    },
    /// Minimise or maximise the signal; values beyond `threshold` count as met (the chapter's
    /// "slack": satisfying a threshold instead of an extremum). Minimise:
    /// `J = Σ_j pos(v_j − threshold)`; maximise: `J = Σ_j pos(threshold − v_j)` (linear, as a
    /// cost). Without a threshold the signal's bound is used (lower bound when minimising,
    /// upper bound when maximising), so the goal is met only at that bound; see
    /// [`Priorities::resolve`](super::Priorities::resolve).
    Extremum {
        /// Minimise or maximise.
        sense: ExtremumSense,
        /// The value that counts as met; `None` until resolved against the bounds.
        threshold: Option<f64>,
    },
}

/// One goal: a signal and what is asked of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    /// Name for reports (for example `g1`).
    pub name: String,
    /// The signal.
    pub signal: GoalSignal,
    /// The requirement.
    pub kind: GoalKind,
    /// How a range or setpoint goal's residuals add up to `J`: `Σ r²` (the chapter's,
    /// [`ResidualOrder::Squared`], the default) or `Σ |r|` (`order = 1`,
    /// [`ResidualOrder::Linear`], the ℓ1 form of goal programming: a violation costs in
    /// proportion to its size). Extremum goals are always linear.
    pub order: ResidualOrder,
}

/// A predicted horizon as goals read it: outputs `ŷ(k+1..k+p|k)` (already feedback
/// compensated) and planned inputs `u(k..k+p−1)`, both time-major.
#[derive(Debug, Clone, Copy)]
pub struct HorizonView<'a> {
    /// `outputs[(j−1)·ny + i] = ŷ_i(k+j|k)`, `j = 1..p`.
    pub outputs: &'a [f64],
    /// `inputs[j·nu + i] = u_i(k+j)`, `j = 0..p−1`.
    pub inputs: &'a [f64],
    /// Number of outputs `ny`.
    pub output_dim: usize,
    /// Number of inputs `nu`.
    pub input_dim: usize,
}

impl HorizonView<'_> {
    /// The values of `signal` over the horizon.
    #[inline]
    pub fn values(&self, signal: GoalSignal) -> impl Iterator<Item = f64> + '_ {
        let (data, stride, index) = match signal {
            GoalSignal::Output(i) => (self.outputs, self.output_dim, i),
            GoalSignal::Input(i) => (self.inputs, self.input_dim, i),
        };
        data.chunks_exact(stride.max(1)).map(move |row| row[index])
    }
}

/// `pos(x) = max(x, 0)`.
#[inline]
fn pos(x: f64) -> f64 {
    x.max(0.0)
}

/// `neg(x) = min(x, 0)`.
#[inline]
fn neg(x: f64) -> f64 {
    x.min(0.0)
}

/// `Σ_{j<n} term(j)` with four interleaved partial sums, so that the additions do not wait on
/// each other (the objective is the inner loop of every controller step). A sum of
/// non-negative terms is 0 exactly when every term is.
#[inline]
fn sum_terms(n: usize, term: impl Fn(usize) -> f64) -> f64 {
    let (mut a0, mut a1, mut a2, mut a3) = (0.0, 0.0, 0.0, 0.0);
    let mut j = 0;
    while j + 4 <= n {
        a0 += term(j);
        a1 += term(j + 1);
        a2 += term(j + 2);
        a3 += term(j + 3);
        j += 4;
    }
    while j < n {
        a0 += term(j);
        j += 1;
    }
    (a0 + a1) + (a2 + a3)
}

/// Fitness of one goal, eq. (11): `F = 1/(1 + J)`.
#[inline]
pub fn fitness(objective: f64) -> f64 {
    1.0 / (1.0 + objective)
}

impl Goal {
    /// `signal ∈ [low, high]`.
    pub fn range(name: &str, signal: GoalSignal, low: f64, high: f64) -> Self {
        Self {
            name: name.to_string(),
            signal,
            kind: GoalKind::Range(Interval { low, high }),
            order: ResidualOrder::Squared,
        }
    }

    /// `signal = setpoint` along a reference trajectory with smoothing `α`.
    pub fn setpoint(name: &str, signal: GoalSignal, setpoint: f64, smoothing: f64) -> Self {
        Self {
            name: name.to_string(),
            signal,
            kind: GoalKind::Setpoint {
                setpoint: Setpoint::Fixed(setpoint),
                smoothing,
                tolerance: 0.0,
            },
            order: ResidualOrder::Squared,
        }
    }

    /// The same goal met within `±tolerance` of its reference trajectory (setpoint goals; the
    /// other kinds are returned unchanged).
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        if let GoalKind::Setpoint { tolerance: t, .. } = &mut self.kind {
            *t = tolerance;
        }
        self
    }

    /// Minimise or maximise `signal`, met beyond `threshold` (or at the bound when `None`).
    pub fn extremum(
        name: &str,
        signal: GoalSignal,
        sense: ExtremumSense,
        threshold: Option<f64>,
    ) -> Self {
        Self {
            name: name.to_string(),
            signal,
            kind: GoalKind::Extremum { sense, threshold },
            order: ResidualOrder::Linear,
        }
    }

    /// The same goal with its residuals summed as `order` (range and setpoint goals; an
    /// extremum goal stays linear).
    pub fn with_order(mut self, order: ResidualOrder) -> Self {
        if !matches!(self.kind, GoalKind::Extremum { .. }) {
            self.order = order;
        }
        self
    }

    /// Whether the goal needs a reference trajectory (setpoint goals).
    pub fn uses_reference(&self) -> bool {
        matches!(self.kind, GoalKind::Setpoint { .. })
    }

    /// Writes the reference trajectory `w(k+1..k+p)` of eq. (7) from the current value
    /// `w(k) = current` into `out` (length p). Non-setpoint goals and a NaN setpoint write NaN.
    pub fn reference_trajectory(&self, current: f64, reference: f64, out: &mut [f64]) {
        let GoalKind::Setpoint {
            setpoint,
            smoothing,
            ..
        } = self.kind
        else {
            out.fill(f64::NAN);
            return;
        };
        let target = match setpoint {
            Setpoint::Fixed(v) => v,
            Setpoint::FollowReference => reference,
        };
        let mut w = current;
        for slot in out.iter_mut() {
            w = smoothing * w + (1.0 - smoothing) * target;
            *slot = w;
        }
    }

    /// The objective `J ≥ 0` over the horizon; `reference` is the trajectory written by
    /// [`reference_trajectory`](Self::reference_trajectory) (read by setpoint goals only).
    #[inline]
    pub fn objective(&self, horizon: &HorizonView<'_>, reference: &[f64]) -> f64 {
        let (data, stride, index) = match self.signal {
            GoalSignal::Output(i) => (horizon.outputs, horizon.output_dim.max(1), i),
            GoalSignal::Input(i) => (horizon.inputs, horizon.input_dim.max(1), i),
        };
        let n = data.len() / stride;
        let value = |j: usize| data[j * stride + index];
        let order = self.order;
        match self.kind {
            GoalKind::Range(band) => sum_terms(n, |j| {
                let v = value(j);
                let e = pos(v - band.high) + neg(v - band.low);
                order.cost(e)
            }),
            GoalKind::Setpoint {
                tolerance,
                smoothing,
                ..
            } if tolerance > 0.0 => sum_terms(n.min(reference.len()), |j| {
                let w = reference[j];
                if w.is_nan() {
                    0.0
                } else {
                    // The band around w(k+j) that a constant prediction within ±τ of the
                    // setpoint stays inside: |y − w(k+j)| = (1 − α^j)·|set − y|.
                    let band = tolerance * (1.0 - smoothing.powi(j as i32 + 1));
                    let e = pos((value(j) - w).abs() - band);
                    order.cost(e)
                }
            }),
            GoalKind::Setpoint { .. } => sum_terms(n.min(reference.len()), |j| {
                let w = reference[j];
                if w.is_nan() {
                    0.0
                } else {
                    let e = value(j) - w;
                    order.cost(e)
                }
            }),
            GoalKind::Extremum { sense, threshold } => {
                let t = threshold.unwrap_or(0.0);
                match sense {
                    ExtremumSense::Minimize => sum_terms(n, |j| pos(value(j) - t)),
                    ExtremumSense::Maximize => sum_terms(n, |j| pos(t - value(j))),
                }
            }
        }
    }

    /// The band of a range goal, the fixed setpoint of a setpoint goal (as a zero-width band)
    /// or the threshold of an extremum goal, for plots.
    pub fn describe_target(&self) -> Option<(f64, f64)> {
        match self.kind {
            GoalKind::Range(band) => Some((band.low, band.high)),
            GoalKind::Setpoint {
                setpoint: Setpoint::Fixed(v),
                ..
            } => Some((v, v)),
            GoalKind::Extremum {
                threshold: Some(t), ..
            } => Some((t, t)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view<'a>(outputs: &'a [f64], inputs: &'a [f64]) -> HorizonView<'a> {
        HorizonView {
            outputs,
            inputs,
            output_dim: 2,
            input_dim: 1,
        }
    }

    #[test]
    fn range_objective_is_zero_inside_and_squares_the_excess() {
        let g = Goal::range("g1", GoalSignal::Output(0), 40.0, 60.0);
        let inside = [50.0, 0.0, 40.0, 0.0, 60.0, 0.0];
        assert!(g.objective(&view(&inside, &[0.0; 3]), &[]).to_bits() == 0.0f64.to_bits());
        let outside = [62.0, 0.0, 37.0, 0.0, 50.0, 0.0];
        let j = g.objective(&view(&outside, &[0.0; 3]), &[]);
        assert!((j - (4.0 + 9.0)).abs() < 1e-12);
        assert!((fitness(j) - 1.0 / 14.0).abs() < 1e-15);
    }

    #[test]
    fn reference_trajectory_is_exponential() {
        let g = Goal::setpoint("g3", GoalSignal::Output(1), 30.0, 0.5);
        let mut w = [0.0; 3];
        g.reference_trajectory(10.0, f64::NAN, &mut w);
        assert!((w[0] - 20.0).abs() < 1e-12);
        assert!((w[1] - 25.0).abs() < 1e-12);
        assert!((w[2] - 27.5).abs() < 1e-12);
        let outputs = [0.0, 20.0, 0.0, 26.0, 0.0, 27.5];
        let j = g.objective(&view(&outputs, &[0.0; 3]), &w);
        assert!((j - 1.0).abs() < 1e-12);
    }

    #[test]
    fn follow_reference_nan_counts_as_met() {
        let mut g = Goal::setpoint("g", GoalSignal::Output(0), 0.0, 0.9);
        g.kind = GoalKind::Setpoint {
            setpoint: Setpoint::FollowReference,
            smoothing: 0.9,
            tolerance: 0.0,
        };
        let mut w = [0.0; 3];
        g.reference_trajectory(1.0, f64::NAN, &mut w);
        let outputs = [5.0, 0.0, 5.0, 0.0, 5.0, 0.0];
        assert!(g.objective(&view(&outputs, &[0.0; 3]), &w).abs() < 1e-300);
    }

    #[test]
    fn extremum_goal_on_an_input_is_met_beyond_the_threshold() {
        let g = Goal::extremum(
            "cost",
            GoalSignal::Input(0),
            ExtremumSense::Minimize,
            Some(30.0),
        );
        let outputs = [0.0; 6];
        assert!(g.objective(&view(&outputs, &[20.0, 25.0, 30.0]), &[]).abs() < 1e-300);
        let j = g.objective(&view(&outputs, &[20.0, 35.0, 40.0]), &[]);
        assert!((j - 15.0).abs() < 1e-12);
        let max = Goal::extremum(
            "m",
            GoalSignal::Input(0),
            ExtremumSense::Maximize,
            Some(30.0),
        );
        let j = max.objective(&view(&outputs, &[20.0, 35.0, 40.0]), &[]);
        assert!((j - 10.0).abs() < 1e-12);
    }

    #[test]
    fn a_setpoint_tolerance_is_a_dead_zone_around_the_reference() {
        let g = Goal::setpoint("g3", GoalSignal::Output(1), 30.0, 0.0).with_tolerance(0.5);
        let w = [30.0; 3];
        let inside = [0.0, 29.6, 0.0, 30.5, 0.0, 30.2];
        assert!(g.objective(&view(&inside, &[0.0; 3]), &w).to_bits() == 0.0f64.to_bits());
        let outside = [0.0, 28.5, 0.0, 31.5, 0.0, 30.0];
        let j = g.objective(&view(&outside, &[0.0; 3]), &w);
        assert!((j - 2.0).abs() < 1e-12, "{j}");
        // Without a tolerance the objective is the chapter's eq. (8).
        let exact = Goal::setpoint("g3", GoalSignal::Output(1), 30.0, 0.0);
        let j = exact.objective(&view(&inside, &[0.0; 3]), &w);
        assert!((j - (0.16 + 0.25 + 0.04)).abs() < 1e-12, "{j}");
    }
}
