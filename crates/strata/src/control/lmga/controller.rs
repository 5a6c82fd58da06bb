//! The LMGA / PSMGA controller.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::evaluator::{CompiledPriorities, StageProblem, Workspace, write_references};
use super::{InputPriority, LmgaSettings, Optimiser, StateSource};
use crate::control::{ControlOutput, ControlStatus, Controller, Observation};
use crate::error::ControlError;
use crate::ga::{GaProblem, GeneticOptimiser};
use crate::model::DiscreteModel;
use crate::parametrize::Parametrization;
use crate::problem::{Bounds, Priorities};

/// Points of each refinement grid of [`Optimiser::Grid`].
const REFINEMENT_POINTS: usize = 101;

/// NMPC with prioritised goals solved by the GA: the LMGA when every level holds one goal, the
/// PSMGA when levels hold weighted goals (the same code; SPEC A.6).
///
/// Generic over the prediction model so that a concrete model is called without dynamic
/// dispatch in the inner loop; `LmgaController` (= `LmgaController<dyn DiscreteModel>`) takes
/// any boxed model.
pub struct LmgaController<M: DiscreteModel + ?Sized = dyn DiscreteModel> {
    name: String,
    model: Box<M>,
    bounds: Bounds,
    priorities: CompiledPriorities,
    settings: LmgaSettings,
    ga: GeneticOptimiser,
    rng: ChaCha8Rng,
    ws: Workspace,
    /// `x̂(k−1)`, the initial state used at the previous sample (`None` at k = 0).
    previous_state: Option<Vec<f64>>,
    one_step: Vec<f64>,
    one_step_output: Vec<f64>,
    best: Vec<f64>,
}

impl<M: DiscreteModel + ?Sized> std::fmt::Debug for LmgaController<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LmgaController")
            .field("name", &self.name)
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

/// Result of [`LmgaController::grid_optimum`].
#[derive(Debug, Clone, PartialEq)]
pub struct GridOptimum {
    /// The best input `u(k)` on the grid.
    pub input: Vec<f64>,
    /// Its combined fitness.
    pub fitness: f64,
    /// Whether any grid point was feasible.
    pub feasible: bool,
}

/// How one step's optimisation ended (before it is committed).
struct StepSolution {
    input: Vec<f64>,
    fitness: f64,
    feasible: bool,
    evaluations: usize,
}

impl<M: DiscreteModel + ?Sized> LmgaController<M> {
    /// Builds the controller on its own prediction model; checks the settings, the bounds and
    /// the priorities against the model (errors name the field).
    pub fn new(
        model: Box<M>,
        bounds: Bounds,
        priorities: &Priorities,
        settings: LmgaSettings,
    ) -> Result<Self, ControlError> {
        let info = model.info().clone();
        settings.validate(&info)?;
        bounds.validate(&info)?;
        let resolved = priorities.resolve(&info, &bounds)?;
        let name = if resolved.levels.iter().all(|l| l.goals.len() == 1) {
            "lmga"
        } else {
            "psmga"
        };
        let compiled = CompiledPriorities::new(&resolved);
        let decision_dim = settings.parametrization.decision_dim(info.input_dim());
        let mut ws = Workspace::new(
            settings.prediction_horizon,
            info.state_dim(),
            info.input_dim(),
            info.output_dim(),
            compiled.goals.len(),
            decision_dim,
        );
        if let Parametrization::StairLike(stair) = &settings.parametrization {
            ws.stair_sums = stair.partial_sums(info.input_dim(), settings.prediction_horizon);
        }
        Ok(Self {
            name: name.to_string(),
            ga: GeneticOptimiser::new(settings.ga.clone()),
            rng: ChaCha8Rng::seed_from_u64(settings.ga.seed),
            model,
            bounds,
            priorities: compiled,
            ws,
            previous_state: None,
            one_step: vec![0.0; info.state_dim()],
            one_step_output: vec![0.0; info.output_dim()],
            best: vec![0.0; decision_dim],
            settings,
        })
    }

    /// Overrides the report name (for example `psmga`).
    pub fn with_name(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }

    /// The settings.
    pub fn settings(&self) -> &LmgaSettings {
        &self.settings
    }

    /// The feedback compensation `e(k)` used at the last step.
    pub fn compensation(&self) -> &[f64] {
        &self.ws.compensation
    }

    /// The exact reference of the issue: the best combined fitness over a grid of `points`
    /// values of each stage's single decision (plus two refinements), on the problem the next
    /// [`compute`](Controller::compute) with the same observation will solve. Changes no state.
    pub fn grid_optimum(
        &mut self,
        observation: &Observation<'_>,
        points: usize,
    ) -> Result<GridOptimum, ControlError> {
        let mut settings = self.settings.clone();
        settings.optimiser = Optimiser::Grid { points };
        settings.validate(self.model.info())?;
        self.prepare(observation)?;
        let solution = self.solve(Optimiser::Grid { points });
        Ok(GridOptimum {
            input: solution.input,
            fitness: solution.fitness,
            feasible: solution.feasible,
        })
    }

    fn check_dimensions(&self, observation: &Observation<'_>) -> Result<(), ControlError> {
        let info = self.model.info();
        let checks = [
            (
                "observation.outputs",
                observation.outputs.len(),
                info.output_dim(),
            ),
            (
                "observation.previous_input",
                observation.previous_input.len(),
                info.input_dim(),
            ),
        ];
        for (what, found, expected) in checks {
            if found != expected {
                return Err(ControlError::DimensionMismatch {
                    what: what.into(),
                    expected,
                    found,
                });
            }
        }
        if self.settings.state_source == StateSource::PlantState
            && observation.state.len() != info.state_dim()
        {
            return Err(ControlError::DimensionMismatch {
                what: "observation.state".into(),
                expected: info.state_dim(),
                found: observation.state.len(),
            });
        }
        Ok(())
    }

    /// Initial state, `u(k−1)`, compensation and reference trajectories for this sample.
    fn prepare(&mut self, observation: &Observation<'_>) -> Result<(), ControlError> {
        self.check_dimensions(observation)?;
        let ws = &mut self.ws;
        match self.settings.state_source {
            StateSource::MeasuredOutputs => ws.initial_state.copy_from_slice(observation.outputs),
            StateSource::PlantState => ws.initial_state.copy_from_slice(observation.state),
        }
        ws.previous_input
            .copy_from_slice(observation.previous_input);
        ws.compensation.fill(0.0);
        if self.settings.compensation
            && let Some(previous) = &self.previous_state
        {
            self.model
                .step(previous, observation.previous_input, &mut self.one_step);
            self.model.output(&self.one_step, &mut self.one_step_output);
            for ((e, y), y_hat) in ws
                .compensation
                .iter_mut()
                .zip(observation.outputs)
                .zip(&self.one_step_output)
            {
                let value = y - y_hat;
                *e = if value.is_finite() { value } else { 0.0 };
            }
        }
        write_references(
            &self.priorities,
            observation.outputs,
            observation.previous_input,
            observation.reference,
            ws.horizon,
            &mut ws.references,
        );
        Ok(())
    }

    /// The safest feasible input: `u(k−1)` clipped to the input bounds.
    fn safe_input(&self) -> Vec<f64> {
        self.ws
            .previous_input
            .iter()
            .zip(&self.bounds.input)
            .map(|(u, b)| b.clamp(*u))
            .collect()
    }

    /// Runs the stages with `optimiser` on the prepared workspace.
    fn solve(&mut self, optimiser: Optimiser) -> StepSolution {
        let nu = self.ws.input_dim;
        let moves = self.settings.parametrization.moves_per_input();
        self.ws.decision.fill(0.0);
        let stages = match &self.settings.input_priority {
            InputPriority::Equal => 1,
            InputPriority::Ordered(order) => order.len(),
        };
        let mut fitness = f64::NEG_INFINITY;
        let mut evaluations = 0;
        for stage in 0..stages {
            let ws = &mut self.ws;
            ws.active.clear();
            match &self.settings.input_priority {
                InputPriority::Equal => ws.active.extend(0..nu),
                InputPriority::Ordered(order) => ws.active.push(order[stage]),
            }
            ws.gene_position.clear();
            ws.gene_input.clear();
            ws.std_dev.clear();
            for &i in &ws.active {
                for j in 0..moves {
                    ws.gene_position.push(i * moves + j);
                    ws.gene_input.push((i, j));
                    ws.std_dev.push(self.settings.ga.mutation_std_dev(i));
                }
            }
            let dim = ws.gene_position.len();
            let std_dev = std::mem::take(&mut ws.std_dev);
            let mut problem = StageProblem {
                model: &*self.model,
                bounds: &self.bounds,
                parametrization: &self.settings.parametrization,
                priorities: &self.priorities,
                output_penalty: self.settings.output_penalty,
                ws,
            };
            let (best_fitness, feasible, used) = match optimiser {
                Optimiser::Genetic => {
                    let outcome = self.ga.run(&mut problem, dim, &std_dev, &mut self.rng);
                    self.best[..dim].copy_from_slice(self.ga.best());
                    (outcome.fitness, outcome.feasible, outcome.evaluations)
                }
                Optimiser::Grid { points } => {
                    grid_stage(&mut problem, points, &mut self.best[..dim])
                }
            };
            problem.ws.std_dev = std_dev;
            evaluations += used;
            if !feasible {
                return StepSolution {
                    input: self.safe_input(),
                    fitness: f64::NEG_INFINITY,
                    feasible: false,
                    evaluations,
                };
            }
            problem.set_genes(&self.best[..dim]);
            fitness = best_fitness;
        }
        let ws = &mut self.ws;
        let mut first = vec![0.0; nu];
        self.settings.parametrization.plan(
            &ws.decision,
            &ws.previous_input,
            &self.bounds,
            1,
            &mut first,
        );
        StepSolution {
            input: first,
            fitness,
            feasible: true,
            evaluations,
        }
    }
}

/// Grid search over the single gene of a stage: `points` values across the feasible move
/// interval, then two grids of [`REFINEMENT_POINTS`] around the best. Returns
/// `(fitness, feasible, evaluations)` and writes the best gene.
fn grid_stage<M: DiscreteModel + ?Sized>(
    problem: &mut StageProblem<'_, M>,
    points: usize,
    best: &mut [f64],
) -> (f64, bool, usize) {
    let Some(interval) = problem.initial_interval(0, &[]) else {
        return (f64::NEG_INFINITY, false, 0);
    };
    let mut evaluations = 0;
    let mut best_value = interval.low;
    let mut best_fitness = f64::NEG_INFINITY;
    let mut search =
        |low: f64, high: f64, n: usize, best_value: &mut f64, best_fitness: &mut f64| {
            for s in 0..n {
                let t = if n > 1 {
                    s as f64 / (n - 1) as f64
                } else {
                    0.0
                };
                let v = (low + t * (high - low)).clamp(interval.low, interval.high);
                let f = problem.fitness(&[v]).filter(|f| f.is_finite());
                evaluations += 1;
                if let Some(f) = f
                    && f > *best_fitness
                {
                    *best_fitness = f;
                    *best_value = v;
                }
            }
        };
    search(
        interval.low,
        interval.high,
        points,
        &mut best_value,
        &mut best_fitness,
    );
    let mut spacing = (interval.high - interval.low) / (points - 1).max(1) as f64;
    for _ in 0..2 {
        let centre = best_value;
        search(
            (centre - spacing).max(interval.low),
            (centre + spacing).min(interval.high),
            REFINEMENT_POINTS,
            &mut best_value,
            &mut best_fitness,
        );
        spacing *= 2.0 / (REFINEMENT_POINTS - 1) as f64;
    }
    best[0] = best_value;
    (best_fitness, best_fitness > f64::NEG_INFINITY, evaluations)
}

impl<M: DiscreteModel + ?Sized> Controller for LmgaController<M> {
    fn name(&self) -> &str {
        &self.name
    }

    fn compute(&mut self, observation: &Observation<'_>) -> Result<ControlOutput, ControlError> {
        self.prepare(observation)?;
        let grid_fitness = self
            .settings
            .grid_comparison
            .map(|points| self.solve(Optimiser::Grid { points }).fitness);
        let solution = self.solve(self.settings.optimiser);
        // Remember x̂(k) for the next compensation e(k+1) = y(k+1) − ŷ(k+1|k).
        match &mut self.previous_state {
            Some(state) => state.copy_from_slice(&self.ws.initial_state),
            None => self.previous_state = Some(self.ws.initial_state.clone()),
        }
        let status = if solution.feasible {
            ControlStatus::Solved
        } else {
            ControlStatus::NoFeasibleCandidate
        };
        let generations = match self.settings.optimiser {
            Optimiser::Genetic => self.settings.ga.generations,
            Optimiser::Grid { .. } => 0,
        };
        let mut output = ControlOutput::new(solution.input, status, generations);
        let levels_met = if solution.feasible {
            solution.fitness.floor()
        } else {
            f64::NAN
        };
        output.diagnostics = vec![
            ("fitness", solution.fitness),
            ("levels_met", levels_met),
            ("evaluations", solution.evaluations as f64),
        ];
        if let Some(f) = grid_fitness {
            output.diagnostics.push(("grid_fitness", f));
        }
        Ok(output)
    }
}
