//! `kind = "epsac"`: the problem of `[problem]` solved by nonlinear EPSAC (SPEC B.3): its
//! tracking objective, or its priority levels exactly (the lexicographic QP). Every key is
//! optional; defaults are those of [`EpsacSettings`]:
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
//! # with [[problem.levels]]: how much a lower level may cost a higher one's optimum
//! # priority_tolerance = { relative = 1e-6, absolute = 1e-6 }
//! # level_solver = "automatic"     # automatic (exact over one decision) | qp
//! ```

use super::super::error::Problems;
use super::super::{BuildContext, BuiltController, ScenarioError, limits, tables};
use super::SettingsContext;
use crate::control::{EpsacController, EpsacSettings, TrackingQpSettings};

/// Reads the `epsac` keys of `table` (flat: EPSAC's own and the tracking QP's), every error
/// kept in `problems`; with the bounds known, the input scales are completed and the settings
/// checked.
pub(super) fn parse(
    table: &toml::Table,
    context: &SettingsContext<'_>,
    problems: &mut Problems,
) -> EpsacSettings {
    let mut table = table.clone();
    super::resolve_input_scaling(&mut table, context.info, problems);
    let shared = tables::fields_of::<TrackingQpSettings>();
    let keys = super::accepted_keys("epsac", &[tables::fields_of::<EpsacSettings>(), shared]);
    let (tracking, own) = tables::split(&table, shared);
    let mut settings: EpsacSettings = tables::read(&own, "controller", &keys, problems);
    settings.tracking = tables::read(&tracking, "controller", &keys, problems);
    super::limited(
        settings.max_iterations,
        limits::MAX_ITERATIONS,
        "controller.max_iterations",
        problems,
    );
    if let Some(bounds) = context.bounds {
        super::fill_input_scaling(&mut settings.tracking, bounds);
        super::keep_control_errors(settings.problems(context.info), problems);
    }
    settings
}

/// The EPSAC controller of `settings` on the scenario's problem.
pub(super) fn build(
    settings: &EpsacSettings,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let problem = super::problem(context, "epsac")?;
    let mut controller = EpsacController::new(
        problem.clone(),
        settings.clone(),
        context.initial_state.to_vec(),
    )
    .map_err(super::control_error)?;
    if let Some(estimator) = context.estimator {
        controller = controller.with_estimator(estimator.clone_box());
    }
    Ok(BuiltController {
        controller: Box::new(controller),
        annotations: Vec::new(),
    })
}
