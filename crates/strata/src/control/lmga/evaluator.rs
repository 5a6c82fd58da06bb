//! The prediction workspace and the fitness of one decision vector (Step 3 of SPEC A.4): plan
//! the inputs, roll the model out over the horizon, add the feedback compensation, evaluate the
//! goals level by level. Every buffer is allocated once and reused at every sample.

use std::ops::Range;

use crate::ga::GaProblem;
use crate::model::DiscreteModel;
use crate::predict::{MovePlan, rollout, rollout_lockstep};
use crate::problem::{
    Bounds, Goal, GoalSignal, Horizon, HorizonView, InLevelRule, Interval, Priorities, Tracking,
    combined_fitness, level_fitness,
};

/// What an individual's prediction is scored by.
#[derive(Debug, Clone)]
pub(crate) enum Scoring {
    /// The combined fitness of the priority levels (LMGA / PSMGA).
    Prioritised(CompiledPriorities),
    /// `1/(1 + J)` of the tracking objective.
    Tracking(Tracking, Horizon),
}

impl Scoring {
    pub fn goal_count(&self) -> usize {
        match self {
            Self::Prioritised(p) => p.goals.len(),
            Self::Tracking(..) => 0,
        }
    }
}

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
    /// The closed-loop references `w(k)` per output (tracking objective).
    pub tracking_reference: Vec<f64>,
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
    states: Vec<f64>,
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
            tracking_reference: vec![f64::NAN; output_dim],
            decision: vec![0.0; decision_dim],
            active: Vec::with_capacity(input_dim),
            gene_position: Vec::with_capacity(decision_dim),
            gene_input: Vec::with_capacity(decision_dim),
            std_dev: Vec::with_capacity(decision_dim),
            inputs: vec![0.0; horizon * input_dim],
            outputs: vec![0.0; horizon * output_dim],
            states: vec![0.0; (horizon + 1) * state_dim],
            batch: Batch::default(),
        }
    }

    /// Rolls the model out from `initial_state` with the planned `inputs`, writing the
    /// compensated outputs `ŷ(k+j|k) + e(k)`.
    pub fn rollout<M: DiscreteModel + ?Sized>(&mut self, model: &M) {
        rollout(
            model,
            &self.initial_state,
            &self.inputs,
            &mut self.states,
            &mut self.outputs,
        );
        for y in self.outputs.chunks_exact_mut(self.output_dim) {
            for (yi, ei) in y.iter_mut().zip(&self.compensation) {
                *yi += ei;
            }
        }
    }
}

/// One stage of one control step as a [`GaProblem`]: the genes are the moves of the active
/// inputs; everything else is fixed.
pub(crate) struct StageProblem<'a, M: DiscreteModel + ?Sized> {
    pub model: &'a M,
    pub bounds: &'a Bounds,
    pub plan: &'a MovePlan,
    pub scoring: &'a Scoring,
    /// Outputs with a hard bound (the lethal penalty on predictions).
    pub hard_outputs: &'a [(usize, Interval)],
    pub ws: &'a mut Workspace,
}

impl<M: DiscreteModel + ?Sized> StageProblem<'_, M> {
    /// Combined fitness of the current `ws.decision`, `None` if it is infeasible.
    pub fn evaluate_decision(&mut self) -> Option<f64> {
        let ws = &mut *self.ws;
        if !self
            .plan
            .is_feasible(&ws.decision, &ws.previous_input, self.bounds, &ws.active)
        {
            return None;
        }
        self.plan.plan(
            &ws.decision,
            &ws.previous_input,
            self.bounds,
            ws.horizon,
            &mut ws.inputs,
        );
        ws.rollout(self.model);
        score(self.scoring, self.hard_outputs, ws, &ws.outputs, &ws.inputs)
    }

    /// Sets the stage's genes into the decision vector.
    pub fn set_genes(&mut self, genes: &[f64]) {
        for (g, &pos) in self.ws.gene_position.iter().enumerate() {
            self.ws.decision[pos] = genes[g];
        }
    }
}

/// Evaluation of one predicted horizon: the lethal penalty of the hard output bounds, then
/// the combined fitness of the levels (evaluated lazily) or `1/(1 + J)` of the tracking cost.
#[inline]
fn score(
    scoring: &Scoring,
    hard_outputs: &[(usize, Interval)],
    ws: &Workspace,
    outputs: &[f64],
    inputs: &[f64],
) -> Option<f64> {
    if !hard_outputs.is_empty() {
        let inside = outputs
            .chunks_exact(ws.output_dim)
            .all(|y| hard_outputs.iter().all(|(i, b)| b.contains(y[*i], 0.0)));
        if !inside {
            return None;
        }
    }
    let pr = match scoring {
        Scoring::Prioritised(pr) => pr,
        Scoring::Tracking(tracking, horizon) => {
            let j = tracking.cost(
                horizon,
                outputs,
                inputs,
                &ws.tracking_reference,
                &ws.previous_input,
            );
            return Some(1.0 / (1.0 + j));
        }
    };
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
        MovePlan::move_interval(self.bounds, input, before)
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
            if !self
                .plan
                .is_feasible(&ws.decision, &ws.previous_input, self.bounds, &ws.active)
            {
                *slot = f64::NEG_INFINITY;
                continue;
            }
            let batch = &mut ws.batch;
            let plan = &mut batch.inputs[alive * p * nu..(alive + 1) * p * nu];
            self.plan
                .plan(&ws.decision, &ws.previous_input, self.bounds, p, plan);
            let span = (p + 1) * n;
            batch.states[alive * span..alive * span + n].copy_from_slice(&ws.initial_state);
            batch.index[alive] = b;
            alive += 1;
        }
        // Lockstep rollout; each individual's states are kept for the whole horizon, and the
        // outputs are read in a second pass, so no load waits on a store the model has just
        // made.
        let batch = &mut self.ws.batch;
        let span = (p + 1) * n;
        rollout_lockstep(self.model, alive, p, &batch.inputs, &mut batch.states);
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
                self.scoring,
                self.hard_outputs,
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
    scoring: &Scoring,
    outputs: &[f64],
    previous_input: &[f64],
    reference: &[f64],
    horizon: usize,
    out: &mut [f64],
) {
    let Scoring::Prioritised(priorities) = scoring else {
        return;
    };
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
        let scoring = Scoring::Prioritised(CompiledPriorities::new(
            &crate::catalogue::two_tank_order_a(),
        ));
        let p = 20;
        let plan = MovePlan::new(
            &crate::parametrize::Parametrization::stair_like(0.85),
            &Horizon::new(p, 1),
            1,
        );
        let hard: Vec<(usize, Interval)> = bounds.output.iter().copied().enumerate().collect();
        let mut ws = Workspace::new(p, 2, 1, 2, 3, 1);
        ws.initial_state.copy_from_slice(&[52.0, 29.0]);
        ws.previous_input[0] = 66.0;
        ws.compensation.copy_from_slice(&[0.1, -0.05]);
        write_references(
            &scoring,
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
            plan: &plan,
            scoring: &scoring,
            hard_outputs: &hard,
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
