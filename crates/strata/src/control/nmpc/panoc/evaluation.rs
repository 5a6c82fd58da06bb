//! What PANOC asks of the NMPC problem at a point `z` (scaled levels, then slacks): the cost,
//! its gradient, `F1(z)` and `JF1(z)ᵀ·d`, over one rollout and one set of step Jacobians kept
//! for the last point asked for (Optimization Engine asks for them at the same point in turn).

use std::cell::RefCell;

use optimization_engine::SolverError;

use super::rows::{Row, Rows};
use crate::model::DiscreteModel;
use crate::predict::{
    GradientBuffers, MovePlan, StepJacobians, TrackingTerms, output_gradient_from_jacobians,
    rollout, tracking_gradient_from_jacobians,
};
use crate::problem::Tracking;

/// The cost where the model is not finite (far outside the input box): large, with room
/// for the ALM's penalty terms.
pub(super) const OUTSIDE: f64 = 1e150;

/// The rollout and the step Jacobians at the last point asked for.
#[derive(Debug, Clone)]
pub(super) struct Scratch {
    /// The levels the rollout is of (NaN: none yet).
    pub at: Vec<f64>,
    pub finite: bool,
    pub jacobians_ready: bool,
    pub plan: Vec<f64>,
    pub states: Vec<f64>,
    pub outputs: Vec<f64>,
    pub shifted: Vec<f64>,
    pub cotangents: Vec<f64>,
    pub row_gradient: Vec<f64>,
    pub jacobians: StepJacobians,
    pub gradient: GradientBuffers,
}

/// The problem of one solve, evaluated at points `z`.
pub(super) struct Evaluation<'a, M: DiscreteModel + ?Sized> {
    pub model: &'a M,
    pub move_plan: &'a MovePlan,
    pub tracking: &'a Tracking,
    pub terms: &'a TrackingTerms<'a>,
    pub x0: &'a [f64],
    pub scales: &'a [f64],
    pub rows: &'a Rows,
    pub scratch: &'a RefCell<Scratch>,
    /// Level decisions `Nu·m` (the slacks follow them).
    pub cols: usize,
}

fn not_finite() -> SolverError {
    SolverError::NotFiniteComputation("the model left the finite range")
}

impl<M: DiscreteModel + ?Sized> Evaluation<'_, M> {
    fn inputs(&self) -> usize {
        self.scales.len()
    }

    /// Writes the plan of the levels `z` (each sample the level of its move, in input units).
    pub fn write_plan(&self, z: &[f64], out: &mut [f64]) {
        let m = self.inputs();
        for k in 0..out.len() / m {
            let q = self.move_plan.move_at(k);
            for l in 0..m {
                out[k * m + l] = z[q * m + l] * self.scales[l];
            }
        }
    }

    /// The rollout at `z`, reused while `z` does not change; whether it is finite.
    pub fn roll(&self, s: &mut Scratch, z: &[f64]) -> bool {
        let cols = self.cols;
        let same =
            s.at.iter()
                .zip(&z[..cols])
                .all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            s.at.copy_from_slice(&z[..cols]);
            self.write_plan(z, &mut s.plan);
            s.finite = rollout(self.model, self.x0, &s.plan, &mut s.states, &mut s.outputs);
            s.jacobians_ready = false;
            for (y, (o, v)) in s
                .shifted
                .iter_mut()
                .zip(s.outputs.iter().zip(self.terms.offset.iter().cycle()))
            {
                *y = o + v;
            }
        }
        s.finite
    }

    /// The rollout and the step Jacobians at `z`; whether both are finite.
    fn linearise(&self, s: &mut Scratch, z: &[f64]) -> bool {
        if !self.roll(s, z) {
            return false;
        }
        if !s.jacobians_ready {
            let Scratch {
                jacobians,
                states,
                plan,
                ..
            } = s;
            s.jacobians_ready = jacobians.compute(self.model, states, plan);
        }
        s.jacobians_ready
    }

    /// Whether the prediction at `z` is finite.
    pub fn finite_at(&self, z: &[f64]) -> bool {
        self.roll(&mut self.scratch.borrow_mut(), z)
    }

    /// The objective plus the slack cost `ρ·σ² + ρ₁·σ` (with the decision `√ρ·σ`);
    /// [`OUTSIDE`] where the model is not finite.
    pub fn cost(&self, z: &[f64], c: &mut f64) -> Result<(), SolverError> {
        let mut s = self.scratch.borrow_mut();
        if !self.roll(&mut s, z) {
            *c = OUTSIDE;
            return Ok(());
        }
        *c = self.tracking.cost(
            self.move_plan.horizon(),
            &s.shifted,
            &s.plan,
            self.terms.reference,
            self.terms.previous,
        );
        for (j, &(linear, _)) in self.rows.slacks.iter().enumerate() {
            let v = z[self.cols + j];
            *c += v * v + linear * v;
        }
        Ok(())
    }

    /// The exact gradient of [`cost`](Self::cost) (one adjoint sweep); zero where the model
    /// is not finite.
    pub fn gradient(&self, z: &[f64], g: &mut [f64]) -> Result<(), SolverError> {
        let (m, cols) = (self.inputs(), self.cols);
        let mut s = self.scratch.borrow_mut();
        if !self.roll(&mut s, z) {
            g.fill(0.0);
            return Ok(());
        }
        if !self.linearise(&mut s, z) {
            return Err(not_finite());
        }
        let Scratch {
            plan,
            outputs,
            jacobians,
            gradient,
            ..
        } = &mut *s;
        if !tracking_gradient_from_jacobians(
            self.move_plan,
            self.terms,
            plan,
            outputs,
            jacobians,
            gradient,
            &mut g[..cols],
        ) {
            return Err(not_finite());
        }
        for (c, v) in g[..cols].iter_mut().enumerate() {
            *v *= self.scales[c % m];
        }
        for (j, &(linear, _)) in self.rows.slacks.iter().enumerate() {
            g[cols + j] = 2.0 * z[cols + j] + linear;
        }
        Ok(())
    }

    /// `F1(z)`, row by row.
    pub fn f1(&self, z: &[f64], out: &mut [f64]) -> Result<(), SolverError> {
        let (m, cols) = (self.inputs(), self.cols);
        let rows = self.rows;
        let mut s = self.scratch.borrow_mut();
        let finite = self.roll(&mut s, z);
        let p = self.terms.offset.len();
        for (v, row) in out.iter_mut().zip(&rows.rows) {
            *v = match *row {
                Row::Rate { q, l } => {
                    let before = if q == 0 {
                        self.terms.previous[l] / self.scales[l]
                    } else {
                        z[(q - 1) * m + l]
                    };
                    z[q * m + l] - before
                }
                // No output where the model is not finite: the cost says OUTSIDE.
                Row::Output { .. } if !finite => 0.0,
                Row::Output { k, i, slack } => {
                    let sigma =
                        slack.map_or(0.0, |(c, sign)| sign * z[c] * rows.slacks[c - cols].1);
                    (s.shifted[(k - 1) * p + i] + sigma) / rows.output_scales[i]
                }
            };
        }
        Ok(())
    }

    /// `JF1(z)ᵀ·dual` (the output rows by one adjoint sweep over the step Jacobians).
    pub fn jf1_transpose(
        &self,
        z: &[f64],
        dual: &[f64],
        out: &mut [f64],
    ) -> Result<(), SolverError> {
        let (m, cols) = (self.inputs(), self.cols);
        let rows = self.rows;
        let mut s = self.scratch.borrow_mut();
        let finite = self.roll(&mut s, z);
        if finite && !self.linearise(&mut s, z) {
            return Err(not_finite());
        }
        let p = self.terms.offset.len();
        out.fill(0.0);
        let Scratch {
            cotangents,
            row_gradient,
            jacobians,
            gradient,
            ..
        } = &mut *s;
        cotangents.fill(0.0);
        let mut outputs = false;
        for (&dv, row) in dual.iter().zip(&rows.rows) {
            match *row {
                Row::Rate { q, l } => {
                    out[q * m + l] += dv;
                    if q > 0 {
                        out[(q - 1) * m + l] -= dv;
                    }
                }
                Row::Output { k, i, slack } => {
                    cotangents[(k - 1) * p + i] += dv / rows.output_scales[i];
                    outputs = true;
                    if let Some((c, sign)) = slack {
                        out[c] += sign * dv * rows.slacks[c - cols].1 / rows.output_scales[i];
                    }
                }
            }
        }
        if outputs && finite {
            if !output_gradient_from_jacobians(
                self.move_plan,
                jacobians,
                cotangents,
                gradient,
                row_gradient,
            ) {
                return Err(not_finite());
            }
            for (c, v) in row_gradient.iter().enumerate() {
                out[c] += v * self.scales[c % m];
            }
        }
        Ok(())
    }
}
