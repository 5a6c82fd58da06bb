//! Continuous bioreactor (chemostat) with Monod growth kinetics, after Henson & Seborg,
//! *Nonlinear Process Control* (Prentice Hall, 1997), ch. 8 (biochemical reactors), with the
//! kinetic parameters of Henson & Seborg, "Nonlinear control strategies for continuous
//! fermenters", *Chem. Eng. Sci.* 47 (1992) 821–835 (μ_m = 0.48 1/h, K = 1.2 g/l,
//! Y_X/S = 0.4, S_f = 20 g/l), without the product inhibition of that paper.

use crate::error::ModelError;
use crate::model::{ContinuousDynamics, ModelInfo, Parameter, Scalar, Signal};

/// Chemostat, states `x = (X, S)` (biomass and substrate, g/l), input the dilution rate
/// `u = D` (1/h), outputs `y = (X, S)`:
///
/// ```text
/// μ(S) = μ_m·S/(K + S)
/// dX/dt = (μ(S) − D)·X
/// dS/dt = D·(S_f − S) − μ(S)·X/Y
/// ```
/// Steady states off washout: `S = K·D/(μ_m − D)`, `X = Y·(S_f − S)`; washout for
/// `D > μ_m·S_f/(K + S_f)` ≈ 0.453 1/h. Time unit: the hour.
#[derive(Debug, Clone)]
pub struct Chemostat {
    /// Maximum specific growth rate `μ_m`, 1/h.
    pub max_growth: f64,
    /// Monod saturation constant `K`, g/l.
    pub saturation: f64,
    /// Yield `Y_X/S`, g biomass per g substrate.
    pub yield_coefficient: f64,
    /// Feed substrate concentration `S_f`, g/l.
    pub feed_substrate: f64,
    info: ModelInfo,
}

impl Default for Chemostat {
    fn default() -> Self {
        Self {
            max_growth: 0.48,
            saturation: 1.2,
            yield_coefficient: 0.4,
            feed_substrate: 20.0,
            info: ModelInfo {
                name: "chemostat".into(),
                states: vec![
                    Signal::new("X", "g/l", "biomass concentration X"),
                    Signal::new("S", "g/l", "substrate concentration S"),
                ],
                inputs: vec![Signal::new("D", "1/h", "dilution rate D")],
                outputs: vec![
                    Signal::new("X", "g/l", "biomass concentration X"),
                    Signal::new("S", "g/l", "substrate concentration S"),
                ],
                seconds_per_time_unit: 3600.0,
            },
        }
    }
}

impl ContinuousDynamics for Chemostat {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]) {
        let (biomass, substrate, dilution) = (x[0], x[1], u[0]);
        let growth = substrate * self.max_growth / (substrate + self.saturation);
        dx[0] = (growth - dilution) * biomass;
        dx[1] = dilution * (S::from(self.feed_substrate) - substrate)
            - growth * biomass / self.yield_coefficient;
    }

    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        y.copy_from_slice(x);
    }

    fn outputs_are_states(&self) -> bool {
        true
    }

    fn parameters(&self) -> Vec<Parameter> {
        vec![
            Parameter::new("mu_m", self.max_growth, "1/h", "maximum growth rate μ_m")
                .with_nominal(0.48),
            Parameter::new("K", self.saturation, "g/l", "Monod constant K").with_nominal(1.2),
            Parameter::new("Y", self.yield_coefficient, "g/g", "yield Y_X/S").with_nominal(0.4),
            Parameter::new("S_f", self.feed_substrate, "g/l", "feed substrate S_f")
                .with_nominal(20.0),
        ]
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        match name {
            "mu_m" => self.max_growth = super::positive(name, value)?,
            "K" => self.saturation = super::positive(name, value)?,
            "Y" => self.yield_coefficient = super::positive(name, value)?,
            "S_f" => self.feed_substrate = super::positive(name, value)?,
            _ => return Err(super::unknown("chemostat", name, &self.parameters())),
        }
        Ok(())
    }
}
