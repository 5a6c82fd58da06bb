//! `kind = "epsac"`: nonlinear EPSAC (SPEC B.3). Every key is optional; defaults are those of
//! [`EpsacSettings`]:
//!
//! ```toml
//! [controller]
//! kind = "epsac"
//! sensitivity = "ltv"              # lti | ltv | ltv_directional | perturbation
//! first_sample = 1                 # N1
//! prediction_horizon = 10          # N2
//! control_horizon = 2              # Nu
//! output_weights = { phi = 1.0 }   # γ per output (outputs not listed: 1)
//! move_weights = { T1 = 0.01 }     # λ per input (inputs not listed: 0)
//! input_scaling = { T1 = 40.0 }    # s per input (default: width of the input bounds, else 1)
//! max_iterations = 10              # EPSAC iterations per sample
//! tolerance = 1e-8                 # stop when Σ(δu/s)² < tolerance
//! slack_weight = 1e6               # ρ of the squared output-bound slack
//! slack_linear_weight = 1e3        # linear slack weight
//! disturbance_filter = 0.0         # c of C = 1 − c·q⁻¹ (0: n(t+k|t) = y(t) − x(t))
//! hessian_regularisation = 1e-9    # relative diagonal shift of the move block of H
//! perturbation_step = 1e-6         # relative step of the perturbation / directional methods
//! qp_backend = "automatic"         # automatic | active_set | clarabel
//! ```

use std::collections::BTreeMap;

use serde::Deserialize;

use super::super::names;
use super::super::{BuildContext, BuiltController, ScenarioError};
use crate::control::{EpsacController, EpsacSettings, SensitivityMethod};
use crate::estimate::DisturbanceFilter;
use crate::problem::TrackingCost;
use crate::solve::qp::QpBackend;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EpsacSection {
    sensitivity: Option<String>,
    first_sample: Option<usize>,
    prediction_horizon: Option<usize>,
    control_horizon: Option<usize>,
    #[serde(default)]
    output_weights: BTreeMap<String, f64>,
    #[serde(default)]
    move_weights: BTreeMap<String, f64>,
    #[serde(default)]
    input_scaling: BTreeMap<String, f64>,
    max_iterations: Option<usize>,
    tolerance: Option<f64>,
    slack_weight: Option<f64>,
    slack_linear_weight: Option<f64>,
    disturbance_filter: Option<f64>,
    hessian_regularisation: Option<f64>,
    perturbation_step: Option<f64>,
    qp_backend: Option<String>,
}

pub(super) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let section: EpsacSection = super::section(table, "epsac")?;
    let info = context.model.info();
    let defaults = EpsacSettings::default();
    let sensitivity = match &section.sensitivity {
        None => defaults.sensitivity,
        Some(name) => SensitivityMethod::from_name(name).ok_or_else(|| {
            ScenarioError::invalid(
                "controller.sensitivity",
                format!("unknown method `{name}`"),
                "lti, ltv, ltv_directional, perturbation",
            )
        })?,
    };
    let qp_backend = match &section.qp_backend {
        None => defaults.qp_backend,
        Some(name) => QpBackend::from_name(name).ok_or_else(|| {
            ScenarioError::invalid(
                "controller.qp_backend",
                format!("unknown backend `{name}`"),
                "automatic, active_set, clarabel",
            )
        })?,
    };
    let cost_defaults = TrackingCost::default();
    let cost = TrackingCost {
        first_sample: section.first_sample.unwrap_or(cost_defaults.first_sample),
        prediction_horizon: section
            .prediction_horizon
            .unwrap_or(cost_defaults.prediction_horizon),
        control_horizon: section
            .control_horizon
            .unwrap_or(cost_defaults.control_horizon),
        output_weights: names::partial(
            &info.outputs,
            &section.output_weights,
            "controller.output_weights",
            1.0,
        )?,
        move_weights: names::partial(
            &info.inputs,
            &section.move_weights,
            "controller.move_weights",
            0.0,
        )?,
        input_scaling: if section.input_scaling.is_empty() {
            Vec::new()
        } else {
            let scales = TrackingCost::default().input_scales(context.bounds);
            let given = names::partial(
                &info.inputs,
                &section.input_scaling,
                "controller.input_scaling",
                f64::NAN,
            )?;
            given
                .iter()
                .zip(scales)
                .map(|(g, d)| if g.is_nan() { d } else { *g })
                .collect()
        },
    };
    let disturbance = match section.disturbance_filter {
        None => defaults.disturbance,
        Some(c) if c.to_bits() == 0.0f64.to_bits() => DisturbanceFilter::Integrating,
        Some(c) => DisturbanceFilter::Filtered { c },
    };
    let settings = EpsacSettings {
        cost,
        sensitivity,
        max_iterations: section.max_iterations.unwrap_or(defaults.max_iterations),
        tolerance: section.tolerance.unwrap_or(defaults.tolerance),
        slack_weight: section.slack_weight.unwrap_or(defaults.slack_weight),
        slack_linear_weight: section
            .slack_linear_weight
            .unwrap_or(defaults.slack_linear_weight),
        perturbation_step: section
            .perturbation_step
            .unwrap_or(defaults.perturbation_step),
        hessian_regularisation: section
            .hessian_regularisation
            .unwrap_or(defaults.hessian_regularisation),
        disturbance,
        qp_backend,
        qp: defaults.qp,
    };
    let controller = EpsacController::new(
        context.model.clone_box(),
        context.bounds.clone(),
        settings,
    )
    .map_err(|e| match e {
        crate::error::ControlError::InvalidSetting {
            field,
            value,
            accepted,
        } => ScenarioError::invalid(
            format!("controller.{field}"),
            format!("{value} is not accepted"),
            accepted,
        ),
        other => ScenarioError::invalid("controller", other.to_string(), "valid EPSAC settings"),
    })?;
    Ok(BuiltController {
        controller: Box::new(controller),
        annotations: Vec::new(),
    })
}
