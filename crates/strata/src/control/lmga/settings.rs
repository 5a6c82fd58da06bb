//! Settings of the LMGA / PSMGA controller.

use crate::error::ControlError;
use crate::ga::GaSettings;
use crate::model::ModelInfo;
use crate::parametrize::Parametrization;

/// How inputs share the work (SPEC A.5).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum InputPriority {
    /// All inputs have equal priority: one vector individual holds every input's decision.
    #[default]
    Equal,
    /// Inputs in priority order (indices): the problem is solved input by input, the first
    /// with the others held, the next with the first fixed at its solution, and so on.
    Ordered(Vec<usize>),
}

/// Where the prediction model's initial state `x̂(k)` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StateSource {
    /// The measured outputs `y(k)` are the states (the model's outputs are its states, by name,
    /// as for the two-tank plant and the CSTR).
    #[default]
    MeasuredOutputs,
    /// The plant's state `x(k)` from the observation (state feedback).
    PlantState,
}

/// Which optimiser solves each control step. The priorities do not depend on it (SPEC A.9).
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

/// Settings of [`LmgaController`](super::LmgaController); defaults are the chapter's (SPEC A.4).
#[derive(Debug, Clone, PartialEq)]
pub struct LmgaSettings {
    /// Prediction horizon `p ≥ 1` in samples (default 20).
    pub prediction_horizon: usize,
    /// Parametrisation of the planned inputs (default stair-like, β = 0.85).
    pub parametrization: Parametrization,
    /// GA settings (default M = 10, 20 generations, λ = 0.9, σ² = 5).
    pub ga: GaSettings,
    /// Priorities among inputs (default equal).
    pub input_priority: InputPriority,
    /// Lethal penalty also for predictions leaving the output bounds (the physical range);
    /// the chapter is silent (SPEC A.8). Default false: only `u` and `Δu` bounds are lethal.
    pub output_penalty: bool,
    /// Add the feedback compensation `e(k) = y(k) − ŷ(k|k−1)` to every prediction (default
    /// true; `ŷ(k|k−1)` is the uncompensated one-step prediction from `x̂(k−1)` and `u(k−1)`).
    pub compensation: bool,
    /// Initial state of the predictions.
    pub state_source: StateSource,
    /// Optimiser per step (default the GA).
    pub optimiser: Optimiser,
    /// When set, every step also solves the same problem on a grid of this many points (see
    /// [`Optimiser::Grid`]) and reports its combined fitness as the diagnostic `grid_fitness`,
    /// next to the applied solution's `fitness`. The grid changes neither the input nor the
    /// random stream. Needs one decision per stage. Default `None`.
    pub grid_comparison: Option<usize>,
}

impl Default for LmgaSettings {
    fn default() -> Self {
        Self {
            prediction_horizon: 20,
            parametrization: Parametrization::default(),
            ga: GaSettings::default(),
            input_priority: InputPriority::Equal,
            output_penalty: false,
            compensation: true,
            state_source: StateSource::MeasuredOutputs,
            optimiser: Optimiser::Genetic,
            grid_comparison: None,
        }
    }
}

fn invalid(field: &str, value: String, accepted: String) -> ControlError {
    ControlError::InvalidSetting {
        field: field.into(),
        value,
        accepted,
    }
}

impl LmgaSettings {
    /// Checks every setting against the prediction model.
    pub fn validate(&self, info: &ModelInfo) -> Result<(), ControlError> {
        let nu = info.input_dim();
        if self.prediction_horizon == 0 {
            return Err(invalid(
                "prediction_horizon",
                "0".into(),
                "p ≥ 1 samples".into(),
            ));
        }
        self.parametrization.validate(nu)?;
        self.ga.validate(nu)?;
        if let InputPriority::Ordered(order) = &self.input_priority {
            let mut sorted = order.clone();
            sorted.sort_unstable();
            if sorted != (0..nu).collect::<Vec<_>>() {
                return Err(invalid(
                    "input_priority",
                    format!("{order:?}"),
                    format!("every input exactly once (inputs 0..{nu})"),
                ));
            }
        }
        if self.state_source == StateSource::MeasuredOutputs {
            let same = info.state_dim() == info.output_dim()
                && info
                    .states
                    .iter()
                    .zip(&info.outputs)
                    .all(|(s, y)| s.name == y.name);
            if !same {
                return Err(invalid(
                    "state_source",
                    "measured_outputs".into(),
                    "plant_state (the model's outputs are not its states)".into(),
                ));
            }
        }
        let grids = [
            ("optimiser.points", self.optimiser_grid_points()),
            ("grid_comparison", self.grid_comparison),
        ];
        for (field, points) in grids {
            let Some(points) = points else { continue };
            if points < 2 {
                return Err(invalid(
                    field,
                    points.to_string(),
                    "at least 2 grid points".into(),
                ));
            }
            let per_stage = match self.input_priority {
                InputPriority::Equal => self.parametrization.decision_dim(nu),
                InputPriority::Ordered(_) => self.parametrization.moves_per_input(),
            };
            if per_stage != 1 {
                return Err(invalid(
                    field,
                    "grid".into(),
                    "the GA (a grid needs one decision per stage: stair-like control and one \
                     input, or prioritised inputs)"
                        .into(),
                ));
            }
        }
        Ok(())
    }

    fn optimiser_grid_points(&self) -> Option<usize> {
        match self.optimiser {
            Optimiser::Grid { points } => Some(points),
            Optimiser::Genetic => None,
        }
    }
}
