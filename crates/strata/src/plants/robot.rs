//! 1R-1P (rotational–prismatic) robot arm of the NMPC-vs-EPSAC study (after Nevistić 1997).

use crate::error::ModelError;
use crate::model::{ContinuousDynamics, ModelInfo, Parameter, Scalar, Signal};

/// Rotating arm with a sliding (prismatic) joint, states `x = (φ, r, φ̇, ṙ)`, torques
/// `u = (T1, T2)`, outputs `y = (φ, r)`:
///
/// ```text
/// (J + m r²)·φ̈ + 2·m·r·ṙ·φ̇ = T1
/// ρ·m·r̈ − ρ·m·r·φ̇² = T2
/// ```
/// The Coriolis term `2 m r ṙ φ̇` follows from the Lagrangian; the study prints `2 m ṙ φ̇`
/// (without `r`), available with [`Robot::printed_coriolis`].
#[derive(Debug, Clone)]
pub struct Robot {
    /// Mass `m` of the sliding link, kg.
    pub mass: f64,
    /// Inertia `J` of the rotating link, kg m².
    pub inertia: f64,
    /// Length constant `ρ` of the prismatic equation, m.
    pub rho: f64,
    /// When true, use the Coriolis term as printed in the study (`2 m ṙ φ̇`).
    pub printed_coriolis: bool,
    info: ModelInfo,
}

impl Default for Robot {
    fn default() -> Self {
        Self {
            mass: 1.0,
            inertia: 6.4314,
            rho: 1.0,
            printed_coriolis: false,
            info: ModelInfo {
                name: "robot".into(),
                states: vec![
                    Signal::new("phi", "rad", "arm angle φ"),
                    Signal::new("r", "m", "radial position r"),
                    Signal::new("phi_dot", "rad/s", "angular velocity φ̇"),
                    Signal::new("r_dot", "m/s", "radial velocity ṙ"),
                ],
                inputs: vec![
                    Signal::new("T1", "N m", "torque of the rotational joint"),
                    Signal::new("T2", "N m", "drive of the prismatic joint"),
                ],
                outputs: vec![
                    Signal::new("phi", "rad", "arm angle φ"),
                    Signal::new("r", "m", "radial position r"),
                ],
                seconds_per_time_unit: 1.0,
            },
        }
    }
}

impl ContinuousDynamics for Robot {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]) {
        let (r, phi_dot, r_dot) = (x[1], x[2], x[3]);
        let m = self.mass;
        let coriolis = if self.printed_coriolis {
            r_dot * phi_dot * (2.0 * m)
        } else {
            r * r_dot * phi_dot * (2.0 * m)
        };
        dx[0] = phi_dot;
        dx[1] = r_dot;
        dx[2] = (u[0] - coriolis) / (r * r * m + self.inertia);
        dx[3] = u[1] / (self.rho * m) + r * phi_dot * phi_dot;
    }

    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        y[0] = x[0];
        y[1] = x[1];
    }

    fn parameters(&self) -> Vec<Parameter> {
        vec![
            Parameter::new("m", self.mass, "kg", "mass m of the sliding link").with_nominal(1.0),
            Parameter::new(
                "J",
                self.inertia,
                "kg m^2",
                "inertia J of the rotating link",
            )
            .with_nominal(6.4314),
            Parameter::new("rho", self.rho, "m", "length constant ρ").with_nominal(1.0),
            Parameter::new(
                "printed_coriolis",
                f64::from(u8::from(self.printed_coriolis)),
                "0/1",
                "1: Coriolis term as printed (2 m ṙ φ̇); 0: Lagrangian (2 m r ṙ φ̇)",
            )
            .with_nominal(0.0),
        ]
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        match name {
            "m" => self.mass = super::positive(name, value)?,
            "J" => self.inertia = super::positive(name, value)?,
            "rho" => self.rho = super::positive(name, value)?,
            "printed_coriolis" => self.printed_coriolis = super::switch(name, value)?,
            _ => return Err(super::unknown("robot", name, &self.parameters())),
        }
        Ok(())
    }
}
