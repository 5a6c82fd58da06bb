//! Van de Vusse continuous stirred-tank reactor with cooling jacket (Chen, Kremling & Allgöwer
//! 1995), as used in the NMPC-vs-EPSAC study. Time unit: hours.

use crate::error::ModelError;
use crate::model::{ContinuousDynamics, ModelInfo, Parameter, Scalar, Signal};

/// Offset between °C and K.
const KELVIN_OFFSET: f64 = 273.15;

/// Van de Vusse reactor `A → B → C`, `2A → D`; states `x = (c_A, c_B, ϑ, ϑ_K)`, inputs
/// `u = (V̇/V_R, Q̇_K)`, outputs `y = x`:
///
/// ```text
/// ċ_A = (V̇/V_R)(c_A0 − c_A) − k1 c_A − k3 c_A²
/// ċ_B = −(V̇/V_R) c_B + k1 c_A − k2 c_B
/// ϑ̇   = (V̇/V_R)(ϑ0 − ϑ) − (k1 c_A ΔH_AB + k2 c_B ΔH_BC + k3 c_A² ΔH_AD)/(ρ C_p)
///       + k_w A_R/(ρ C_p V_R)(ϑ_K − ϑ)
/// ϑ̇_K = (Q̇_K + k_w A_R (ϑ − ϑ_K))/(m_K C_PK)
/// k_i = k_i0 · exp(E_i/(ϑ + 273.15))
/// ```
/// `k30` is 9.043e9 (the study's "0.043" is an OCR error).
#[derive(Debug, Clone)]
pub struct Cstr {
    /// Pre-exponential factor `k10` of A → B, 1/h.
    pub k10: f64,
    /// Pre-exponential factor `k20` of B → C, 1/h.
    pub k20: f64,
    /// Pre-exponential factor `k30` of 2A → D, l/(mol h).
    pub k30: f64,
    /// Activation temperature `E1` (negative), K.
    pub e1: f64,
    /// Activation temperature `E2` (negative), K.
    pub e2: f64,
    /// Activation temperature `E3` (negative), K.
    pub e3: f64,
    /// Reaction enthalpy `ΔH_AB`, kJ/mol.
    pub dh_ab: f64,
    /// Reaction enthalpy `ΔH_BC`, kJ/mol.
    pub dh_bc: f64,
    /// Reaction enthalpy `ΔH_AD`, kJ/mol.
    pub dh_ad: f64,
    /// Density `ρ`, kg/l.
    pub rho: f64,
    /// Heat capacity `C_p`, kJ/(kg K).
    pub cp: f64,
    /// Heat transfer coefficient `k_w`, kJ/(h m² K).
    pub kw: f64,
    /// Jacket surface `A_R`, m².
    pub area: f64,
    /// Reactor volume `V_R`, l.
    pub volume: f64,
    /// Coolant mass `m_K`, kg.
    pub coolant_mass: f64,
    /// Coolant heat capacity `C_PK`, kJ/(kg K).
    pub coolant_cp: f64,
    /// Feed concentration `c_A0` (unmeasured disturbance), mol/l.
    pub feed_concentration: f64,
    /// Feed temperature `ϑ0` (measured disturbance), °C.
    pub feed_temperature: f64,
    info: ModelInfo,
}

/// Which end of a parameter's published uncertainty interval to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CstrExtreme {
    /// The nominal value.
    Nominal,
    /// `nominal + uncertainty`.
    Plus,
    /// `nominal − uncertainty`.
    Minus,
}

/// Names of the parameters with a published uncertainty (Table 1 of the study).
pub const UNCERTAIN_PARAMETERS: [&str; 8] =
    ["k10", "k20", "k30", "dh_ab", "dh_bc", "dh_ad", "kw", "cp_k"];

impl Default for Cstr {
    fn default() -> Self {
        Self {
            k10: 1.287e12,
            k20: 1.287e12,
            k30: 9.043e9,
            e1: -9758.3,
            e2: -9758.3,
            e3: -8560.0,
            dh_ab: 4.2,
            dh_bc: -11.0,
            dh_ad: -41.85,
            rho: 0.9342,
            cp: 3.01,
            kw: 4032.0,
            area: 0.215,
            volume: 10.0,
            coolant_mass: 5.0,
            coolant_cp: 2.0,
            feed_concentration: 5.10,
            feed_temperature: 104.9,
            info: ModelInfo {
                name: "cstr".into(),
                states: Self::signals(),
                inputs: vec![
                    Signal::new("dilution", "1/h", "specific feed flow V̇/V_R"),
                    Signal::new("Q_K", "kJ/h", "heat removed by the jacket Q̇_K"),
                ],
                outputs: Self::signals(),
                seconds_per_time_unit: 3600.0,
            },
        }
    }
}

impl Cstr {
    fn signals() -> Vec<Signal> {
        vec![
            Signal::new("c_A", "mol/l", "concentration of A"),
            Signal::new("c_B", "mol/l", "concentration of B (the product)"),
            Signal::new("theta", "°C", "reactor temperature ϑ"),
            Signal::new("theta_K", "°C", "coolant temperature ϑ_K"),
        ]
    }

    /// Moves one parameter of [`UNCERTAIN_PARAMETERS`] to an end of its uncertainty interval.
    pub fn set_extreme(&mut self, name: &str, extreme: CstrExtreme) -> Result<(), ModelError> {
        let parameter = self
            .parameters()
            .into_iter()
            .find(|p| p.name == name)
            .ok_or_else(|| super::unknown("cstr", name, &self.parameters()))?;
        let Some(delta) = parameter.uncertainty else {
            return Err(ModelError::InvalidParameter {
                name: name.to_string(),
                value: parameter.value,
                accepted: format!(
                    "a parameter with a published uncertainty: {}",
                    UNCERTAIN_PARAMETERS.join(", ")
                ),
            });
        };
        let value = match extreme {
            CstrExtreme::Nominal => parameter.nominal,
            CstrExtreme::Plus => parameter.nominal + delta,
            CstrExtreme::Minus => parameter.nominal - delta,
        };
        self.set_parameter(name, value)
    }
}

impl ContinuousDynamics for Cstr {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]) {
        let (ca, cb, theta, theta_k) = (x[0], x[1], x[2], x[3]);
        let (dilution, q_k) = (u[0], u[1]);
        let inv_t = (theta + KELVIN_OFFSET).recip();
        let arrhenius_1 = (inv_t * self.e1).exp();
        // E1 = E2 in the published parameters: one exponential serves both rates.
        let arrhenius_2 = if self.e2.to_bits() == self.e1.to_bits() {
            arrhenius_1
        } else {
            (inv_t * self.e2).exp()
        };
        let k1 = arrhenius_1 * self.k10;
        let k2 = arrhenius_2 * self.k20;
        let k3 = (inv_t * self.e3).exp() * self.k30;
        let r1 = k1 * ca;
        let r2 = k2 * cb;
        let r3 = k3 * ca * ca;
        let rho_cp = self.rho * self.cp;
        let kwa = self.kw * self.area;
        dx[0] = dilution * (S::from(self.feed_concentration) - ca) - r1 - r3;
        dx[1] = -dilution * cb + r1 - r2;
        dx[2] = dilution * (S::from(self.feed_temperature) - theta)
            - (r1 * self.dh_ab + r2 * self.dh_bc + r3 * self.dh_ad) / rho_cp
            + (theta_k - theta) * (kwa / (rho_cp * self.volume));
        dx[3] = (q_k + (theta - theta_k) * kwa) / (self.coolant_mass * self.coolant_cp);
    }

    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        y.copy_from_slice(x);
    }

    fn outputs_are_states(&self) -> bool {
        true
    }

    fn parameters(&self) -> Vec<Parameter> {
        let p = Parameter::new;
        vec![
            p("k10", self.k10, "1/h", "pre-exponential factor k10")
                .with_nominal(1.287e12)
                .with_uncertainty(0.04e12),
            p("k20", self.k20, "1/h", "pre-exponential factor k20")
                .with_nominal(1.287e12)
                .with_uncertainty(0.04e12),
            p("k30", self.k30, "l/(mol h)", "pre-exponential factor k30")
                .with_nominal(9.043e9)
                .with_uncertainty(0.27e9),
            p("e1", self.e1, "K", "activation temperature E1").with_nominal(-9758.3),
            p("e2", self.e2, "K", "activation temperature E2").with_nominal(-9758.3),
            p("e3", self.e3, "K", "activation temperature E3").with_nominal(-8560.0),
            p("dh_ab", self.dh_ab, "kJ/mol", "reaction enthalpy ΔH_AB")
                .with_nominal(4.2)
                .with_uncertainty(2.36),
            p("dh_bc", self.dh_bc, "kJ/mol", "reaction enthalpy ΔH_BC")
                .with_nominal(-11.0)
                .with_uncertainty(1.92),
            p("dh_ad", self.dh_ad, "kJ/mol", "reaction enthalpy ΔH_AD")
                .with_nominal(-41.85)
                .with_uncertainty(1.41),
            p("rho", self.rho, "kg/l", "density ρ").with_nominal(0.9342),
            p("cp", self.cp, "kJ/(kg K)", "heat capacity C_p").with_nominal(3.01),
            p(
                "kw",
                self.kw,
                "kJ/(h m^2 K)",
                "heat transfer coefficient k_w (k_w A_R = 866.88 ± 25.8)",
            )
            .with_nominal(4032.0)
            .with_uncertainty(120.0),
            p("area", self.area, "m^2", "jacket surface A_R").with_nominal(0.215),
            p("volume", self.volume, "l", "reactor volume V_R").with_nominal(10.0),
            p("m_k", self.coolant_mass, "kg", "coolant mass m_K").with_nominal(5.0),
            p(
                "cp_k",
                self.coolant_cp,
                "kJ/(kg K)",
                "coolant heat capacity C_PK",
            )
            .with_nominal(2.0)
            .with_uncertainty(0.05),
            p(
                "c_a0",
                self.feed_concentration,
                "mol/l",
                "feed concentration c_A0 (unmeasured disturbance)",
            )
            .with_nominal(5.10),
            p(
                "theta0",
                self.feed_temperature,
                "°C",
                "feed temperature ϑ0 (measured disturbance)",
            )
            .with_nominal(104.9),
        ]
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        use super::{finite, positive};
        match name {
            "k10" => self.k10 = positive(name, value)?,
            "k20" => self.k20 = positive(name, value)?,
            "k30" => self.k30 = positive(name, value)?,
            "e1" => self.e1 = finite(name, value)?,
            "e2" => self.e2 = finite(name, value)?,
            "e3" => self.e3 = finite(name, value)?,
            "dh_ab" => self.dh_ab = finite(name, value)?,
            "dh_bc" => self.dh_bc = finite(name, value)?,
            "dh_ad" => self.dh_ad = finite(name, value)?,
            "rho" => self.rho = positive(name, value)?,
            "cp" => self.cp = positive(name, value)?,
            "kw" => self.kw = positive(name, value)?,
            "area" => self.area = positive(name, value)?,
            "volume" => self.volume = positive(name, value)?,
            "m_k" => self.coolant_mass = positive(name, value)?,
            "cp_k" => self.coolant_cp = positive(name, value)?,
            "c_a0" => self.feed_concentration = finite(name, value)?,
            "theta0" => self.feed_temperature = finite(name, value)?,
            _ => return Err(super::unknown("cstr", name, &self.parameters())),
        }
        Ok(())
    }
}
