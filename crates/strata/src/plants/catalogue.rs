//! Builds the built-in plants by name, with parameter overrides and a discretisation.

use super::{Chemostat, Cstr, ExothermicCstr, QuadrupleTank, Robot, TwoTank};
use crate::error::ModelError;
use crate::model::{
    ContinuousDynamics, DiscreteDynamics, DiscreteModel, Discretized, ExactDiscrete, Integrator,
    ModelInfo, Parameter,
};

/// The built-in plants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantKind {
    /// Two-tank level process (discrete, Ts = 1 s).
    TwoTank,
    /// 1R-1P robot arm (continuous).
    Robot,
    /// Van de Vusse CSTR (continuous, hours).
    Cstr,
    /// Monod chemostat (continuous, hours; not in the two works).
    Chemostat,
    /// Quadruple-tank process (continuous, seconds; not in the two works).
    QuadrupleTank,
    /// Exothermic CSTR with a cooling jacket (continuous, minutes; not in the two works).
    ExothermicCstr,
}

impl PlantKind {
    /// Every built-in plant.
    pub const ALL: [PlantKind; 6] = [
        PlantKind::TwoTank,
        PlantKind::Robot,
        PlantKind::Cstr,
        PlantKind::Chemostat,
        PlantKind::QuadrupleTank,
        PlantKind::ExothermicCstr,
    ];

    /// Name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Self::TwoTank => "two_tank",
            Self::Robot => "robot",
            Self::Cstr => "cstr",
            Self::Chemostat => "chemostat",
            Self::QuadrupleTank => "quadruple_tank",
            Self::ExothermicCstr => "exothermic_cstr",
        }
    }

    /// Parses a scenario-file name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// One-line description with the source.
    pub fn description(self) -> &'static str {
        match self {
            Self::TwoTank => {
                "two-tank level process, discrete, Ts = 1 s (lexicographic NMPC chapter, eqs 5-1..5-3)"
            }
            Self::Robot => "1R-1P robot arm, continuous (NMPC vs EPSAC study, after Nevistic 1997)",
            Self::Cstr => {
                "van de Vusse CSTR, continuous, time in hours (NMPC vs EPSAC study, Chen et al. 1995)"
            }
            Self::Chemostat => {
                "Monod chemostat, continuous, time in hours (unseen plant; Henson & Seborg 1992, 1997)"
            }
            Self::QuadrupleTank => {
                "quadruple-tank process, continuous, seconds (unseen plant; Johansson 2000, P-)"
            }
            Self::ExothermicCstr => {
                "exothermic CSTR A -> B with cooling jacket, continuous, minutes (unseen plant; Henson & Seborg 1997)"
            }
        }
    }

    /// Whether the plant is a continuous model (discretised by an integrator).
    pub fn is_continuous(self) -> bool {
        !matches!(self, Self::TwoTank)
    }

    /// The paper's sample time in seconds.
    pub fn default_sample_time(self) -> f64 {
        match self {
            Self::TwoTank => 1.0,
            Self::Robot => 0.1,
            Self::Cstr => 20.0,
            Self::Chemostat => 1800.0,
            Self::QuadrupleTank => 5.0,
            Self::ExothermicCstr => 6.0,
        }
    }

    /// Names, units and dimensions.
    pub fn info(self) -> ModelInfo {
        match self {
            Self::TwoTank => DiscreteDynamics::info(&TwoTank::default()).clone(),
            Self::Robot => ContinuousDynamics::info(&Robot::default()).clone(),
            Self::Cstr => ContinuousDynamics::info(&Cstr::default()).clone(),
            Self::Chemostat => ContinuousDynamics::info(&Chemostat::default()).clone(),
            Self::QuadrupleTank => ContinuousDynamics::info(&QuadrupleTank::default()).clone(),
            Self::ExothermicCstr => ContinuousDynamics::info(&ExothermicCstr::default()).clone(),
        }
    }

    /// Default parameters.
    pub fn parameters(self) -> Vec<Parameter> {
        match self {
            Self::TwoTank => DiscreteDynamics::parameters(&TwoTank::default()),
            Self::Robot => ContinuousDynamics::parameters(&Robot::default()),
            Self::Cstr => ContinuousDynamics::parameters(&Cstr::default()),
            Self::Chemostat => ContinuousDynamics::parameters(&Chemostat::default()),
            Self::QuadrupleTank => ContinuousDynamics::parameters(&QuadrupleTank::default()),
            Self::ExothermicCstr => ContinuousDynamics::parameters(&ExothermicCstr::default()),
        }
    }
}

/// How to build one plant instance: which plant, parameter overrides and discretisation.
#[derive(Debug, Clone)]
pub struct PlantSpec {
    /// Which plant.
    pub kind: PlantKind,
    /// Parameter overrides, applied in order.
    pub parameters: Vec<(String, f64)>,
    /// Sample time in seconds (`None`: the paper's).
    pub sample_time: Option<f64>,
    /// Integrator substeps per sample (continuous plants only).
    pub substeps: usize,
    /// Integration method (continuous plants only).
    pub integrator: Integrator,
}

impl PlantSpec {
    /// The plant with its default parameters, the paper's sample time and 4 RK4 substeps.
    pub fn new(kind: PlantKind) -> Self {
        Self {
            kind,
            parameters: Vec::new(),
            sample_time: None,
            substeps: 4,
            integrator: Integrator::Rk4,
        }
    }

    /// Adds a parameter override.
    pub fn with_parameter(mut self, name: &str, value: f64) -> Self {
        self.parameters.push((name.to_string(), value));
        self
    }

    /// Sets the number of substeps.
    pub fn with_substeps(mut self, substeps: usize) -> Self {
        self.substeps = substeps;
        self
    }

    /// Sets the sample time in seconds.
    pub fn with_sample_time(mut self, sample_time: f64) -> Self {
        self.sample_time = Some(sample_time);
        self
    }

    /// Builds the discrete model.
    pub fn build(&self) -> Result<Box<dyn DiscreteModel>, ModelError> {
        let ts = self.sample_time.unwrap_or(self.kind.default_sample_time());
        match self.kind {
            PlantKind::TwoTank => {
                if (ts - 1.0).abs() > 1e-12 {
                    return Err(ModelError::InvalidSetting {
                        field: "sample_time".into(),
                        value: ts.to_string(),
                        accepted: "1 (the two-tank difference equation is stated for Ts = 1 s)"
                            .into(),
                    });
                }
                let mut plant = TwoTank::default();
                for (name, value) in &self.parameters {
                    DiscreteDynamics::set_parameter(&mut plant, name, *value)?;
                }
                Ok(Box::new(ExactDiscrete::new(plant)))
            }
            PlantKind::Robot => self.discretize(Robot::default(), ts),
            PlantKind::Cstr => self.discretize(Cstr::default(), ts),
            PlantKind::Chemostat => self.discretize(Chemostat::default(), ts),
            PlantKind::QuadrupleTank => self.discretize(QuadrupleTank::default(), ts),
            PlantKind::ExothermicCstr => self.discretize(ExothermicCstr::default(), ts),
        }
    }

    fn discretize<M: ContinuousDynamics>(
        &self,
        mut plant: M,
        sample_time: f64,
    ) -> Result<Box<dyn DiscreteModel>, ModelError> {
        for (name, value) in &self.parameters {
            plant.set_parameter(name, *value)?;
        }
        Ok(Box::new(Discretized::new(
            plant,
            sample_time,
            self.substeps,
            self.integrator,
        )?))
    }
}
