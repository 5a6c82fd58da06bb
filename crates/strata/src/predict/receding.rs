//! The input plan carried from sample to sample (receding horizon): shifted by one sample,
//! given the structure of the parametrisation, updated by optimisation steps, and the safe
//! inputs when a step fails. Shared by the optimising controllers in level form.

use super::MovePlan;
use crate::problem::Bounds;

/// The planned inputs `u(t+k|t)`, `k = 0..N2−1` (`m` values per sample), the fallback kept at
/// the start of a sample, and the input to apply.
#[derive(Debug, Clone, PartialEq)]
pub struct RecedingPlan {
    /// The plan `u(t+k|t)`.
    pub plan: Vec<f64>,
    /// The shifted previous plan clipped to the input bounds (the fallback).
    pub fallback: Vec<f64>,
    /// The input to apply, `u(t)`.
    pub input: Vec<f64>,
    inputs: usize,
    started: bool,
}

impl RecedingPlan {
    /// A plan of `samples` samples of `inputs` inputs, not started.
    pub fn new(samples: usize, inputs: usize) -> Self {
        Self {
            plan: vec![0.0; samples * inputs],
            fallback: vec![0.0; samples * inputs],
            input: vec![0.0; inputs],
            inputs,
            started: false,
        }
    }

    /// Starts the sample: the previous plan shifted by one sample (at the first sample,
    /// `u(t−1)` held), given the structure of `move_plan`, clipped to the input bounds, and
    /// kept as the fallback.
    pub fn shift(&mut self, move_plan: &MovePlan, bounds: &Bounds, previous_input: &[f64]) {
        let m = self.inputs;
        if self.started {
            self.plan.copy_within(m.., 0);
        } else {
            for k in 0..self.plan.len() / m {
                self.plan[k * m..(k + 1) * m].copy_from_slice(previous_input);
            }
            self.started = true;
        }
        move_plan.hold(&mut self.plan);
        for (k, v) in self.plan.iter_mut().enumerate() {
            *v = bounds.input[k % m].clamp(*v);
        }
        self.fallback.copy_from_slice(&self.plan);
    }

    /// Whether a sample has started (the plan holds a plan, not zeros).
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// The plan [`shift`](Self::shift) will start the next sample from, written into `out`
    /// (a started plan: the shift does not depend on `u(t−1)`).
    pub fn shifted_into(&self, move_plan: &MovePlan, bounds: &Bounds, out: &mut [f64]) {
        let m = self.inputs;
        let n = self.plan.len();
        out[..n - m].copy_from_slice(&self.plan[m..]);
        out[n - m..].copy_from_slice(&self.plan[n - m..]);
        move_plan.hold(out);
        for (k, v) in out.iter_mut().enumerate() {
            *v = bounds.input[k % m].clamp(*v);
        }
    }

    /// Adds the level-form step `α·s_l·Ũ_{q(k),l}` to every sample, each input clipped to its
    /// bounds (the first sample to the inputs reachable from `u(t−1)`).
    pub fn step(
        &mut self,
        move_plan: &MovePlan,
        bounds: &Bounds,
        previous_input: &[f64],
        scaled: &[f64],
        scales: &[f64],
        alpha: f64,
    ) {
        Self::step_plan(
            &mut self.plan,
            move_plan,
            bounds,
            previous_input,
            scaled,
            scales,
            alpha,
        );
    }

    /// [`step`](Self::step) on any plan buffer (a line search's trial point).
    pub fn step_plan(
        plan: &mut [f64],
        move_plan: &MovePlan,
        bounds: &Bounds,
        previous_input: &[f64],
        scaled: &[f64],
        scales: &[f64],
        alpha: f64,
    ) {
        let m = previous_input.len();
        for k in 0..plan.len() / m {
            let q = move_plan.move_at(k);
            for l in 0..m {
                // The QP meets the bounds up to rounding; the projection removes it.
                let bound = if k == 0 {
                    bounds.feasible_input(l, previous_input[l])
                } else {
                    bounds.input[l]
                };
                let delta = scaled[q * m + l] * scales[l];
                let v = &mut plan[k * m + l];
                *v = bound.clamp(*v + alpha * delta);
            }
        }
    }

    /// Applies the plan's first sample.
    pub fn apply_first(&mut self) {
        let m = self.inputs;
        self.input.copy_from_slice(&self.plan[..m]);
    }

    /// Falls back to the shifted plan, its first input projected onto the `u` and `Δu` bounds.
    pub fn apply_fallback(&mut self, bounds: &Bounds, previous_input: &[f64]) {
        let m = self.inputs;
        self.plan.copy_from_slice(&self.fallback);
        bounds.project(previous_input, &self.fallback[..m], &mut self.plan[..m]);
        self.apply_first();
    }

    /// Holds `u(t−1)`, projected onto the bounds (the plan is left as it is).
    pub fn apply_held(&mut self, bounds: &Bounds, previous_input: &[f64]) {
        bounds.project(previous_input, previous_input, &mut self.input);
    }
}
