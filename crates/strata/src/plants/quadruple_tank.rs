//! Quadruple-tank process of Johansson, "The quadruple-tank process: a multivariable
//! laboratory process with an adjustable zero", *IEEE Trans. Control Syst. Technol.* 8(3)
//! (2000) 456–465, with its published parameters and the minimum-phase setting P−.

use crate::error::ModelError;
use crate::model::{ContinuousDynamics, ModelInfo, Parameter, Scalar, Signal};

/// Gravity `g`, cm/s².
const GRAVITY: f64 = 981.0;

/// Four tanks, states `x = (h1, h2, h3, h4)` (cm), pump voltages `u = (v1, v2)` (V), outputs
/// the lower levels `y = (h1, h2)` (cm; Johansson measures `k_c·h` with `k_c = 0.5 V/cm`):
///
/// ```text
/// dh1/dt = −a1/A1·√(2g h1) + a3/A1·√(2g h3) + γ1·k1/A1·v1
/// dh2/dt = −a2/A2·√(2g h2) + a4/A2·√(2g h4) + γ2·k2/A2·v2
/// dh3/dt = −a3/A3·√(2g h3) + (1 − γ2)·k2/A3·v2
/// dh4/dt = −a4/A4·√(2g h4) + (1 − γ1)·k1/A4·v1
/// ```
/// Published values (Johansson 2000, Tables I–II, P−): A1 = A3 = 28 cm², A2 = A4 = 32 cm²,
/// a1 = a3 = 0.071 cm², a2 = a4 = 0.057 cm², k1 = 3.33, k2 = 3.35 cm³/(V s), γ1 = 0.70,
/// γ2 = 0.60; operating point h⁰ = (12.4, 12.7, 1.8, 1.4) cm at v⁰ = (3, 3) V. An empty tank
/// (h ≤ 0) has no outflow.
#[derive(Debug, Clone)]
pub struct QuadrupleTank {
    /// Cross sections `A1..A4`, cm².
    pub areas: [f64; 4],
    /// Outlet cross sections `a1..a4`, cm².
    pub outlets: [f64; 4],
    /// Pump gains `k1, k2`, cm³/(V s).
    pub pump_gains: [f64; 2],
    /// Valve splits `γ1, γ2` ∈ [0, 1].
    pub splits: [f64; 2],
    info: ModelInfo,
}

impl Default for QuadrupleTank {
    fn default() -> Self {
        let level = |n: &str, d: &str| Signal::new(n, "cm", d);
        Self {
            areas: [28.0, 32.0, 28.0, 32.0],
            outlets: [0.071, 0.057, 0.071, 0.057],
            pump_gains: [3.33, 3.35],
            splits: [0.70, 0.60],
            info: ModelInfo {
                name: "quadruple_tank".into(),
                states: vec![
                    level("h1", "level of lower tank 1"),
                    level("h2", "level of lower tank 2"),
                    level("h3", "level of upper tank 3"),
                    level("h4", "level of upper tank 4"),
                ],
                inputs: vec![
                    Signal::new("v1", "V", "voltage of pump 1"),
                    Signal::new("v2", "V", "voltage of pump 2"),
                ],
                outputs: vec![
                    level("h1", "level of lower tank 1"),
                    level("h2", "level of lower tank 2"),
                ],
                seconds_per_time_unit: 1.0,
            },
        }
    }
}

/// `a·√(2g·h)` for `h > 0`, else 0 (an empty tank does not drain).
fn outflow<S: Scalar>(outlet: f64, h: S) -> S {
    if h.value() > 0.0 {
        (h * (2.0 * GRAVITY)).sqrt() * outlet
    } else {
        h * 0.0
    }
}

impl ContinuousDynamics for QuadrupleTank {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]) {
        let [a1, a2, a3, a4] = self.areas;
        let q: [S; 4] = std::array::from_fn(|i| outflow(self.outlets[i], x[i]));
        let [k1, k2] = self.pump_gains;
        let [g1, g2] = self.splits;
        dx[0] = (q[2] - q[0] + u[0] * (g1 * k1)) / a1;
        dx[1] = (q[3] - q[1] + u[1] * (g2 * k2)) / a2;
        dx[2] = (u[1] * ((1.0 - g2) * k2) - q[2]) / a3;
        dx[3] = (u[0] * ((1.0 - g1) * k1) - q[3]) / a4;
    }

    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        y[0] = x[0];
        y[1] = x[1];
    }

    fn parameters(&self) -> Vec<Parameter> {
        let mut list = Vec::new();
        for i in 0..4 {
            list.push(
                Parameter::new(
                    &format!("A{}", i + 1),
                    self.areas[i],
                    "cm^2",
                    "cross section of the tank",
                )
                .with_nominal([28.0, 32.0, 28.0, 32.0][i]),
            );
            list.push(
                Parameter::new(
                    &format!("a{}", i + 1),
                    self.outlets[i],
                    "cm^2",
                    "cross section of the outlet",
                )
                .with_nominal([0.071, 0.057, 0.071, 0.057][i]),
            );
        }
        for i in 0..2 {
            list.push(
                Parameter::new(
                    &format!("k{}", i + 1),
                    self.pump_gains[i],
                    "cm^3/(V s)",
                    "pump gain",
                )
                .with_nominal([3.33, 3.35][i]),
            );
            list.push(
                Parameter::new(
                    &format!("gamma{}", i + 1),
                    self.splits[i],
                    "-",
                    "valve split γ (flow share to the lower tank)",
                )
                .with_nominal([0.70, 0.60][i]),
            );
        }
        list
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let index = |prefix: &str, count: usize| {
            name.strip_prefix(prefix)
                .and_then(|n| n.parse::<usize>().ok())
                .filter(|n| (1..=count).contains(n))
                .map(|n| n - 1)
        };
        if let Some(i) = index("A", 4) {
            self.areas[i] = super::positive(name, value)?;
        } else if let Some(i) = index("a", 4) {
            self.outlets[i] = super::positive(name, value)?;
        } else if let Some(i) = index("k", 2) {
            self.pump_gains[i] = super::positive(name, value)?;
        } else if let Some(i) = index("gamma", 2) {
            if !(0.0..=1.0).contains(&value) {
                return Err(ModelError::InvalidParameter {
                    name: name.to_string(),
                    value,
                    accepted: "a split γ in [0, 1]".into(),
                });
            }
            self.splits[i] = value;
        } else {
            return Err(super::unknown("quadruple_tank", name, &self.parameters()));
        }
        Ok(())
    }
}
