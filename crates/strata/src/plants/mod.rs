//! The benchmark plants of the two reproduced works, one file each, and a catalogue that builds
//! them by name.

mod catalogue;
mod chemostat;
mod cstr;
mod exothermic_cstr;
mod quadruple_tank;
mod robot;
mod two_tank;

pub use catalogue::{PlantKind, PlantSpec};
pub use chemostat::Chemostat;
pub use cstr::{Cstr, CstrExtreme, UNCERTAIN_PARAMETERS};
pub use exothermic_cstr::ExothermicCstr;
pub use quadruple_tank::QuadrupleTank;
pub use robot::Robot;
pub use two_tank::{OUTFLOW_COEFFICIENT, OUTFLOW_COEFFICIENT_AS_PRINTED, TwoTank};

use crate::error::ModelError;

/// Checks that a parameter value is finite.
pub(crate) fn finite(name: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::InvalidParameter {
            name: name.to_string(),
            value,
            accepted: "a finite number".into(),
        })
    }
}

/// Checks that a parameter value is finite and strictly positive.
pub(crate) fn positive(name: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::InvalidParameter {
            name: name.to_string(),
            value,
            accepted: "a finite number > 0".into(),
        })
    }
}

/// Reads a 0/1 switch.
pub(crate) fn switch(name: &str, value: f64) -> Result<bool, ModelError> {
    match value {
        v if v.to_bits() == 0.0f64.to_bits() => Ok(false),
        v if v.to_bits() == 1.0f64.to_bits() => Ok(true),
        _ => Err(ModelError::InvalidParameter {
            name: name.to_string(),
            value,
            accepted: "0 (off) or 1 (on)".into(),
        }),
    }
}

pub(crate) fn unknown(model: &str, name: &str, params: &[crate::model::Parameter]) -> ModelError {
    ModelError::UnknownParameter {
        model: model.to_string(),
        name: name.to_string(),
        known: params
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
    }
}
