//! Settings of the LMGA / PSMGA controller: the algorithm's knobs only (the problem — horizon,
//! parametrisation, bounds, goals — is a [`ControlProblem`](crate::problem::ControlProblem)).

use std::time::Duration;

use serde::Deserialize;

use crate::control::settings_data::as_u64;
use crate::error::ControlError;
use crate::ga::GaSettings;
use crate::model::ModelInfo;

/// How inputs share the work (SPEC A.5); as data, the inputs in priority order (by index).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum InputPriority {
    /// All inputs have equal priority: one vector individual holds every input's decision.
    #[default]
    Equal,
    /// Inputs in priority order (indices): the problem is solved input by input, the first
    /// with the others held, the next with the first fixed at its solution, and so on.
    Ordered(Vec<usize>),
}

/// Which optimiser solves each control step. The priorities do not depend on it (SPEC A.9). As
/// data: `genetic`, or `grid` with [`DEFAULT_GRID_POINTS`](Self::DEFAULT_GRID_POINTS).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Optimiser {
    /// The GA of SPEC A.4.
    #[default]
    Genetic,
    /// A grid over the single decision of each stage (`points` values from the lowest to the
    /// highest feasible move, then two finer grids of 101 points around the best): an exact
    /// reference up to the grid spacing; needs one decision per stage.
    Grid {
        /// Points of the first grid, ≥ 2.
        points: usize,
    },
}

impl Optimiser {
    /// Points of the first grid of `grid` when none is given.
    pub const DEFAULT_GRID_POINTS: usize = 2001;
}

/// Settings of [`LmgaController`](super::LmgaController); defaults are the chapter's (SPEC A.4).
/// As data: every field optional (`#[serde(default)]`), an unknown key refused; the
/// [`ga`](Self::ga) settings are written beside these keys in the same flat table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LmgaSettings {
    /// GA settings (default M = 10, 20 generations, λ = 0.9, σ² = 5).
    #[serde(skip)]
    pub ga: GaSettings,
    /// Priorities among inputs (default equal).
    pub input_priority: InputPriority,
    /// Optimiser per step (default the GA).
    pub optimiser: Optimiser,
    /// When set, every step also solves the same problem on a grid of this many points (see
    /// [`Optimiser::Grid`]) and reports its combined fitness as the diagnostic `grid_fitness`,
    /// next to the applied solution's `fitness`. The grid changes neither the input nor the
    /// random stream. Needs one decision per stage. Default `None`. In data:
    /// `grid_comparison_points`.
    #[serde(rename = "grid_comparison_points")]
    pub grid_comparison: Option<usize>,
    /// Time budget of one step: the GA stops after the generation in which it runs out and
    /// applies the best individual so far, with status `out_of_time`. Default `None` (no
    /// budget: a budget makes results depend on the machine). Seconds in data.
    #[serde(deserialize_with = "crate::control::settings_data::seconds")]
    pub max_duration: Option<Duration>,
}

impl Default for LmgaSettings {
    fn default() -> Self {
        Self {
            ga: GaSettings::default(),
            input_priority: InputPriority::Equal,
            optimiser: Optimiser::Genetic,
            grid_comparison: None,
            max_duration: None,
        }
    }
}

impl LmgaSettings {
    /// Every problem of these settings for the prediction model, in the order of the fields;
    /// `moves` is the number of decisions per input of the problem's parametrisation.
    pub fn problems(&self, info: &ModelInfo, moves: usize) -> Vec<ControlError> {
        let nu = info.input_dim();
        let mut problems = self.ga.problems(nu);
        if let Some(d) = self.max_duration
            && d.is_zero()
        {
            problems.push(ControlError::invalid(
                "max_duration",
                "0 s",
                "a time budget > 0 seconds (or none)",
            ));
        }
        if let InputPriority::Ordered(order) = &self.input_priority {
            let mut sorted = order.clone();
            sorted.sort_unstable();
            if sorted != (0..nu).collect::<Vec<_>>() {
                problems.push(ControlError::invalid(
                    "input_priority",
                    format!("{order:?}"),
                    format!("every input exactly once (inputs 0..{nu})"),
                ));
            }
        }
        let grids = [
            ("grid_points", self.optimiser_grid_points()),
            ("grid_comparison_points", self.grid_comparison),
        ];
        for (field, points) in grids {
            let Some(points) = points else { continue };
            if points < 2 {
                problems.push(ControlError::invalid(
                    field,
                    points.to_string(),
                    "at least 2 grid points",
                ));
                continue;
            }
            let per_stage = match self.input_priority {
                InputPriority::Equal => nu * moves,
                InputPriority::Ordered(_) => moves,
            };
            if per_stage != 1 {
                problems.push(ControlError::invalid(
                    field,
                    "grid",
                    "the GA (a grid needs one decision per stage: stair-like control and one \
                     input, or prioritised inputs)",
                ));
            }
        }
        problems
    }

    /// Checks every setting against the prediction model; `moves` is the number of decisions
    /// per input of the problem's parametrisation. The error holds every problem.
    pub fn validate(&self, info: &ModelInfo, moves: usize) -> Result<(), ControlError> {
        ControlError::from_problems(self.problems(info, moves))
    }

    /// Model predictions per step, for the work estimate of a run (`decisions` decisions in
    /// the plan): the GA's evaluations (once per input with prioritised inputs) or the grid's
    /// points per decision, plus the comparison grid's.
    pub fn work_estimate(&self, decisions: usize) -> u64 {
        let decisions = as_u64(decisions);
        let search = match self.optimiser {
            Optimiser::Genetic => {
                let runs = match &self.input_priority {
                    InputPriority::Equal => 1,
                    InputPriority::Ordered(order) => as_u64(order.len()),
                };
                self.ga.work_estimate().saturating_mul(runs)
            }
            Optimiser::Grid { points } => as_u64(points).saturating_mul(decisions),
        };
        let comparison = self
            .grid_comparison
            .map_or(0, |points| as_u64(points).saturating_mul(decisions));
        search.saturating_add(comparison)
    }

    fn optimiser_grid_points(&self) -> Option<usize> {
        match self.optimiser {
            Optimiser::Grid { points } => Some(points),
            Optimiser::Genetic => None,
        }
    }
}
