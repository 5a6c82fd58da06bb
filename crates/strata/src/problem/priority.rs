//! Priority structure of a multi-objective problem: an ordered list of levels, each holding
//! one or more weighted goals. One goal per level is the lexicographic (completely stratified)
//! problem of the LMGA; several goals in a level are the partially stratified problem of the
//! PSMGA. The combined fitness is [`combined_fitness`] over the levels' fitnesses, each from
//! [`level_fitness`].

use super::{Bounds, ExtremumSense, Goal, GoalKind, GoalSignal, fitness};
use crate::error::ControlError;
use crate::model::ModelInfo;

/// A goal with its weight `ω_i` inside its level.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedGoal {
    /// The goal.
    pub goal: Goal,
    /// Weight `ω_i ≥ 0` inside the level (irrelevant when the level has one goal).
    pub weight: f64,
    /// A critical goal is a hard constraint for the exact (lexicographic) solvers: its
    /// residuals must be zero, and a plan that cannot meet it is refused with an infeasible
    /// status instead of relaxed. A setpoint goal can be critical only with a tolerance > 0.
    pub critical: bool,
}

/// One priority level `G_l`.
#[derive(Debug, Clone, PartialEq)]
pub struct PriorityLevel {
    /// The level's goals.
    pub goals: Vec<WeightedGoal>,
}

/// How the goals of one level are combined into the level's fitness `F_G`.
///
/// The chapter's Section 3, where the PSMGA's rule is defined, is missing from the source; see
/// the project specification, section A.6, and `docs/goals-and-priorities.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InLevelRule {
    /// `J_G = Σ_i ω_i^γ·J_i`, `F_G = 1/(1 + J_G)` (the specification's default, γ = 1).
    #[default]
    WeightedObjective,
    /// `F_G = Σ_i ω_i^γ·F_i / Σ_i ω_i^γ`, a weighted mean of the goals' fitnesses.
    WeightedFitness,
}

impl InLevelRule {
    /// Name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Self::WeightedObjective => "weighted_objective",
            Self::WeightedFitness => "weighted_fitness",
        }
    }

    /// Parses a scenario-file name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::WeightedObjective, Self::WeightedFitness]
            .into_iter()
            .find(|r| r.name() == name)
    }
}

/// Whether a fitness value means "completely met" (`F = 1` exactly, `J = 0` up to the
/// resolution of `1/(1 + J)` in double precision).
#[inline]
pub fn is_met(fitness: f64) -> bool {
    fitness >= 1.0
}

/// Combined fitness of the LMGA (and, across levels, of the PSMGA), SPEC A.6: with level
/// fitnesses `F_1, F_2, …` in priority order, `c_1 = 1`, `c_{l+1} = c_l·[F_l = 1]`,
/// `F = Σ_l c_l·F_l`. When the first `q` levels are met, `F ∈ (q, q+1]` and individuals in that
/// band are ranked by `F_{q+1}`.
///
/// The iterator is consumed lazily: levels below the first unmet one are never evaluated, so
/// a lazy `map` over the levels computes only what the ranking needs.
#[inline]
pub fn combined_fitness(level_fitness: impl IntoIterator<Item = f64>) -> f64 {
    let mut total = 0.0;
    for f in level_fitness {
        total += f;
        if !is_met(f) {
            break;
        }
    }
    total
}

/// Fitness `F_G` of one level from its goals' `(weight ω_i, objective J_i)` pairs under `rule`
/// with weight exponent `γ` (weights enter as `ω_i^γ`). A single goal gives `1/(1 + J)` under
/// every rule.
#[inline]
pub fn level_fitness(
    rule: InLevelRule,
    weight_exponent: f64,
    goals: impl IntoIterator<Item = (f64, f64)>,
) -> f64 {
    let scaled = |w: f64| {
        if (weight_exponent - 1.0).abs() < f64::EPSILON {
            w
        } else {
            w.powf(weight_exponent)
        }
    };
    match rule {
        InLevelRule::WeightedObjective => {
            let mut total = 0.0;
            let mut count = 0usize;
            let mut single = 0.0;
            for (w, j) in goals {
                total += scaled(w) * j;
                single = j;
                count += 1;
            }
            if count == 1 {
                fitness(single)
            } else {
                fitness(total)
            }
        }
        InLevelRule::WeightedFitness => {
            let (mut num, mut den) = (0.0, 0.0);
            let mut count = 0usize;
            let mut single = 0.0;
            for (w, j) in goals {
                let f = fitness(j);
                num += scaled(w) * f;
                den += scaled(w);
                single = f;
                count += 1;
            }
            if count == 1 {
                single
            } else if den > 0.0 {
                // A met level must give exactly 1 (all F_i = 1): num/den can round below 1.
                if num >= den { 1.0 } else { num / den }
            } else {
                1.0
            }
        }
    }
}

/// An ordered list of priority levels and the in-level rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Priorities {
    /// Levels, highest priority first.
    pub levels: Vec<PriorityLevel>,
    /// How goals inside one level are combined.
    pub rule: InLevelRule,
    /// Exponent `γ` applied to the in-level weights (`ω^γ`; 1 = the weights as written).
    pub weight_exponent: f64,
}

impl Priorities {
    /// A lexicographic problem: one goal per level, in the order given.
    pub fn lexicographic(goals: Vec<Goal>) -> Self {
        Self {
            levels: goals
                .into_iter()
                .map(|goal| PriorityLevel {
                    goals: vec![WeightedGoal {
                        goal,
                        weight: 1.0,
                        critical: false,
                    }],
                })
                .collect(),
            rule: InLevelRule::default(),
            weight_exponent: 1.0,
        }
    }

    /// Adds a level of weighted goals below the existing ones.
    pub fn then_level(mut self, goals: Vec<(Goal, f64)>) -> Self {
        self.levels.push(PriorityLevel {
            goals: goals
                .into_iter()
                .map(|(goal, weight)| WeightedGoal {
                    goal,
                    weight,
                    critical: false,
                })
                .collect(),
        });
        self
    }

    /// All goals in priority order.
    pub fn goals(&self) -> impl Iterator<Item = &Goal> {
        self.levels
            .iter()
            .flat_map(|l| l.goals.iter().map(|g| &g.goal))
    }

    /// Checks every goal and weight against the model and returns a copy in which extremum
    /// goals without a threshold take the signal's bound (lower when minimising, upper when
    /// maximising). Errors name the field (`levels[l].goals[g].…`) and what is accepted.
    pub fn resolve(&self, info: &ModelInfo, bounds: &Bounds) -> Result<Self, ControlError> {
        if self.levels.is_empty() {
            return Err(ControlError::invalid(
                "levels",
                "[]",
                "at least one priority level",
            ));
        }
        if !(self.weight_exponent.is_finite() && self.weight_exponent > 0.0) {
            return Err(ControlError::invalid(
                "weight_exponent",
                self.weight_exponent.to_string(),
                "a finite number > 0",
            ));
        }
        let mut resolved = self.clone();
        for (l, level) in resolved.levels.iter_mut().enumerate() {
            if level.goals.is_empty() {
                return Err(ControlError::invalid(
                    format!("levels[{l}].goals"),
                    "[]",
                    "at least one goal per level",
                ));
            }
            let mut weight_sum = 0.0;
            for (g, weighted) in level.goals.iter_mut().enumerate() {
                let field = format!("levels[{l}].goals[{g}]");
                if !(weighted.weight.is_finite() && weighted.weight >= 0.0) {
                    return Err(ControlError::invalid(
                        format!("{field}.weight"),
                        weighted.weight.to_string(),
                        "a finite number ≥ 0",
                    ));
                }
                weight_sum += weighted.weight;
                resolve_goal(&mut weighted.goal, &field, info, bounds)?;
                if weighted.critical
                    && let GoalKind::Setpoint { tolerance: 0.0, .. } = weighted.goal.kind
                {
                    return Err(ControlError::invalid(
                        format!("{field}.critical"),
                        "true on a setpoint goal without tolerance",
                        "critical = true on a range or extremum goal, or on a setpoint goal \
                         with a tolerance > 0 (an exact reference trajectory cannot be held \
                         as a hard constraint)",
                    ));
                }
            }
            if level.goals.len() > 1 && weight_sum <= 0.0 {
                return Err(ControlError::invalid(
                    format!("levels[{l}].goals[..].weight"),
                    "all 0",
                    "at least one weight > 0 in a level",
                ));
            }
        }
        Ok(resolved)
    }
}

fn resolve_goal(
    goal: &mut Goal,
    field: &str,
    info: &ModelInfo,
    bounds: &Bounds,
) -> Result<(), ControlError> {
    let (signal_bound, name) = match goal.signal {
        GoalSignal::Output(i) => {
            if i >= info.output_dim() {
                return Err(ControlError::invalid(
                    format!("{field}.output"),
                    i.to_string(),
                    format!("an output of the model: {}", names(&info.outputs)),
                ));
            }
            (bounds.output.get(i).copied(), &info.outputs[i].name)
        }
        GoalSignal::Input(i) => {
            if i >= info.input_dim() {
                return Err(ControlError::invalid(
                    format!("{field}.input"),
                    i.to_string(),
                    format!("an input of the model: {}", names(&info.inputs)),
                ));
            }
            (bounds.input.get(i).copied(), &info.inputs[i].name)
        }
    };
    match &mut goal.kind {
        GoalKind::Range(band) => {
            if band.low.is_nan() || band.high.is_nan() || band.low > band.high {
                return Err(ControlError::invalid(
                    format!("{field}.range"),
                    format!("[{}, {}]", band.low, band.high),
                    "[low, high] with low ≤ high (numbers or ±inf)",
                ));
            }
        }
        GoalKind::Setpoint {
            setpoint,
            smoothing,
            tolerance,
        } => {
            if !(tolerance.is_finite() && *tolerance >= 0.0) {
                return Err(ControlError::invalid(
                    format!("{field}.tolerance"),
                    tolerance.to_string(),
                    "a finite tolerance ≥ 0 in the signal's units (0: met only exactly)",
                ));
            }
            if !(*smoothing >= 0.0 && *smoothing < 1.0) {
                return Err(ControlError::invalid(
                    format!("{field}.smoothing"),
                    smoothing.to_string(),
                    "α in [0, 1)",
                ));
            }
            if let super::Setpoint::Fixed(v) = setpoint
                && !v.is_finite()
            {
                return Err(ControlError::invalid(
                    format!("{field}.setpoint"),
                    v.to_string(),
                    "a finite number",
                ));
            }
            if matches!(setpoint, super::Setpoint::FollowReference)
                && matches!(goal.signal, GoalSignal::Input(_))
            {
                return Err(ControlError::invalid(
                    format!("{field}.setpoint"),
                    "\"reference\"",
                    "a number (inputs have no closed-loop reference)",
                ));
            }
        }
        GoalKind::Extremum { sense, threshold } => match threshold {
            Some(t) if !t.is_finite() => {
                return Err(ControlError::invalid(
                    format!("{field}.threshold"),
                    t.to_string(),
                    "a finite number",
                ));
            }
            Some(_) => {}
            None => {
                let bound = signal_bound.map(|b| match sense {
                    ExtremumSense::Minimize => b.low,
                    ExtremumSense::Maximize => b.high,
                });
                match bound {
                    Some(b) if b.is_finite() => *threshold = Some(b),
                    _ => {
                        return Err(ControlError::invalid(
                            format!("{field}.threshold"),
                            "none",
                            format!("a threshold, or a finite bound on `{name}` to use instead"),
                        ));
                    }
                }
            }
        },
    }
    Ok(())
}

fn names(signals: &[crate::model::Signal]) -> String {
    signals
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plants::PlantKind;

    #[test]
    fn combined_fitness_gates_on_met_levels() {
        assert!((combined_fitness([0.5, 0.9, 0.1]) - 0.5).abs() < 1e-15);
        assert!((combined_fitness([1.0, 0.9, 0.1]) - 1.9).abs() < 1e-15);
        assert!((combined_fitness([1.0, 1.0, 0.25]) - 2.25).abs() < 1e-15);
        assert!((combined_fitness([1.0, 1.0, 1.0]) - 3.0).abs() < 1e-15);
        // Any individual meeting one more level ranks above every one that does not.
        assert!(combined_fitness([1.0, 1e-9]) > combined_fitness([0.999_999, 1.0]));
    }

    #[test]
    fn combined_fitness_does_not_evaluate_levels_below_an_unmet_one() {
        let mut evaluated = 0;
        let f = combined_fitness([0.5, 1.0, 1.0].into_iter().inspect(|_| evaluated += 1));
        assert!((f - 0.5).abs() < 1e-15);
        assert_eq!(evaluated, 1);
    }

    #[test]
    fn level_rules() {
        let one = level_fitness(InLevelRule::WeightedFitness, 1.0, [(30.0, 1.0)]);
        assert!((one - 0.5).abs() < 1e-15);
        let obj = level_fitness(
            InLevelRule::WeightedObjective,
            1.0,
            [(30.0, 1.0), (1.0, 2.0)],
        );
        assert!((obj - 1.0 / 33.0).abs() < 1e-15);
        let half = level_fitness(
            InLevelRule::WeightedObjective,
            0.5,
            [(4.0, 1.0), (1.0, 2.0)],
        );
        assert!((half - 1.0 / 5.0).abs() < 1e-15);
        let mean = level_fitness(InLevelRule::WeightedFitness, 1.0, [(3.0, 1.0), (1.0, 0.0)]);
        assert!((mean - (1.5 + 1.0) / 4.0).abs() < 1e-15);
        assert!(is_met(level_fitness(
            InLevelRule::WeightedFitness,
            1.0,
            [(3.0, 0.0), (0.1, 0.0)]
        )));
    }

    #[test]
    fn resolve_rejects_bad_goals_naming_the_field() {
        let info = PlantKind::TwoTank.info();
        let bounds = Bounds::unbounded(&info);
        let bad = [
            (
                Goal::range("g", GoalSignal::Output(0), 60.0, 40.0),
                "levels[0].goals[0].range",
            ),
            (
                Goal::setpoint("g", GoalSignal::Output(0), 30.0, 1.0),
                "levels[0].goals[0].smoothing",
            ),
            (
                Goal::setpoint("g", GoalSignal::Output(0), 30.0, -0.1),
                "levels[0].goals[0].smoothing",
            ),
            (
                Goal::range("g", GoalSignal::Output(5), 0.0, 1.0),
                "levels[0].goals[0].output",
            ),
            (
                Goal::extremum("g", GoalSignal::Input(0), ExtremumSense::Minimize, None),
                "levels[0].goals[0].threshold",
            ),
        ];
        for (goal, field) in bad {
            let err = Priorities::lexicographic(vec![goal]).resolve(&info, &bounds);
            match err {
                Err(ControlError::InvalidSetting { field: f, .. }) => assert_eq!(f, field),
                other => panic!("expected an error on {field}, got {other:?}"),
            }
        }
        let negative = Priorities::lexicographic(vec![]).then_level(vec![(
            Goal::range("g", GoalSignal::Output(0), 0.0, 1.0),
            -1.0,
        )]);
        assert!(matches!(
            negative.resolve(&info, &bounds),
            Err(ControlError::InvalidSetting { field, .. }) if field == "levels[0].goals[0].weight"
        ));
    }

    #[test]
    fn extremum_without_threshold_takes_the_bound() {
        let info = PlantKind::TwoTank.info();
        let mut bounds = Bounds::unbounded(&info);
        bounds.input[0] = crate::problem::Interval {
            low: 20.0,
            high: 80.0,
        };
        let p = Priorities::lexicographic(vec![Goal::extremum(
            "cost",
            GoalSignal::Input(0),
            ExtremumSense::Minimize,
            None,
        )]);
        let r = p.resolve(&info, &bounds).expect("finite bound");
        let g = r.goals().next().expect("one goal");
        assert_eq!(
            g.kind,
            GoalKind::Extremum {
                sense: ExtremumSense::Minimize,
                threshold: Some(20.0)
            }
        );
    }
}
