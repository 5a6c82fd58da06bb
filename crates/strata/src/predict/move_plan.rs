//! The input plan of a problem: its parametrisation together with its horizons.

use crate::model::DiscreteModel;
use crate::parametrize::{Parametrization, StairLike};
use crate::problem::{Bounds, ControlProblem, Horizon, Interval};

/// How the decision vector of a control step becomes the planned inputs
/// `u(k), …, u(k+N2−1)`, for a [`Parametrization`] and a [`Horizon`].
///
/// Two readings of the same plan:
/// - *move form* (the GA): the decisions are the moves `Δu` themselves, input-major
///   (`decision[i·moves + q]`), applied from `u(k−1)` and clipped to the bounds
///   ([`plan`](Self::plan));
/// - *level form* (EPSAC and the sensitivities): the decisions `δ` are added to a base plan,
///   `u_i(t+k) = u_base,i(t+k) + Σ_q w_iq(k)·δ_iq`, with the weights of
///   [`level_weight`](Self::level_weight) (1 for the move acting at `t+k` and held after it;
///   the stair sums `Σ_{j≤k} β^j` for the stair-like plan).
#[derive(Debug, Clone, PartialEq)]
pub struct MovePlan {
    parametrization: Parametrization,
    horizon: Horizon,
    inputs: usize,
    moves: usize,
    /// Stair-like partial sums `Σ_{j≤k} β^j` when every β ≤ 1 (the fast plan).
    stair_sums: Option<Vec<f64>>,
    /// The level-form weights `w_iq(k)`, `[(i·N2 + k)·moves + q]`.
    level_weights: Vec<f64>,
    /// The nonzero weights of each sample as `(q·m + i, w_iq(k))`, q then i ascending:
    /// sample k's are `acting[acting_starts[k]..acting_starts[k + 1]]`.
    acting: Vec<(usize, f64)>,
    acting_starts: Vec<usize>,
}

impl MovePlan {
    /// The plan of `parametrization` over `horizon` for `inputs` inputs (validate both first).
    pub fn new(parametrization: &Parametrization, horizon: &Horizon, inputs: usize) -> Self {
        let n2 = horizon.prediction;
        let (stair_sums, level_sums) = match parametrization {
            Parametrization::StairLike(stair) => {
                let mut sums = Vec::with_capacity(inputs * n2);
                for i in 0..inputs {
                    let beta = stair.beta(i);
                    let (mut factor, mut sum) = (1.0, 1.0);
                    sums.push(sum);
                    for _ in 1..n2 {
                        factor *= beta;
                        sum += factor;
                        sums.push(sum);
                    }
                }
                (stair.partial_sums(inputs, n2), sums)
            }
            Parametrization::ControlHorizon(_) => (None, Vec::new()),
        };
        let moves = parametrization.moves_per_input(horizon.control);
        let mut level_weights = vec![0.0; inputs * n2 * moves];
        for i in 0..inputs {
            for k in 0..n2 {
                for q in 0..moves {
                    level_weights[(i * n2 + k) * moves + q] = match parametrization {
                        Parametrization::StairLike(_) => level_sums[i * n2 + k],
                        Parametrization::ControlHorizon(c) if c.move_at(moves, k) == q => 1.0,
                        Parametrization::ControlHorizon(_) => 0.0,
                    };
                }
            }
        }
        let mut acting = Vec::new();
        let mut acting_starts = vec![0];
        for k in 0..n2 {
            for q in 0..moves {
                for i in 0..inputs {
                    let w = level_weights[(i * n2 + k) * moves + q];
                    if w != 0.0 {
                        acting.push((q * inputs + i, w));
                    }
                }
            }
            acting_starts.push(acting.len());
        }
        Self {
            moves,
            parametrization: parametrization.clone(),
            horizon: *horizon,
            inputs,
            stair_sums,
            level_weights,
            acting,
            acting_starts,
        }
    }

    /// The decisions that act at sample `k` with their level-form weights: `(q·m + i,
    /// w_iq(k))` for every nonzero [`level_weight`](Self::level_weight), `q` then `i`
    /// ascending.
    pub fn acting(&self, k: usize) -> &[(usize, f64)] {
        &self.acting[self.acting_starts[k]..self.acting_starts[k + 1]]
    }

    /// The input plan of `problem`: its parametrisation over its horizons for its model's
    /// inputs (validate the problem first).
    pub fn for_problem<M: DiscreteModel + ?Sized>(problem: &ControlProblem<M>) -> Self {
        Self::new(
            &problem.parametrization,
            &problem.horizon,
            problem.model.info().input_dim(),
        )
    }

    /// The parametrisation.
    pub fn parametrization(&self) -> &Parametrization {
        &self.parametrization
    }

    /// The horizons.
    pub fn horizon(&self) -> &Horizon {
        &self.horizon
    }

    /// Decisions per input (`Nu`, or 1 for the stair-like plan).
    pub fn moves_per_input(&self) -> usize {
        self.moves
    }

    /// Length of the decision vector.
    pub fn decision_dim(&self) -> usize {
        self.inputs * self.moves
    }

    /// Which decision of an input acts at sample `k` of the plan (the move held from then on;
    /// 0 for the stair-like plan).
    #[inline]
    pub fn move_at(&self, k: usize) -> usize {
        match &self.parametrization {
            Parametrization::StairLike(_) => 0,
            Parametrization::ControlHorizon(c) => c.move_at(self.moves, k),
        }
    }

    /// Move form: writes `out[j·m + i] = u_i(k+j)`, `j = 0..samples−1`, from
    /// `previous = u(k−1)`; see [`Parametrization::plan`].
    #[inline]
    pub fn plan(
        &self,
        decision: &[f64],
        previous: &[f64],
        bounds: &Bounds,
        samples: usize,
        out: &mut [f64],
    ) {
        match (&self.stair_sums, samples == self.horizon.prediction) {
            (Some(sums), true) => {
                StairLike::plan_with_sums(sums, decision, previous, bounds, samples, out)
            }
            _ => self
                .parametrization
                .plan(self.moves, decision, previous, bounds, samples, out),
        }
    }

    /// Move form: whether the decisions' own moves respect the `u` and `Δu` bounds (the GA's
    /// lethal penalty), for the inputs in `active`.
    #[inline]
    pub fn is_feasible(
        &self,
        decision: &[f64],
        previous: &[f64],
        bounds: &Bounds,
        active: &[usize],
    ) -> bool {
        Parametrization::is_feasible(self.moves, decision, previous, bounds, active)
    }

    /// Move form: the interval of a move of input `i` made from the input `before`.
    pub fn move_interval(bounds: &Bounds, i: usize, before: f64) -> Option<Interval> {
        Parametrization::move_interval(bounds, i, before)
    }

    /// Level form: the weight of decision `q` of input `i` on `u_i(t+k)`.
    #[inline]
    pub fn level_weight(&self, i: usize, k: usize, q: usize) -> f64 {
        self.level_weights[(i * self.horizon.prediction + k) * self.moves + q]
    }

    /// Level form: gives a plan (`m` values per sample) the structure of the parametrisation
    /// by holding the input of the first sample of each move over the samples that move
    /// covers, and after the last move. (A stair-like plan has no such structure to impose.)
    pub fn hold(&self, plan: &mut [f64]) {
        let Parametrization::ControlHorizon(c) = &self.parametrization else {
            return;
        };
        let m = self.inputs;
        for k in 0..self.horizon.prediction {
            let start = self.move_at(k) * c.block;
            if start != k {
                plan.copy_within(start * m..(start + 1) * m, k * m);
            }
        }
    }
}
