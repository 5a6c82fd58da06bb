//! Exothermic CSTR with a first-order reaction A → B and a cooling jacket, the benchmark of
//! Henson & Seborg, *Nonlinear Process Control* (Prentice Hall, 1997), ch. 4, with its
//! parameters (also Seborg, Edgar & Mellichamp, *Process Dynamics and Control*).

use crate::error::ModelError;
use crate::model::{ContinuousDynamics, ModelInfo, Parameter, Scalar, Signal};

/// Exothermic CSTR, states `x = (C_A, T)` (mol/l, K), input the jacket temperature
/// `u = T_c` (K), outputs `y = (C_A, T)`:
///
/// ```text
/// dC_A/dt = q/V·(C_Af − C_A) − k0·exp(−E/(R T))·C_A
/// dT/dt   = q/V·(T_f − T) + (−ΔH)/(ρ c_p)·k0·exp(−E/(R T))·C_A + UA/(V ρ c_p)·(T_c − T)
/// ```
/// q = 100 l/min, V = 100 l, C_Af = 1 mol/l, T_f = 350 K, ρ = 1000 g/l, c_p = 0.239 J/(g K),
/// −ΔH = 5·10⁴ J/mol, E/R = 8750 K, k0 = 7.2·10¹⁰ 1/min, UA = 5·10⁴ J/(min K). At
/// T_c = 300 K the steady state (C_A, T) = (0.5, 350) is open-loop unstable; the branch below
/// T ≈ 337 K is stable. Time unit: the minute.
#[derive(Debug, Clone)]
pub struct ExothermicCstr {
    /// Feed flow `q`, l/min.
    pub flow: f64,
    /// Volume `V`, l.
    pub volume: f64,
    /// Feed concentration `C_Af`, mol/l.
    pub feed_concentration: f64,
    /// Feed temperature `T_f`, K.
    pub feed_temperature: f64,
    /// Heat of reaction `−ΔH`, J/mol.
    pub heat_of_reaction: f64,
    /// Activation temperature `E/R`, K.
    pub activation: f64,
    /// Pre-exponential factor `k0`, 1/min.
    pub k0: f64,
    /// Heat transfer `UA`, J/(min K).
    pub ua: f64,
    /// Density times heat capacity `ρ·c_p`, J/(l K).
    pub rho_cp: f64,
    info: ModelInfo,
}

impl Default for ExothermicCstr {
    fn default() -> Self {
        let ca = || Signal::new("C_A", "mol/l", "concentration of A");
        let t = || Signal::new("T", "K", "reactor temperature");
        Self {
            flow: 100.0,
            volume: 100.0,
            feed_concentration: 1.0,
            feed_temperature: 350.0,
            heat_of_reaction: 5e4,
            activation: 8750.0,
            k0: 7.2e10,
            ua: 5e4,
            rho_cp: 1000.0 * 0.239,
            info: ModelInfo {
                name: "exothermic_cstr".into(),
                states: vec![ca(), t()],
                inputs: vec![Signal::new("T_c", "K", "cooling jacket temperature")],
                outputs: vec![ca(), t()],
                seconds_per_time_unit: 60.0,
            },
        }
    }
}

impl ContinuousDynamics for ExothermicCstr {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]) {
        let (ca, t, tc) = (x[0], x[1], u[0]);
        let rate = (t.recip() * (-self.activation)).exp() * self.k0 * ca;
        let dilution = self.flow / self.volume;
        dx[0] = (S::from(self.feed_concentration) - ca) * dilution - rate;
        dx[1] = (S::from(self.feed_temperature) - t) * dilution
            + rate * (self.heat_of_reaction / self.rho_cp)
            + (tc - t) * (self.ua / (self.volume * self.rho_cp));
    }

    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        y.copy_from_slice(x);
    }

    fn outputs_are_states(&self) -> bool {
        true
    }

    fn parameters(&self) -> Vec<Parameter> {
        vec![
            Parameter::new("q", self.flow, "l/min", "feed flow q").with_nominal(100.0),
            Parameter::new("V", self.volume, "l", "volume V").with_nominal(100.0),
            Parameter::new(
                "C_Af",
                self.feed_concentration,
                "mol/l",
                "feed concentration",
            )
            .with_nominal(1.0),
            Parameter::new("T_f", self.feed_temperature, "K", "feed temperature")
                .with_nominal(350.0),
            Parameter::new("dH", self.heat_of_reaction, "J/mol", "heat of reaction −ΔH")
                .with_nominal(5e4),
            Parameter::new("E_R", self.activation, "K", "activation temperature E/R")
                .with_nominal(8750.0),
            Parameter::new("k0", self.k0, "1/min", "pre-exponential factor").with_nominal(7.2e10),
            Parameter::new("UA", self.ua, "J/(min K)", "heat transfer UA").with_nominal(5e4),
            Parameter::new(
                "rho_cp",
                self.rho_cp,
                "J/(l K)",
                "density × heat capacity ρ c_p",
            )
            .with_nominal(239.0),
        ]
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let slot = match name {
            "q" => &mut self.flow,
            "V" => &mut self.volume,
            "C_Af" => &mut self.feed_concentration,
            "T_f" => &mut self.feed_temperature,
            "dH" => &mut self.heat_of_reaction,
            "E_R" => &mut self.activation,
            "k0" => &mut self.k0,
            "UA" => &mut self.ua,
            "rho_cp" => &mut self.rho_cp,
            _ => return Err(super::unknown("exothermic_cstr", name, &self.parameters())),
        };
        *slot = super::positive(name, value)?;
        Ok(())
    }
}
