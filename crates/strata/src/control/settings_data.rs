//! Settings as data: how the settings structs read their choices by name and their time
//! budgets in seconds from any serde format (the scenario files are TOML). A refused value's
//! message ends with `; accepted: …`, which the scenario layer turns into its own `accepted`.

use std::time::Duration;

use serde::de::{Deserialize, Deserializer, Error};

use super::lmga::{InputPriority, Optimiser};
use super::nmpc::{HessianApproximation, NlpSolver, StepTest};
use crate::predict::{GradientMethod, SensitivityMethod};
use crate::solve::qp::QpBackend;

/// A choice read by its name (`from_name`), or an error listing the `accepted` names.
fn by_name<'de, D: Deserializer<'de>, T>(
    deserializer: D,
    from_name: impl Fn(&str) -> Option<T>,
    accepted: &str,
) -> Result<T, D::Error> {
    let name = String::deserialize(deserializer)?;
    from_name(&name)
        .ok_or_else(|| D::Error::custom(format!("unknown choice `{name}`; accepted: {accepted}")))
}

/// Implements `Deserialize` of a choice by its `from_name`.
macro_rules! choice_by_name {
    ($type:ty, $accepted:expr) => {
        impl<'de> Deserialize<'de> for $type {
            fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                by_name(deserializer, <$type>::from_name, $accepted)
            }
        }
    };
}

choice_by_name!(SensitivityMethod, "lti, ltv, ltv_directional, perturbation");
choice_by_name!(GradientMethod, "adjoint, forward");
choice_by_name!(HessianApproximation, "hybrid, gauss_newton, bfgs");
choice_by_name!(NlpSolver, "sqp, panoc, rti");
choice_by_name!(StepTest, "contraction, step");
choice_by_name!(QpBackend, "automatic, active_set, clarabel");

impl<'de> Deserialize<'de> for Optimiser {
    /// `genetic`, or `grid` with [`Optimiser::DEFAULT_GRID_POINTS`] points.
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        by_name(
            deserializer,
            |name| match name {
                "genetic" => Some(Self::Genetic),
                "grid" => Some(Self::Grid {
                    points: Self::DEFAULT_GRID_POINTS,
                }),
                _ => None,
            },
            "genetic, grid",
        )
    }
}

impl<'de> Deserialize<'de> for InputPriority {
    /// The inputs in priority order, by index.
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Vec::<usize>::deserialize(deserializer).map(Self::Ordered)
    }
}

/// Largest time budget accepted, seconds (a larger one is a typo, and would overflow a
/// deadline).
const MAX_SECONDS: f64 = 1e9;

/// A time budget `t` in seconds, `0 < t < 1e9`, as `Some(Duration)`; for a field
/// `Option<Duration>` that is `None` when absent (`#[serde(default)]`).
pub(crate) fn seconds<'de, D: Deserializer<'de>>(
    deserializer: D,
) -> Result<Option<Duration>, D::Error> {
    let s = f64::deserialize(deserializer)?;
    if s.is_finite() && s > 0.0 && s < MAX_SECONDS {
        Ok(Some(Duration::from_secs_f64(s)))
    } else {
        Err(D::Error::custom(format!(
            "{s} s is not accepted; accepted: a time budget in seconds, 0 < t < 1e9"
        )))
    }
}

/// `n` as a `u64`, saturating (for work estimates).
pub(crate) fn as_u64(n: usize) -> u64 {
    u64::try_from(n).unwrap_or(u64::MAX)
}
