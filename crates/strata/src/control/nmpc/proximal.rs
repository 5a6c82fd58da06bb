//! The SQP's proximal term: a small pull of each sample's plan towards the plan it started
//! from, so that where the tracking objective barely tells plans apart (λ = 0 with more inputs
//! than tracked outputs: a valley of near-optimal plans) the SQP keeps the one nearest the
//! previous sample's plan instead of sliding along the valley.

use crate::predict::MovePlan;

/// `½ρ·Σ_q Σ_l ((u_l(k_q) − a_l(k_q))/s_l)²`: the proximal term around the anchor plan `a`
/// over each move's first sample `k_q`, in the scaled moves (`s_l` the input scales).
#[derive(Debug, Clone, Default)]
pub(crate) struct Proximal {
    /// The plan the sample started from (the shifted previous plan).
    anchor: Vec<f64>,
    /// The first plan sample of each move.
    move_starts: Vec<usize>,
    /// The sample's weight `ρ` in the scaled moves (0: none).
    pub weight: f64,
}

impl Proximal {
    /// The buffers for plans of `samples` samples under `move_plan`.
    pub fn new(move_plan: &MovePlan, samples: usize, inputs: usize) -> Self {
        Self {
            anchor: vec![0.0; samples * inputs],
            move_starts: (0..move_plan.moves_per_input())
                .map(|q| {
                    (0..samples)
                        .find(|&k| move_plan.move_at(k) == q)
                        .unwrap_or(0)
                })
                .collect(),
            weight: 0.0,
        }
    }

    /// Centres the term on `plan`, off until [`set_weight`](Self::set_weight).
    pub fn start(&mut self, plan: &[f64]) {
        self.anchor.copy_from_slice(plan);
        self.weight = 0.0;
    }

    /// `ρ = relative · max_c H_cc` over the moves' block of the QP Hessian `hessian` (`nv`
    /// columns, `cols` moves), fixed for the rest of the sample so that every iterate's merit
    /// is of one function.
    pub fn set_weight(&mut self, relative: f64, hessian: &[f64], nv: usize, cols: usize) {
        let largest = (0..cols).map(|c| hessian[c * nv + c]).fold(0.0, f64::max);
        self.weight = relative * if largest > 0.0 { largest } else { 1.0 };
    }

    /// The term at `plan`.
    pub fn cost(&self, plan: &[f64], scales: &[f64]) -> f64 {
        if self.weight == 0.0 {
            return 0.0;
        }
        let m = scales.len();
        let mut total = 0.0;
        for &k in &self.move_starts {
            for (l, s) in scales.iter().enumerate() {
                let d = (plan[k * m + l] - self.anchor[k * m + l]) / s;
                total += d * d;
            }
        }
        0.5 * self.weight * total
    }

    /// Adds the term's Hessian `ρ·I` and gradient `ρ·(u − a)/s` at `plan` to the QP's moves.
    pub fn add_to_qp(
        &self,
        plan: &[f64],
        scales: &[f64],
        hessian: &mut [f64],
        linear: &mut [f64],
        nv: usize,
    ) {
        if self.weight == 0.0 {
            return;
        }
        let m = scales.len();
        for q in 0..self.move_starts.len() {
            for l in 0..m {
                let c = q * m + l;
                hessian[c * nv + c] += self.weight;
            }
        }
        self.add_gradient(plan, scales, linear);
    }

    /// Adds the term's gradient in the scaled moves, `ρ·(u(k_q) − a(k_q))/s`, to `linear`.
    pub fn add_gradient(&self, plan: &[f64], scales: &[f64], linear: &mut [f64]) {
        if self.weight == 0.0 {
            return;
        }
        let m = scales.len();
        for (q, &k) in self.move_starts.iter().enumerate() {
            for (l, s) in scales.iter().enumerate() {
                linear[q * m + l] += self.weight * (plan[k * m + l] - self.anchor[k * m + l]) / s;
            }
        }
    }
}
