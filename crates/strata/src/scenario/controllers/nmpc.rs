//! `kind = "nmpc"`: the tracking problem of `[problem]` solved by single-shooting NMPC with an
//! SQP solver (SPEC B.2). Every key is optional; defaults are those of [`NmpcSettings`]:
//!
//! ```toml
//! [controller]
//! kind = "nmpc"
//! gradient = "adjoint"             # adjoint | forward
//! hessian = "gauss_newton"         # gauss_newton | bfgs
//! max_iterations = 50              # SQP iterations per sample
//! tolerance = 1e-6                 # stop when the largest scaled step is below it
//! armijo = 1e-4                    # sufficient decrease of the merit line search
//! min_step = 1e-6                  # smallest step length tried
//! hessian_regularisation = 1e-9    # relative diagonal shift of the move block of H
//! input_scaling = { T1 = 40.0 }    # s per input (default: width of the input bounds, else 1)
//! qp_backend = "automatic"         # automatic | active_set | clarabel
//! nlp_solver = "sqp"               # sqp | panoc (Optimization Engine; ALM with rate/output bounds)
//! panoc_max_iterations = 2000      # PANOC's iteration cap per sample (all ALM rounds together)
//! panoc_constraint_tolerance = 1e-6  # ALM: scaled rate and output rows met to this
//! panoc_max_outer_iterations = 20  # ALM: penalty and multiplier updates per sample
//! # max_duration = 0.01            # time budget per step, seconds (default: none)
//! ```

use std::collections::BTreeMap;

use serde::Deserialize;

use super::super::limits;
use super::super::{BuildContext, BuiltController, ScenarioError};
use crate::control::nmpc::NlpSolver;
use crate::control::{HessianApproximation, NmpcController, NmpcSettings};
use crate::predict::GradientMethod;
use crate::solve::qp::QpBackend;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NmpcSection {
    gradient: Option<String>,
    hessian: Option<String>,
    #[serde(default)]
    input_scaling: BTreeMap<String, f64>,
    max_iterations: Option<usize>,
    tolerance: Option<f64>,
    armijo: Option<f64>,
    min_step: Option<f64>,
    hessian_regularisation: Option<f64>,
    qp_backend: Option<String>,
    max_duration: Option<f64>,
    nlp_solver: Option<String>,
    panoc_max_iterations: Option<usize>,
    panoc_constraint_tolerance: Option<f64>,
    panoc_max_outer_iterations: Option<usize>,
}

fn choice<T>(
    value: &Option<String>,
    default: T,
    field: &str,
    parse: impl Fn(&str) -> Option<T>,
    accepted: &str,
) -> Result<T, ScenarioError> {
    match value {
        None => Ok(default),
        Some(name) => parse(name).ok_or_else(|| {
            ScenarioError::invalid(
                format!("controller.{field}"),
                format!("unknown choice `{name}`"),
                accepted,
            )
        }),
    }
}

pub(super) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let section: NmpcSection = super::section(table, "nmpc")?;
    let problem = super::problem(context, "nmpc")?;
    let defaults = NmpcSettings::default();
    let input_scaling = super::input_scaling(&section.input_scaling, context)?;
    let settings = NmpcSettings {
        gradient: choice(
            &section.gradient,
            defaults.gradient,
            "gradient",
            GradientMethod::from_name,
            "adjoint, forward",
        )?,
        hessian: choice(
            &section.hessian,
            defaults.hessian,
            "hessian",
            HessianApproximation::from_name,
            "gauss_newton, bfgs",
        )?,
        max_iterations: limits::at_most(
            section.max_iterations.unwrap_or(defaults.max_iterations),
            limits::MAX_ITERATIONS,
            "controller.max_iterations",
        )?,
        tolerance: section.tolerance.unwrap_or(defaults.tolerance),
        armijo: section.armijo.unwrap_or(defaults.armijo),
        min_step: section.min_step.unwrap_or(defaults.min_step),
        hessian_regularisation: section
            .hessian_regularisation
            .unwrap_or(defaults.hessian_regularisation),
        input_scaling,
        qp_backend: choice(
            &section.qp_backend,
            defaults.qp_backend,
            "qp_backend",
            QpBackend::from_name,
            "automatic, active_set, clarabel",
        )?,
        qp: defaults.qp,
        max_duration: super::duration(section.max_duration, "controller.max_duration")?,
        nlp_solver: choice(
            &section.nlp_solver,
            defaults.nlp_solver,
            "nlp_solver",
            NlpSolver::from_name,
            "sqp, panoc",
        )?,
        panoc_max_iterations: limits::at_most(
            section
                .panoc_max_iterations
                .unwrap_or(defaults.panoc_max_iterations),
            limits::MAX_PANOC_ITERATIONS,
            "controller.panoc_max_iterations",
        )?,
        panoc_constraint_tolerance: section
            .panoc_constraint_tolerance
            .unwrap_or(defaults.panoc_constraint_tolerance),
        panoc_max_outer_iterations: limits::at_most(
            section
                .panoc_max_outer_iterations
                .unwrap_or(defaults.panoc_max_outer_iterations),
            limits::MAX_ITERATIONS,
            "controller.panoc_max_outer_iterations",
        )?,
    };
    let mut controller =
        NmpcController::new(problem.clone(), settings, context.initial_state.to_vec())
            .map_err(super::control_error)?;
    if let Some(estimator) = context.estimator {
        controller = controller.with_estimator(estimator.clone_box());
    }
    Ok(BuiltController {
        controller: Box::new(controller),
        annotations: Vec::new(),
    })
}
