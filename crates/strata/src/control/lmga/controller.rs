//! The LMGA / PSMGA controller: the predictive-controller shell around the GA of the
//! lexicographic chapter (SPEC A.4-A.6).

use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::evaluator::{CompiledPriorities, Scoring, StageProblem, Workspace, write_references};
use super::{InputPriority, LmgaSettings, Optimiser};
use crate::control::step_solver::{Fallback, StepContext, StepOutcome, StepSolver};
use crate::control::{ControlStatus, LEVEL_COLUMNS, PredictiveController};
use crate::error::ControlError;
use crate::estimate::{Estimator, OneStepCompensation, StateSource};
use crate::ga::{GaProblem, GeneticOptimiser};
use crate::model::DiscreteModel;
use crate::observation::Observation;
use crate::predict::{MovePlan, RecedingPlan};
use crate::problem::{ControlProblem, Interval, Objective};

/// Points of each refinement grid of [`Optimiser::Grid`].
const REFINEMENT_POINTS: usize = 101;

/// NMPC with prioritised goals solved by the GA: the LMGA when every level holds one goal, the
/// PSMGA when levels hold weighted goals (the same code; SPEC A.6). It also minimises a
/// tracking objective (fitness `1/(1 + J)`), so that one problem runs with the GA or EPSAC.
///
/// The [`PredictiveController`] shell around [`GaSolver`]. The prediction starts from the
/// [`Estimator`]'s state estimate and adds its output offset (default: the chapter's one-step
/// compensation on the measured outputs, [`OneStepCompensation`]). Hard output bounds are a
/// lethal penalty on the predictions; soft ones are not looked at (state them as range goals).
///
/// Generic over the prediction model so that a concrete model is called without dynamic
/// dispatch in the inner loop; `LmgaController` (= `LmgaController<dyn DiscreteModel>`) takes
/// any boxed model.
pub type LmgaController<M = dyn DiscreteModel> = PredictiveController<GaSolver<M>, M>;

/// The GA of one sample: per stage of inputs (all at once, or one after the other by
/// priority), the elitist GA over the decision vector of the problem's parametrisation, each
/// individual's fitness the combined fitness of the goals over the compensated prediction.
pub struct GaSolver<M: DiscreteModel + ?Sized = dyn DiscreteModel> {
    name: String,
    plan: MovePlan,
    scoring: Scoring,
    hard_outputs: Vec<(usize, Interval)>,
    settings: LmgaSettings,
    ga: GeneticOptimiser,
    rng: ChaCha8Rng,
    ws: Workspace,
    best: Vec<f64>,
    first_input: Vec<f64>,
    /// The warm start: the last applied step's decision vector, its first two planned inputs
    /// (`u(k)`, `u(k+1)`), whether they are valid, and the seed individuals of a stage.
    carry: Carry,
    info: GaInfo,
    _model: std::marker::PhantomData<fn(&M)>,
}

/// The info of one GA sample, written as the `diag.NAME` columns named below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaInfo {
    /// The best combined fitness (`fitness`; `−∞` when no candidate was feasible, NaN when
    /// not solved).
    pub fitness: f64,
    /// Priority levels completely met by the best candidate, `⌊F⌋` (`levels_met`; NaN for a
    /// tracking objective or no feasible candidate).
    pub levels_met: f64,
    /// Fitness evaluations (`evaluations`).
    pub evaluations: usize,
    /// The best fitness on the comparison grid, when one is set (`grid_fitness`).
    pub grid_fitness: Option<f64>,
}

impl GaInfo {
    fn not_solved() -> Self {
        Self {
            fitness: f64::NAN,
            levels_met: f64::NAN,
            evaluations: 0,
            grid_fitness: None,
        }
    }
}

/// What a warm-started GA carries from one step to the next (buffers sized once).
#[derive(Debug, Clone, Default)]
struct Carry {
    decision: Vec<f64>,
    planned: Vec<f64>,
    valid: bool,
    seeds: Vec<f64>,
}

impl<M: DiscreteModel + ?Sized> std::fmt::Debug for GaSolver<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GaSolver")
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

/// How one step's optimisation ended (before it is committed); the input is in
/// `first_input`.
struct StepSolution {
    fitness: f64,
    feasible: bool,
    evaluations: usize,
    generations: usize,
    out_of_time: bool,
}

impl<M: DiscreteModel + ?Sized> PredictiveController<GaSolver<M>, M> {
    /// Builds the controller for `problem`; checks the problem and the settings (errors name
    /// the field). The problem's objective is prioritised goals or tracking; its first sample
    /// must be 1 for goals (they are summed over the whole horizon).
    pub fn new(problem: ControlProblem<M>, settings: LmgaSettings) -> Result<Self, ControlError> {
        problem.validate()?;
        let info = problem.model.info().clone();
        let plan = MovePlan::for_problem(&problem);
        settings.validate(&info, plan.moves_per_input())?;
        if settings.ga.mutation_scale.is_some() {
            for (i, b) in problem.bounds.input.iter().enumerate() {
                let width = b.high - b.low;
                if !(width.is_finite() && width > 0.0) {
                    return Err(ControlError::InvalidSetting {
                        field: "mutation_scale".into(),
                        value: format!(
                            "input `{}` has bounds [{}, {}]",
                            info.inputs[i].name, b.low, b.high
                        ),
                        accepted: "finite input bounds low < high (σ = scale·(u_max − u_min)),                                    or mutation_variance"
                            .into(),
                    });
                }
            }
        }
        let (scoring, name) = match &problem.objective {
            Objective::Prioritised(priorities) => {
                if problem.horizon.first_sample != 1 {
                    return Err(ControlError::InvalidSetting {
                        field: "first_sample".into(),
                        value: problem.horizon.first_sample.to_string(),
                        accepted: "1 for prioritised goals (they look at every predicted sample)"
                            .into(),
                    });
                }
                let resolved = priorities.resolve(&info, &problem.bounds)?;
                if let Some((l, g)) = resolved.levels.iter().enumerate().find_map(|(l, level)| {
                    level.goals.iter().position(|g| g.critical).map(|g| (l, g))
                }) {
                    return Err(ControlError::invalid(
                        format!("levels[{l}].goals[{g}].critical"),
                        "true",
                        "critical = false for the genetic algorithm (its goals are ranked, not \
                         held as constraints); critical goals need kind = \"epsac\"",
                    ));
                }
                let name = if resolved.levels.iter().all(|l| l.goals.len() == 1) {
                    "lmga"
                } else {
                    "psmga"
                };
                (
                    Scoring::Prioritised(CompiledPriorities::new(&resolved)),
                    name,
                )
            }
            Objective::Tracking(tracking) => {
                (Scoring::Tracking(tracking.clone(), problem.horizon), "lmga")
            }
        };
        let hard_outputs = problem
            .bounds
            .output
            .iter()
            .enumerate()
            .filter(|(i, b)| !b.is_unbounded() && problem.output_limit(*i).is_hard())
            .map(|(i, b)| (i, *b))
            .collect();
        let decision_dim = plan.decision_dim();
        let ws = Workspace::new(
            problem.horizon.prediction,
            info.state_dim(),
            info.input_dim(),
            info.output_dim(),
            scoring.goal_count(),
            decision_dim,
        );
        let estimator: Box<dyn Estimator> =
            match OneStepCompensation::new(problem.model.clone_box(), StateSource::Outputs) {
                Ok(c) => Box::new(c),
                Err(_) => Box::new(OneStepCompensation::new(
                    problem.model.clone_box(),
                    StateSource::PlantState,
                )?),
            };
        let solver = GaSolver {
            name: name.to_string(),
            ga: GeneticOptimiser::new(settings.ga.clone()),
            rng: ChaCha8Rng::seed_from_u64(settings.ga.seed),
            plan,
            scoring,
            hard_outputs,
            ws,
            best: vec![0.0; decision_dim],
            first_input: vec![0.0; info.input_dim()],
            carry: Carry {
                decision: vec![0.0; decision_dim],
                planned: vec![0.0; 2 * info.input_dim()],
                valid: false,
                seeds: Vec::with_capacity(2 * decision_dim),
            },
            info: GaInfo::not_solved(),
            _model: std::marker::PhantomData,
            settings,
        };
        Ok(Self::from_parts(problem, solver, estimator))
    }

    /// Overrides the report name (for example `psmga`).
    pub fn with_name(mut self, name: &str) -> Self {
        self.solver_mut().name = name.to_string();
        self
    }

    /// The settings.
    pub fn settings(&self) -> &LmgaSettings {
        &self.solver().settings
    }

    /// The output offset (the feedback compensation `e(k)` by default) used at the last step.
    pub fn compensation(&self) -> &[f64] {
        &self.solver().ws.compensation
    }

    /// The exact reference: the best combined fitness over a grid of `points` values of each
    /// stage's single decision (plus two refinements), on the problem the next
    /// [`compute`](crate::control::Controller::compute) with the same observation would
    /// solve. Changes no state of the controller (its estimator included).
    pub fn grid_optimum(
        &mut self,
        observation: &Observation<'_>,
        points: usize,
    ) -> Result<GridOptimum, ControlError> {
        let mut settings = self.solver().settings.clone();
        settings.optimiser = Optimiser::Grid { points };
        settings.validate(
            self.problem().model.info(),
            self.solver().plan.moves_per_input(),
        )?;
        let saved = self.estimator().clone_box();
        let result = self.observe(observation);
        let estimator = std::mem::replace(self.estimator_mut(), saved);
        result?;
        let revision = self.revision();
        let (problem, solver) = self.problem_and_solver_mut();
        let context = Self::context(problem, estimator.as_ref(), observation, None, revision);
        solver.prepare(&context);
        let solution = solver.run_stages(problem, Optimiser::Grid { points }, None);
        if !solution.feasible {
            solver.write_safe_input(problem);
        }
        Ok(GridOptimum {
            input: solver.first_input.clone(),
            fitness: solution.fitness,
            feasible: solution.feasible,
        })
    }
}

impl<M: DiscreteModel + ?Sized> GaSolver<M> {
    /// The settings.
    pub fn settings(&self) -> &LmgaSettings {
        &self.settings
    }

    /// The info of the last sample.
    pub fn info(&self) -> &GaInfo {
        &self.info
    }

    /// `x̂(k)`, the output offset, `u(k−1)` and the reference trajectories of this sample
    /// into the workspace.
    fn prepare(&mut self, context: &StepContext<'_, M>) {
        let observation = context.observation;
        let ws = &mut self.ws;
        ws.initial_state.copy_from_slice(context.state);
        ws.compensation.copy_from_slice(context.offset);
        ws.previous_input
            .copy_from_slice(observation.previous_input);
        for (i, r) in ws.tracking_reference.iter_mut().enumerate() {
            *r = observation.reference.get(i).copied().unwrap_or(f64::NAN);
        }
        write_references(
            &self.scoring,
            observation.outputs,
            observation.previous_input,
            observation.reference,
            ws.horizon,
            &mut ws.references,
        );
    }

    /// Writes the safe input (`u(k−1)` projected onto the `u` and `Δu` bounds).
    fn write_safe_input(&mut self, problem: &ControlProblem<M>) {
        problem.bounds.project(
            &self.ws.previous_input,
            &self.ws.previous_input,
            &mut self.first_input,
        );
    }

    /// Runs the stages with `optimiser` on the prepared workspace; the input goes to
    /// `first_input`.
    fn run_stages(
        &mut self,
        problem: &ControlProblem<M>,
        optimiser: Optimiser,
        deadline: Option<Instant>,
    ) -> StepSolution {
        let nu = self.ws.input_dim;
        let moves = self.plan.moves_per_input();
        self.ws.decision.fill(0.0);
        let stages = match &self.settings.input_priority {
            InputPriority::Equal => 1,
            InputPriority::Ordered(order) => order.len(),
        };
        let mut solution = StepSolution {
            fitness: f64::NEG_INFINITY,
            feasible: false,
            evaluations: 0,
            generations: 0,
            out_of_time: false,
        };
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
                    let b = problem.bounds.input[i];
                    ws.std_dev.push(
                        self.settings
                            .ga
                            .mutation_std_dev_for_range(i, b.high - b.low),
                    );
                }
            }
            let dim = ws.gene_position.len();
            self.carry.seeds.clear();
            if self.settings.ga.warm_start {
                self.carry.seed_stage(&ws.gene_input, moves, nu);
            }
            let std_dev = std::mem::take(&mut ws.std_dev);
            let mut stage_problem = StageProblem {
                model: &*problem.model,
                bounds: &problem.bounds,
                plan: &self.plan,
                scoring: &self.scoring,
                hard_outputs: &self.hard_outputs,
                ws,
            };
            let (best_fitness, feasible, used) = match optimiser {
                Optimiser::Genetic => {
                    let outcome = self.ga.run_seeded_until(
                        &mut stage_problem,
                        dim,
                        &std_dev,
                        &mut self.rng,
                        deadline,
                        &self.carry.seeds,
                    );
                    self.best[..dim].copy_from_slice(self.ga.best());
                    solution.generations = solution.generations.max(outcome.generations);
                    solution.out_of_time |= outcome.out_of_time;
                    (outcome.fitness, outcome.feasible, outcome.evaluations)
                }
                Optimiser::Grid { points } => {
                    grid_stage(&mut stage_problem, points, &mut self.best[..dim])
                }
            };
            stage_problem.ws.std_dev = std_dev;
            solution.evaluations += used;
            if !feasible {
                solution.fitness = f64::NEG_INFINITY;
                solution.feasible = false;
                self.carry.valid = false;
                return solution;
            }
            stage_problem.set_genes(&self.best[..dim]);
            solution.fitness = best_fitness;
        }
        solution.feasible = true;
        let ws = &mut self.ws;
        self.plan.plan(
            &ws.decision,
            &ws.previous_input,
            &problem.bounds,
            1,
            &mut self.first_input,
        );
        if self.settings.ga.warm_start {
            self.carry.decision.copy_from_slice(&ws.decision);
            self.plan.plan(
                &ws.decision,
                &ws.previous_input,
                &problem.bounds,
                2.min(ws.horizon),
                &mut self.carry.planned,
            );
            self.carry.valid = ws.horizon >= 2;
        }
        solution
    }
}

impl Carry {
    /// Writes the seeds of a stage whose genes are `genes` (input, move): "hold" (every move
    /// 0) and, when the previous step left a plan, that plan shifted by one sample — with
    /// several moves per input the moves shift down one place and the last becomes 0; with one
    /// move (stair-like control) it becomes the plan's next move `u(k+1) − u(k)` (β·Δu unless
    /// a bound clipped it).
    fn seed_stage(&mut self, genes: &[(usize, usize)], moves: usize, nu: usize) {
        self.seeds.extend(genes.iter().map(|_| 0.0));
        if !self.valid {
            return;
        }
        for &(i, j) in genes {
            let shifted = if moves > 1 {
                if j + 1 < moves {
                    self.decision[i * moves + j + 1]
                } else {
                    0.0
                }
            } else {
                self.planned[nu + i] - self.planned[i]
            };
            self.seeds.push(shifted);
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

impl<M: DiscreteModel + ?Sized> StepSolver<M> for GaSolver<M> {
    fn name(&self) -> &str {
        &self.name
    }

    fn time_budget(&self) -> Option<Duration> {
        self.settings.max_duration
    }

    fn fallback(&self) -> Fallback {
        Fallback::Hold
    }

    fn skip(&mut self) {
        self.info = GaInfo::not_solved();
    }

    fn write_info(&self, diagnostics: &mut Vec<(&'static str, f64)>) {
        diagnostics.extend_from_slice(&[
            ("fitness", self.info.fitness),
            ("levels_met", self.info.levels_met),
            ("evaluations", self.info.evaluations as f64),
        ]);
        if let Some(f) = self.info.grid_fitness {
            diagnostics.push(("grid_fitness", f));
        }
        if let Scoring::Prioritised(priorities) = &self.scoring {
            write_level_account(self.info.fitness, priorities.levels.len(), diagnostics);
        }
    }

    fn solve(&mut self, context: &StepContext<'_, M>, receding: &mut RecedingPlan) -> StepOutcome {
        let problem = context.problem;
        self.prepare(context);
        let grid_fitness = self.settings.grid_comparison.map(|points| {
            self.run_stages(problem, Optimiser::Grid { points }, None)
                .fitness
        });
        let solution = self.run_stages(problem, self.settings.optimiser, context.deadline);
        let status = if !solution.feasible {
            ControlStatus::NoFeasibleCandidate
        } else if solution.out_of_time {
            ControlStatus::OutOfTime
        } else {
            ControlStatus::Solved
        };
        let levels_met = match (&self.scoring, solution.feasible) {
            (Scoring::Prioritised(_), true) => solution.fitness.floor(),
            _ => f64::NAN,
        };
        self.info = GaInfo {
            fitness: solution.fitness,
            levels_met,
            evaluations: solution.evaluations,
            grid_fitness,
        };
        let m = self.first_input.len();
        if solution.feasible {
            receding.plan[..m].copy_from_slice(&self.first_input);
        }
        StepOutcome {
            status,
            iterations: solution.generations,
            usable: solution.feasible,
        }
    }
}

/// The account of the priority levels as the GA sees them, from the best combined fitness
/// `F = q + F_{q+1}` (the first `q` levels met): levels `1..=q` met with violation 0, level
/// `q + 1` not met with violation `1/F_{q+1} − 1` (its `J_G` under the weighted-objective
/// rule), and the levels below it not looked at (violation NaN: no account), as the
/// `diag.level.N.violation` / `.met` columns of the exact controllers. Nothing is known of a
/// step without a feasible candidate (all NaN).
fn write_level_account(fitness: f64, levels: usize, diagnostics: &mut Vec<(&'static str, f64)>) {
    let known = fitness.is_finite() && fitness >= 0.0;
    // The whole part of F counts the met levels (F is at most the number of levels).
    let met_levels = if known { fitness.floor() as usize } else { 0 };
    for (l, &(violation, met)) in LEVEL_COLUMNS.iter().enumerate().take(levels) {
        let (v, m) = if !known {
            (f64::NAN, 0.0)
        } else if l < met_levels {
            (0.0, 1.0)
        } else if l == met_levels {
            (1.0 / (fitness - met_levels as f64) - 1.0, 0.0)
        } else {
            (f64::NAN, 0.0)
        };
        diagnostics.push((violation, v));
        diagnostics.push((met, m));
    }
}
