//! Prioritised goals for the gradient controllers (EPSAC and NMPC): in each iteration the
//! goals' residuals are linearised through the prediction layer (`Y = Ȳ + G·U` for outputs,
//! the move plan's level weights for inputs) and the lexicographic QP of
//! [`LexicographicSolver`] replaces the tracking QP; the goals' nonlinear level costs give the
//! line search of NMPC its lexicographic merit. The plan may be a control horizon or the GA's
//! stair-like plan (one move per input, eq. (9)).

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use crate::control::Observation;
use crate::error::ControlError;
use crate::parametrize::Parametrization;
use crate::predict::{MovePlan, PredictionDims};
use crate::problem::{
    Bounds, ControlProblem, Goal, GoalSignal, InLevelRule, OutputLimit, Priorities, ResidualBand,
};
use crate::solve::qp::QpSolver;
use crate::solve::{
    LevelOutcome, LevelSolver, LexicographicProblem, LexicographicSolver, PriorityTolerance,
};

/// Levels reported as `diag.level.N.violation` / `diag.level.N.met` columns (the first ones;
/// a problem with more levels is solved in full, its deeper levels are not reported).
pub const REPORTED_LEVELS: usize = 12;

/// The `(violation, met)` column names of levels 1..=[`REPORTED_LEVELS`].
pub(crate) const LEVEL_COLUMNS: [(&str, &str); REPORTED_LEVELS] = [
    ("level.1.violation", "level.1.met"),
    ("level.2.violation", "level.2.met"),
    ("level.3.violation", "level.3.met"),
    ("level.4.violation", "level.4.met"),
    ("level.5.violation", "level.5.met"),
    ("level.6.violation", "level.6.met"),
    ("level.7.violation", "level.7.met"),
    ("level.8.violation", "level.8.met"),
    ("level.9.violation", "level.9.met"),
    ("level.10.violation", "level.10.met"),
    ("level.11.violation", "level.11.met"),
    ("level.12.violation", "level.12.met"),
];

/// One goal as the gradient controllers use it.
#[derive(Debug, Clone)]
struct LevelGoal {
    goal: Goal,
    level: usize,
    weight: f64,
    critical: bool,
}

/// The prioritised objective of a gradient controller (EPSAC, NMPC) and its buffers.
#[derive(Debug, Clone)]
pub struct PriorityLevels {
    goals: Vec<LevelGoal>,
    levels: usize,
    /// Outputs with a hard limit and a finite bound (hard rows of every level).
    hard_outputs: Vec<usize>,
    /// Reference trajectories of the goals, `[g·N2 + j]`.
    references: Vec<f64>,
    bands: Vec<Vec<ResidualBand>>,
    pub(crate) problem: LexicographicProblem,
    pub(crate) solver: LexicographicSolver,
    /// The account of the last sample, per level.
    pub(crate) outcomes: Vec<LevelOutcome>,
}

impl PriorityLevels {
    /// The prioritised objective of `priorities` (resolved against the bounds) for a plan of
    /// `dims`. The PSMGA's in-level rule must be the weighted objective (`Σ ω^γ·J_i` is a sum
    /// of squares; the weighted mean of fitnesses is not).
    pub fn new(
        priorities: &Priorities,
        limits: &[OutputLimit],
        bounds: &Bounds,
        dims: PredictionDims,
        tolerance: PriorityTolerance,
        method: LevelSolver,
    ) -> Result<Self, ControlError> {
        if priorities.rule != InLevelRule::WeightedObjective
            && priorities.levels.iter().any(|l| l.goals.len() > 1)
        {
            return Err(ControlError::invalid(
                "in_level_rule",
                priorities.rule.name(),
                "weighted_objective for EPSAC (it minimises Σ ω^γ·J_i in a level; the \
                 weighted mean of fitnesses has no least-squares form)",
            ));
        }
        if dims.n1 != 1 {
            return Err(ControlError::invalid(
                "first_sample",
                dims.n1,
                "1 for prioritised goals (they look at every predicted sample)",
            ));
        }
        let mut goals = Vec::new();
        for (l, level) in priorities.levels.iter().enumerate() {
            let single = level.goals.len() == 1;
            for g in &level.goals {
                let weight = if single {
                    1.0
                } else if (priorities.weight_exponent - 1.0).abs() < f64::EPSILON {
                    g.weight
                } else {
                    g.weight.powf(priorities.weight_exponent)
                };
                goals.push(LevelGoal {
                    goal: g.goal.clone(),
                    level: l,
                    weight,
                    critical: g.critical,
                });
            }
        }
        let hard_outputs = (0..dims.p)
            .filter(|i| {
                limits.get(*i).is_some_and(OutputLimit::is_hard)
                    && !bounds.output[*i].is_unbounded()
            })
            .collect();
        let levels = priorities.levels.len();
        Ok(Self {
            references: vec![0.0; goals.len() * dims.n2],
            bands: vec![Vec::with_capacity(dims.n2); goals.len()],
            goals,
            levels,
            hard_outputs,
            problem: LexicographicProblem::new(dims.cols(), levels),
            solver: LexicographicSolver::new(tolerance).with_level_solver(method),
            outcomes: Vec::with_capacity(levels),
        })
    }

    /// The size `(variables, rows)` of the largest level QP with `dims` and `bounds`.
    pub fn largest(&self, dims: PredictionDims, bounds: &Bounds) -> (usize, usize) {
        let terms = self.goals.len() * dims.n2;
        let hard = (0..dims.m)
            .map(|l| {
                usize::from(!bounds.input[l].is_unbounded())
                    + usize::from(!bounds.input_rate[l].is_unbounded())
            })
            .sum::<usize>()
            * dims.n2
            + self.hard_outputs.len() * dims.n2;
        (dims.cols() + terms, hard + 3 * terms + self.levels)
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.levels
    }

    /// The account of the last sample, per level (empty before the first solve).
    pub fn outcomes(&self) -> &[LevelOutcome] {
        &self.outcomes
    }

    /// The prioritised objective of `priorities` as a controller holds it, with `qp`'s buffers
    /// reserved for its largest level QP (none without priorities).
    pub(crate) fn boxed(
        priorities: Option<&Priorities>,
        limits: &[OutputLimit],
        bounds: &Bounds,
        dims: PredictionDims,
        tolerance: PriorityTolerance,
        method: LevelSolver,
        qp: &mut QpSolver,
    ) -> Result<Option<Box<Self>>, ControlError> {
        let Some(priorities) = priorities else {
            return Ok(None);
        };
        let levels = Self::new(priorities, limits, bounds, dims, tolerance, method)?;
        let (variables, rows) = levels.largest(dims, bounds);
        qp.reserve(variables, rows);
        Ok(Some(Box::new(levels)))
    }

    /// The start of a sample: the account cleared, a shifted stair-like `plan` put back into
    /// the GA's decision space ([`rebase_stair`]), and the goals' reference trajectories and
    /// bands of the sample ([`start_sample`](Self::start_sample)).
    pub(crate) fn begin_sample(
        &mut self,
        problem: &ControlProblem,
        move_plan: &MovePlan,
        observation: &Observation<'_>,
        plan: &mut [f64],
    ) {
        self.outcomes.clear();
        if let Parametrization::StairLike(_) = problem.parametrization {
            rebase_stair(plan, move_plan, &problem.bounds, observation.previous_input);
        }
        let n2 = plan.len() / observation.previous_input.len().max(1);
        self.start_sample(
            observation.outputs,
            observation.reference,
            observation.previous_input,
            n2,
        );
    }

    /// The goals' reference trajectories and bands of the sample: `w(k) = y(k)` (or `u(k−1)`
    /// for input goals), as the GA.
    pub(crate) fn start_sample(
        &mut self,
        measured: &[f64],
        reference: &[f64],
        previous_input: &[f64],
        n2: usize,
    ) {
        for (g, lg) in self.goals.iter().enumerate() {
            let (current, r) = match lg.goal.signal {
                GoalSignal::Output(i) => {
                    (measured[i], reference.get(i).copied().unwrap_or(f64::NAN))
                }
                GoalSignal::Input(i) => (previous_input[i], f64::NAN),
            };
            let w = &mut self.references[g * n2..(g + 1) * n2];
            lg.goal.reference_trajectory(current, r, w);
            lg.goal.residual_bands(w, n2, &mut self.bands[g]);
        }
    }

    /// The lexicographic problem of one iteration about the base plan: `g` is `G` in input
    /// units, `scales` the decision scales (`x = D⁻¹·U`).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn assemble(
        &mut self,
        move_plan: &MovePlan,
        dims: PredictionDims,
        bounds: &Bounds,
        scales: &[f64],
        plan: &[f64],
        outputs: &[f64],
        offset: &[f64],
        g: &[f64],
        previous_input: &[f64],
    ) {
        let (m, p, n2, moves, cols) = (dims.m, dims.p, dims.n2, dims.moves, dims.cols());
        let problem = &mut self.problem;
        problem.clear(cols, self.levels);
        // Hard rows: u and Δu at every sample, through the level weights.
        for l in 0..m {
            let b = bounds.input[l];
            if !b.is_unbounded() {
                for k in 0..n2 {
                    let base = plan[k * m + l];
                    let row = problem.push_hard_row(b.low - base, b.high - base);
                    let mut any = false;
                    for q in 0..moves {
                        let w = move_plan.level_weight(l, k, q) * scales[l];
                        row[q * m + l] = w;
                        any |= w != 0.0;
                    }
                    if !any {
                        problem.pop_hard_row();
                    }
                }
            }
            let rate = bounds.input_rate[l];
            if !rate.is_unbounded() {
                for k in 0..n2 {
                    let before = if k == 0 {
                        previous_input[l]
                    } else {
                        plan[(k - 1) * m + l]
                    };
                    let base = plan[k * m + l] - before;
                    let row = problem.push_hard_row(rate.low - base, rate.high - base);
                    let mut any = false;
                    for q in 0..moves {
                        let mut w = move_plan.level_weight(l, k, q);
                        if k > 0 {
                            w -= move_plan.level_weight(l, k - 1, q);
                        }
                        row[q * m + l] = w * scales[l];
                        any |= w != 0.0;
                    }
                    if !any {
                        problem.pop_hard_row();
                    }
                }
            }
        }
        // Hard output limits: rows on the linearised outputs.
        for &i in &self.hard_outputs {
            let b = bounds.output[i];
            for k in 1..=n2 {
                let r = (k - 1) * p + i;
                let predicted = outputs[r] + offset[i];
                let row = problem.push_hard_row(b.low - predicted, b.high - predicted);
                for c in 0..cols {
                    row[c] = g[r * cols + c] * scales[c % m];
                }
            }
        }
        // The goals' terms.
        for (gi, lg) in self.goals.iter().enumerate() {
            let order = lg.goal.residual_order();
            for band in &self.bands[gi] {
                let j = band.sample;
                match lg.goal.signal {
                    GoalSignal::Output(i) => {
                        let r = j * p + i;
                        let constant = outputs[r] + offset[i];
                        let row = problem.push_term(
                            lg.level,
                            constant,
                            *band,
                            lg.weight,
                            order,
                            lg.critical,
                        );
                        for c in 0..cols {
                            row[c] = g[r * cols + c] * scales[c % m];
                        }
                    }
                    GoalSignal::Input(i) => {
                        let constant = plan[j * m + i];
                        let row = problem.push_term(
                            lg.level,
                            constant,
                            *band,
                            lg.weight,
                            order,
                            lg.critical,
                        );
                        for q in 0..moves {
                            row[q * m + i] = move_plan.level_weight(i, j, q) * scales[i];
                        }
                    }
                }
            }
        }
    }

    /// The nonlinear costs of a plan, for a lexicographic comparison of two plans: `costs[0]`
    /// the violation of what must hold (the critical goals' costs and the squared excess of
    /// the hard output limits), `costs[1 + l]` the objective `J` of level `l` (`Σ ω·cost(r)`
    /// over its goals, as the level QP weighs them), from the rollout's `outputs` (plus the
    /// estimator's `offset`) and the `plan`. `costs` has [`levels`](Self::levels)` + 1`
    /// entries.
    pub(crate) fn costs(
        &self,
        dims: PredictionDims,
        bounds: &Bounds,
        outputs: &[f64],
        offset: &[f64],
        plan: &[f64],
        costs: &mut [f64],
    ) {
        let (m, p) = (dims.m, dims.p);
        costs.fill(0.0);
        for &i in &self.hard_outputs {
            let b = bounds.output[i];
            for k in 0..dims.n2 {
                let v = outputs[k * p + i] + offset[i];
                let excess = (v - b.high).max(0.0) + (b.low - v).max(0.0);
                costs[0] += excess * excess;
            }
        }
        for (gi, lg) in self.goals.iter().enumerate() {
            let order = lg.goal.residual_order();
            let slot = if lg.critical { 0 } else { 1 + lg.level };
            for band in &self.bands[gi] {
                let j = band.sample;
                let value = match lg.goal.signal {
                    GoalSignal::Output(i) => outputs[j * p + i] + offset[i],
                    GoalSignal::Input(i) => plan[j * m + i],
                };
                costs[slot] += lg.weight * order.cost(band.residual(value));
            }
        }
    }

    /// Appends the account columns (NaN and 0 before a solve).
    pub(crate) fn write(&self, diagnostics: &mut Vec<(&'static str, f64)>) {
        for (l, &(violation, met)) in LEVEL_COLUMNS.iter().enumerate().take(self.levels) {
            let outcome = self.outcomes.get(l);
            diagnostics.push((violation, outcome.map_or(f64::NAN, |o| o.violation)));
            diagnostics.push((met, outcome.map_or(0.0, |o| f64::from(u8::from(o.met)))));
        }
    }
}

/// The level-form step `u(t+k) += Σ_q w_lq(k)·s_l·x_{q·m+l}` of every sample, each input
/// clipped to its bounds (the first sample to the inputs reachable from `u(t−1)`).
pub(crate) fn step_plan(
    plan: &mut [f64],
    move_plan: &MovePlan,
    bounds: &Bounds,
    previous_input: &[f64],
    x: &[f64],
    scales: &[f64],
) {
    let m = previous_input.len();
    let moves = move_plan.moves_per_input();
    for k in 0..plan.len() / m {
        for l in 0..m {
            let bound = if k == 0 {
                bounds.feasible_input(l, previous_input[l])
            } else {
                bounds.input[l]
            };
            let mut delta = 0.0;
            for q in 0..moves {
                delta += move_plan.level_weight(l, k, q) * x[q * m + l];
            }
            let v = &mut plan[k * m + l];
            *v = bound.clamp(*v + delta * scales[l]);
        }
    }
}

/// Puts a shifted stair-like plan back into the GA's decision space: `u(t+k) = u(t−1) +
/// (Σ_{j≤k} β^j)·Δ` with `Δ = u(t) − u(t−1)` of the shifted plan (eq. (9)), within the `Δu`
/// bounds: where the applied `u(t−1)` was not the last answer (an operator, a clipping
/// actuator, a shadow run beside the controller in charge), the shifted plan's first move may
/// exceed them, and the plan would then start outside the reachable inputs.
pub(crate) fn rebase_stair(
    plan: &mut [f64],
    move_plan: &MovePlan,
    bounds: &Bounds,
    previous_input: &[f64],
) {
    let m = previous_input.len();
    for l in 0..m {
        let delta = bounds.input_rate[l].clamp(plan[l] - previous_input[l]);
        for k in 0..plan.len() / m {
            let v = previous_input[l] + move_plan.level_weight(l, k, 0) * delta;
            plan[k * m + l] = bounds.input[l].clamp(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bounds::Interval;
    use crate::parametrize::StairLike;
    use crate::problem::Horizon;

    /// Where the applied `u(t−1)` was not the last answer, the shifted stair-like plan's first
    /// move can exceed the `Δu` bounds: the plan is rebuilt with the largest move allowed, so
    /// that it starts at a reachable input and keeps the stair's shape from there.
    #[test]
    fn a_rebased_stair_starts_at_a_reachable_input() {
        let bounds = Bounds {
            input: vec![Interval {
                low: 20.0,
                high: 80.0,
            }],
            input_rate: vec![Interval {
                low: -5.0,
                high: 5.0,
            }],
            output: vec![],
        };
        let move_plan = MovePlan::new(
            &Parametrization::StairLike(StairLike::default()),
            &Horizon::new(20, 1),
            1,
        );
        // The controller's own plan shifted (it answered 44.9); the plant got 37.0.
        let mut plan: Vec<f64> = (0..20).map(|k| 49.0 + 0.5 * k as f64).collect();
        rebase_stair(&mut plan, &move_plan, &bounds, &[37.0]);
        assert!((plan[0] - 42.0).abs() < 1e-12, "{}", plan[0]);
        let mut sum = 0.0;
        for (k, u) in plan.iter().enumerate() {
            sum += 0.85f64.powi(k as i32);
            let expected = (37.0 + 5.0 * sum).min(80.0);
            assert!((u - expected).abs() < 1e-12, "u({k}) = {u}, not {expected}");
        }
        // A first move inside the bounds is kept as it is.
        let mut inside: Vec<f64> = vec![40.0; 20];
        rebase_stair(&mut inside, &move_plan, &bounds, &[37.0]);
        assert!((inside[0] - 40.0).abs() < 1e-12, "{}", inside[0]);
    }
}
