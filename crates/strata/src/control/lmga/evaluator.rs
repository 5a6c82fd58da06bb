//! The prediction workspace and the fitness of one decision vector (Step 3 of SPEC A.4): plan
//! the inputs, roll the model out over the horizon, add the feedback compensation, evaluate the
//! goals level by level. Every buffer is allocated once and reused at every sample.

use std::ops::Range;

use crate::ga::GaProblem;
use crate::model::DiscreteModel;
use crate::parametrize::{Parametrization, StairLike};
use crate::problem::{
    Bounds, Goal, GoalSignal, HorizonView, InLevelRule, Interval, Priorities, combined_fitness,
    level_fitness,
};

/// The priorities flattened for the inner loop.
#[derive(Debug, Clone)]
pub(crate) struct CompiledPriorities {
    pub goals: Vec<Goal>,
    pub weights: Vec<f64>,
    pub levels: Vec<Range<usize>>,
    pub rule: InLevelRule,
    pub weight_exponent: f64,
}

impl CompiledPriorities {
    pub fn new(priorities: &Priorities) -> Self {
        let mut goals = Vec::new();
        let mut weights = Vec::new();
        let mut levels = Vec::new();
        for level in &priorities.levels {
            let start = goals.len();
            for g in &level.goals {
                goals.push(g.goal.clone());
                weights.push(g.weight);
            }
            levels.push(start..goals.len());
        }
        Self {
            goals,
            weights,
            levels,
            rule: priorities.rule,
            weight_exponent: priorities.weight_exponent,
        }
    }
}

/// Buffers of one control step.
#[derive(Debug, Clone)]
pub(crate) struct Workspace {
    pub horizon: usize,
    pub input_dim: usize,
    pub output_dim: usize,
    /// `x̂(k)`.
    pub initial_state: Vec<f64>,
    /// `u(k−1)`.
    pub previous_input: Vec<f64>,
    /// `e(k)` per output.
    pub compensation: Vec<f64>,
    /// Reference trajectories, `references[g·p + j−1] = w_g(k+j)`.
    pub references: Vec<f64>,
    /// Full decision vector (inactive inputs keep their values).
    pub decision: Vec<f64>,
    /// Inputs solved in the current stage.
    pub active: Vec<usize>,
    /// Gene → position in `decision` for the current stage.
    pub gene_position: Vec<usize>,
    /// Gene → (input, move index) for the current stage.
    pub gene_input: Vec<(usize, usize)>,
    /// Mutation standard deviation per gene for the current stage.
    pub std_dev: Vec<f64>,
    pub inputs: Vec<f64>,
    pub outputs: Vec<f64>,
    /// Stair-like partial sums `Σ β^i` when every β ≤ 1 (see [`StairLike::partial_sums`]).
    pub stair_sums: Option<Vec<f64>>,
    x: Vec<f64>,
    x_next: Vec<f64>,
    batch: Batch,
}

/// Buffers of a batch of predictions advanced in lockstep (sized on first use, then reused).
#[derive(Debug, Clone, Default)]
struct Batch {
    inputs: Vec<f64>,
    outputs: Vec<f64>,
    /// States `x̂(k..k+p)` of each individual, `states[a·(p+1)·n + j·n + i]`.
    states: Vec<f64>,
    index: Vec<usize>,
}

impl Batch {
    fn prepare(&mut self, count: usize, p: usize, n: usize, nu: usize, ny: usize) {
        let grow = |v: &mut Vec<f64>, len: usize| {
            if v.len() < len {
                v.resize(len, 0.0);
            }
        };
        grow(&mut self.inputs, count * p * nu);
        grow(&mut self.outputs, count * p * ny);
        grow(&mut self.states, count * (p + 1) * n);
        if self.index.len() < count {
            self.index.resize(count, 0);
        }
    }
}

impl Workspace {
    pub fn new(
        horizon: usize,
        state_dim: usize,
        input_dim: usize,
        output_dim: usize,
        goals: usize,
        decision_dim: usize,
    ) -> Self {
        Self {
            horizon,
            input_dim,
            output_dim,
            initial_state: vec![0.0; state_dim],
            previous_input: vec![0.0; input_dim],
            compensation: vec![0.0; output_dim],
            references: vec![f64::NAN; goals * horizon],
            decision: vec![0.0; decision_dim],
            active: Vec::with_capacity(input_dim),
            gene_position: Vec::with_capacity(decision_dim),
            gene_input: Vec::with_capacity(decision_dim),
            std_dev: Vec::with_capacity(decision_dim),
            inputs: vec![0.0; horizon * input_dim],
            outputs: vec![0.0; horizon * output_dim],
            stair_sums: None,
            x: vec![0.0; state_dim],
            x_next: vec![0.0; state_dim],
            batch: Batch::default(),
        }
    }

    /// Rolls the model out from `initial_state` with the planned `inputs`, writing the
    /// compensated outputs `ŷ(k+j|k) + e(k)`.
    pub fn rollout<M: DiscreteModel + ?Sized>(&mut self, model: &M) {
        self.x.copy_from_slice(&self.initial_state);
        let (nu, ny) = (self.input_dim, self.output_dim);
        for j in 0..self.horizon {
            model.step(
                &self.x,
                &self.inputs[j * nu..(j + 1) * nu],
                &mut self.x_next,
            );
            let y = &mut self.outputs[j * ny..(j + 1) * ny];
            model.output(&self.x_next, y);
            for (yi, ei) in y.iter_mut().zip(&self.compensation) {
                *yi += ei;
            }
            std::mem::swap(&mut self.x, &mut self.x_next);
        }
    }
}

/// One stage of one control step as a [`GaProblem`]: the genes are the moves of the active
/// inputs; everything else is fixed.
pub(crate) struct StageProblem<'a, M: DiscreteModel + ?Sized> {
    pub model: &'a M,
    pub bounds: &'a Bounds,
    pub parametrization: &'a Parametrization,
    pub priorities: &'a CompiledPriorities,
    pub output_penalty: bool,
    pub ws: &'a mut Workspace,
}

impl<M: DiscreteModel + ?Sized> StageProblem<'_, M> {
    /// Combined fitness of the current `ws.decision`, `None` if it is infeasible.
    pub fn evaluate_decision(&mut self) -> Option<f64> {
        let ws = &mut *self.ws;
        if !self.parametrization.is_feasible(
            &ws.decision,
            &ws.previous_input,
            self.bounds,
            &ws.active,
        ) {
            return None;
        }
        self.parametrization.plan(
            &ws.decision,
            &ws.previous_input,
            self.bounds,
            ws.horizon,
            &mut ws.inputs,
        );
        ws.rollout(self.model);
        score(
            self.priorities,
            self.bounds,
            self.output_penalty,
            ws,
            &ws.outputs,
            &ws.inputs,
        )
    }

    /// Sets the stage's genes into the decision vector.
    pub fn set_genes(&mut self, genes: &[f64]) {
        for (g, &pos) in self.ws.gene_position.iter().enumerate() {
            self.ws.decision[pos] = genes[g];
        }
    }
}

/// Goal evaluation of one predicted horizon: the output penalty (if on), then the combined
/// fitness of the levels, evaluated lazily.
#[inline]
fn score(
    pr: &CompiledPriorities,
    bounds: &Bounds,
    output_penalty: bool,
    ws: &Workspace,
    outputs: &[f64],
    inputs: &[f64],
) -> Option<f64> {
    if output_penalty {
        let inside = outputs.chunks_exact(ws.output_dim).all(|y| {
            y.iter()
                .zip(&bounds.output)
                .all(|(v, b)| b.contains(*v, 0.0))
        });
        if !inside {
            return None;
        }
    }
    let view = HorizonView {
        outputs,
        inputs,
        output_dim: ws.output_dim,
        input_dim: ws.input_dim,
    };
    let p = ws.horizon;
    let references = &ws.references;
    Some(combined_fitness(pr.levels.iter().map(|level| {
        level_fitness(
            pr.rule,
            pr.weight_exponent,
            level.clone().map(|g| {
                (
                    pr.weights[g],
                    pr.goals[g].objective(&view, &references[g * p..(g + 1) * p]),
                )
            }),
        )
    })))
}

impl<M: DiscreteModel + ?Sized> GaProblem for StageProblem<'_, M> {
    fn initial_interval(&self, gene: usize, drawn: &[f64]) -> Option<Interval> {
        let (input, mv) = self.ws.gene_input[gene];
        let before = self.ws.previous_input[input] + drawn[gene - mv..gene].iter().sum::<f64>();
        Parametrization::move_interval(self.bounds, input, before)
    }

    fn fitness(&mut self, genes: &[f64]) -> Option<f64> {
        self.set_genes(genes);
        self.evaluate_decision()
    }

    /// The feasible individuals' predictions advance in lockstep, one sample for all of them
    /// at a time: the rollouts are independent, so the processor overlaps them instead of
    /// waiting on each one's chain of square roots. The arithmetic per individual is the same
    /// as [`fitness`](GaProblem::fitness), so the results are bit-identical.
    fn fitness_batch(&mut self, genes: &[f64], dim: usize, out: &mut [f64]) {
        let count = out.len();
        let (p, n, nu, ny) = (
            self.ws.horizon,
            self.ws.initial_state.len(),
            self.ws.input_dim,
            self.ws.output_dim,
        );
        self.ws.batch.prepare(count, p, n, nu, ny);
        let mut alive = 0;
        for (b, slot) in out.iter_mut().enumerate() {
            self.set_genes(&genes[b * dim..(b + 1) * dim]);
            let ws = &mut *self.ws;
            if !self.parametrization.is_feasible(
                &ws.decision,
                &ws.previous_input,
                self.bounds,
                &ws.active,
            ) {
                *slot = f64::NEG_INFINITY;
                continue;
            }
            let batch = &mut ws.batch;
            let plan = &mut batch.inputs[alive * p * nu..(alive + 1) * p * nu];
            match &ws.stair_sums {
                Some(sums) => StairLike::plan_with_sums(
                    sums,
                    &ws.decision,
                    &ws.previous_input,
                    self.bounds,
                    p,
                    plan,
                ),
                None => self.parametrization.plan(
                    &ws.decision,
                    &ws.previous_input,
                    self.bounds,
                    p,
                    plan,
                ),
            }
            let span = (p + 1) * n;
            batch.states[alive * span..alive * span + n].copy_from_slice(&ws.initial_state);
            batch.index[alive] = b;
            alive += 1;
        }
        // Lockstep rollout: state j+1 of every individual, then j+2, … Each individual's
        // states are kept for the whole horizon, and the outputs are read in a second pass, so
        // no load waits on a store the model has just made.
        let batch = &mut self.ws.batch;
        let span = (p + 1) * n;
        for j in 0..p {
            let trajectories = batch.states[..alive * span].chunks_exact_mut(span);
            let plans = batch.inputs[..alive * p * nu].chunks_exact(p * nu);
            for (trajectory, plan) in trajectories.zip(plans) {
                let (done, next) = trajectory.split_at_mut((j + 1) * n);
                self.model
                    .step(&done[j * n..], &plan[j * nu..(j + 1) * nu], &mut next[..n]);
            }
        }
        // With a perfect model e(k) is exactly 0 (+0.0) and adding it changes no bit.
        let compensate = self.ws.compensation.iter().any(|e| e.to_bits() != 0);
        let compensation = &self.ws.compensation;
        // A model whose outputs are its states, without compensation, is scored straight from
        // the predicted states (no copy).
        let states_as_outputs = ny == n && self.model.outputs_are_states() && !compensate;
        let batch = &mut self.ws.batch;
        if !states_as_outputs {
            let trajectories = batch.states[..alive * span].chunks_exact(span);
            let predictions = batch.outputs[..alive * p * ny].chunks_exact_mut(p * ny);
            for (trajectory, prediction) in trajectories.zip(predictions) {
                for (x, y) in trajectory[n..]
                    .chunks_exact(n)
                    .zip(prediction.chunks_exact_mut(ny))
                {
                    self.model.output(x, y);
                    if compensate {
                        for (yi, ei) in y.iter_mut().zip(compensation) {
                            *yi += ei;
                        }
                    }
                }
            }
        }
        let ws = &*self.ws;
        for a in 0..alive {
            let outputs = if states_as_outputs {
                &ws.batch.states[a * span + n..(a + 1) * span]
            } else {
                &ws.batch.outputs[a * p * ny..(a + 1) * p * ny]
            };
            let f = score(
                self.priorities,
                self.bounds,
                self.output_penalty,
                ws,
                outputs,
                &ws.batch.inputs[a * p * nu..(a + 1) * p * nu],
            );
            out[ws.batch.index[a]] = f.unwrap_or(f64::NEG_INFINITY);
        }
    }
}

/// Writes each goal's reference trajectory from the current measurement (`w(k) = y(k)`, or
/// `u(k−1)` for input goals) and the closed-loop references.
pub(crate) fn write_references(
    priorities: &CompiledPriorities,
    outputs: &[f64],
    previous_input: &[f64],
    reference: &[f64],
    horizon: usize,
    out: &mut [f64],
) {
    for (g, goal) in priorities.goals.iter().enumerate() {
        let (current, r) = match goal.signal {
            GoalSignal::Output(i) => (outputs[i], reference.get(i).copied().unwrap_or(f64::NAN)),
            GoalSignal::Input(i) => (previous_input[i], f64::NAN),
        };
        goal.reference_trajectory(current, r, &mut out[g * horizon..(g + 1) * horizon]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ExactDiscrete;
    use crate::plants::TwoTank;

    #[test]
    fn batch_and_single_evaluations_are_bit_identical() {
        let model = ExactDiscrete::new(TwoTank::default());
        let bounds = crate::catalogue::two_tank_bounds();
        let priorities = CompiledPriorities::new(&crate::catalogue::two_tank_order_a());
        let parametrization = Parametrization::default();
        let p = 20;
        let mut ws = Workspace::new(p, 2, 1, 2, 3, 1);
        ws.initial_state.copy_from_slice(&[52.0, 29.0]);
        ws.previous_input[0] = 66.0;
        ws.compensation.copy_from_slice(&[0.1, -0.05]);
        write_references(
            &priorities,
            &[52.0, 29.0],
            &[66.0],
            &[f64::NAN; 2],
            p,
            &mut ws.references,
        );
        ws.active.push(0);
        ws.gene_position.push(0);
        ws.gene_input.push((0, 0));
        let mut problem = StageProblem {
            model: &model,
            bounds: &bounds,
            parametrization: &parametrization,
            priorities: &priorities,
            output_penalty: true,
            ws: &mut ws,
        };
        let genes = [-4.0, 7.0, 0.0, 1.5, 3.25, -5.0];
        let mut batch = [0.0; 6];
        problem.fitness_batch(&genes, 1, &mut batch);
        for (g, b) in genes.iter().zip(batch) {
            let single = problem.fitness(&[*g]).unwrap_or(f64::NEG_INFINITY);
            assert_eq!(single.to_bits(), b.to_bits(), "gene {g}");
        }
        assert!(
            batch[1] == f64::NEG_INFINITY,
            "Δu = 7 is outside the rate bounds"
        );
    }
}
