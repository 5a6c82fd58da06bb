//! The prediction workspace and the fitness of one decision vector (Step 3 of SPEC A.4): plan
//! the inputs, roll the model out over the horizon, add the feedback compensation, evaluate the
//! goals level by level. Every buffer is allocated once and reused at every sample.

use std::ops::Range;

use crate::ga::GaProblem;
use crate::model::DiscreteModel;
use crate::parametrize::Parametrization;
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
    x: Vec<f64>,
    x_next: Vec<f64>,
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
            x: vec![0.0; state_dim],
            x_next: vec![0.0; state_dim],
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
        if self.output_penalty {
            let ny = ws.output_dim;
            let inside = ws.outputs.chunks_exact(ny).all(|y| {
                y.iter()
                    .zip(&self.bounds.output)
                    .all(|(v, b)| b.contains(*v, 0.0))
            });
            if !inside {
                return None;
            }
        }
        let view = HorizonView {
            outputs: &ws.outputs,
            inputs: &ws.inputs,
            output_dim: ws.output_dim,
            input_dim: ws.input_dim,
        };
        let p = ws.horizon;
        let pr = self.priorities;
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

    /// Sets the stage's genes into the decision vector.
    pub fn set_genes(&mut self, genes: &[f64]) {
        for (g, &pos) in self.ws.gene_position.iter().enumerate() {
            self.ws.decision[pos] = genes[g];
        }
    }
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
