//! Two-tank level process of the lexicographic NMPC chapter, eqs. (5-1)–(5-3).

use crate::error::ModelError;
use crate::model::{DiscreteDynamics, ModelInfo, Parameter, Scalar, Signal};

/// Outflow coefficient printed in the chapter (`a = 0.1191`). It contradicts every steady
/// state the chapter reports; [`TwoTank::default`] uses [`OUTFLOW_COEFFICIENT`] instead.
pub const OUTFLOW_COEFFICIENT_AS_PRINTED: f64 = 0.1191;
/// Outflow coefficient `a = 0.1911` that reproduces the chapter's steady states (two digits of
/// the printed value swapped; see the project specification, section A.1).
pub const OUTFLOW_COEFFICIENT: f64 = 0.1911;

/// Two tanks in series, levels `y1`, `y2` in % of full scale, inflow valve `u` in %:
///
/// ```text
/// y1(k+1) = y1(k) + c·u(k) − b·sign(y1 − y2)·√|y1 − y2|
/// y2(k+1) = y2(k) − a·√y2(k) + b·sign(y1 − y2)·√|y1 − y2|
/// ```
/// with sample time 1 s. A negative level inside `√y2` is read as 0 (an empty tank has no
/// outflow). At `y1 = y2` or `y2 = 0` the square roots have infinite slope, so the exact
/// Jacobian is not finite there.
#[derive(Debug, Clone)]
pub struct TwoTank {
    /// Inflow gain `c` (the chapter's 0.01573), level-% per valve-% per sample.
    pub inflow_gain: f64,
    /// Outflow coefficient `a` of the second tank, %^½ per sample.
    pub outflow_coefficient: f64,
    /// Flux coefficient `b` between the tanks, %^½ per sample.
    pub flux_coefficient: f64,
    /// When true, `y2(k+1)` uses the already updated `y1(k+1)` in the flux term (an update
    /// order that lets a one-step prediction see the input in `y2`); false is the model as
    /// printed.
    pub sequential_update: bool,
    info: ModelInfo,
}

impl Default for TwoTank {
    fn default() -> Self {
        Self {
            inflow_gain: 0.01573,
            outflow_coefficient: OUTFLOW_COEFFICIENT,
            flux_coefficient: 0.2232,
            sequential_update: false,
            info: ModelInfo {
                name: "two_tank".into(),
                states: vec![
                    Signal::new("y1", "%", "level of tank 1"),
                    Signal::new("y2", "%", "level of tank 2"),
                ],
                inputs: vec![Signal::new("u", "%", "inflow valve opening")],
                outputs: vec![
                    Signal::new("y1", "%", "level of tank 1"),
                    Signal::new("y2", "%", "level of tank 2"),
                ],
                seconds_per_time_unit: 1.0,
            },
        }
    }
}

impl TwoTank {
    /// Steady-state level of tank 1 for a given level of tank 2: `y1 = (1 + (a/b)²)·y2`.
    pub fn equilibrium_y1(&self, y2: f64) -> f64 {
        let ratio = self.outflow_coefficient / self.flux_coefficient;
        (1.0 + ratio * ratio) * y2
    }

    /// Steady-state valve opening for a given level of tank 2: `u = a·√y2 / c`.
    pub fn equilibrium_input(&self, y2: f64) -> f64 {
        self.outflow_coefficient * y2.max(0.0).sqrt() / self.inflow_gain
    }
}

fn signed_root<S: Scalar>(d: S) -> S {
    if d.value() >= 0.0 {
        d.sqrt()
    } else {
        -(-d).sqrt()
    }
}

impl DiscreteDynamics for TwoTank {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn sample_time(&self) -> f64 {
        1.0
    }

    #[inline]
    fn step<S: Scalar>(&self, x: &[S], u: &[S], x_next: &mut [S]) {
        let (y1, y2) = (x[0], x[1]);
        let b = self.flux_coefficient;
        let flux = signed_root(y1 - y2) * b;
        let y1_next = y1 + u[0] * self.inflow_gain - flux;
        let flux2 = if self.sequential_update {
            signed_root(y1_next - y2) * b
        } else {
            flux
        };
        let outflow = if y2.value() > 0.0 {
            y2.sqrt() * self.outflow_coefficient
        } else {
            S::from(0.0)
        };
        x_next[0] = y1_next;
        x_next[1] = y2 - outflow + flux2;
    }

    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        y[0] = x[0];
        y[1] = x[1];
    }

    fn outputs_are_states(&self) -> bool {
        true
    }

    fn parameters(&self) -> Vec<Parameter> {
        vec![
            Parameter::new("c", self.inflow_gain, "%/(% s)", "inflow gain (0.01573)")
                .with_nominal(0.01573),
            Parameter::new(
                "a",
                self.outflow_coefficient,
                "%^0.5/s",
                "outflow coefficient a; 0.1911 reproduces the chapter, 0.1191 is printed",
            )
            .with_nominal(OUTFLOW_COEFFICIENT),
            Parameter::new("b", self.flux_coefficient, "%^0.5/s", "flux coefficient b")
                .with_nominal(0.2232),
            Parameter::new(
                "sequential_update",
                f64::from(u8::from(self.sequential_update)),
                "0/1",
                "1: y2(k+1) uses the updated y1(k+1); 0: the model as printed",
            )
            .with_nominal(0.0),
        ]
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        match name {
            "c" => self.inflow_gain = super::positive(name, value)?,
            "a" => self.outflow_coefficient = super::positive(name, value)?,
            "b" => self.flux_coefficient = super::positive(name, value)?,
            "sequential_update" => self.sequential_update = super::switch(name, value)?,
            _ => return Err(super::unknown("two_tank", name, &self.parameters())),
        }
        Ok(())
    }
}
