//! `kind = "epsac"`: the tracking problem of `[problem]` solved by nonlinear EPSAC
//! (SPEC B.3). Every key is optional; defaults are those of [`EpsacSettings`]:
//!
//! ```toml
//! [controller]
//! kind = "epsac"
//! sensitivity = "ltv"              # lti | ltv | ltv_directional | perturbation
//! max_iterations = 10              # EPSAC iterations per sample
//! tolerance = 1e-8                 # stop when Σ(δu/s)² < tolerance
//! hessian_regularisation = 1e-9    # relative diagonal shift of the move block of H
//! perturbation_step = 1e-6         # relative step of the perturbation / directional methods
//! input_scaling = { T1 = 40.0 }    # s per input (default: width of the input bounds, else 1)
//! qp_backend = "automatic"         # automatic | active_set | clarabel
//! # max_duration = 0.01            # time budget per step, seconds (default: none)
//! ```

use std::collections::BTreeMap;

use serde::Deserialize;

use super::super::limits;
use super::super::{BuildContext, BuiltController, ScenarioError};
use crate::control::{EpsacController, EpsacSettings, SensitivityMethod};
use crate::solve::qp::QpBackend;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EpsacSection {
    sensitivity: Option<String>,
    #[serde(default)]
    input_scaling: BTreeMap<String, f64>,
    max_iterations: Option<usize>,
    tolerance: Option<f64>,
    hessian_regularisation: Option<f64>,
    perturbation_step: Option<f64>,
    qp_backend: Option<String>,
    max_duration: Option<f64>,
}

pub(super) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let section: EpsacSection = super::section(table, "epsac")?;
    let problem = super::problem(context, "epsac")?;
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
    let input_scaling = super::input_scaling(&section.input_scaling, context)?;
    let settings = EpsacSettings {
        sensitivity,
        max_iterations: limits::at_most(
            section.max_iterations.unwrap_or(defaults.max_iterations),
            limits::MAX_ITERATIONS,
            "controller.max_iterations",
        )?,
        tolerance: section.tolerance.unwrap_or(defaults.tolerance),
        perturbation_step: section
            .perturbation_step
            .unwrap_or(defaults.perturbation_step),
        hessian_regularisation: section
            .hessian_regularisation
            .unwrap_or(defaults.hessian_regularisation),
        input_scaling,
        qp_backend,
        qp: defaults.qp,
        max_duration: super::duration(section.max_duration, "controller.max_duration")?,
    };
    let mut controller =
        EpsacController::new(problem.clone(), settings, context.initial_state.to_vec())
            .map_err(super::control_error)?;
    if let Some(estimator) = context.estimator {
        controller = controller.with_estimator(estimator.clone_box());
    }
    Ok(BuiltController {
        controller: Box::new(controller),
        annotations: Vec::new(),
    })
}
