//! `kind = "nmpc"`: the problem of `[problem]` solved by single-shooting NMPC with an SQP
//! solver (SPEC B.2): its tracking objective, or its priority levels exactly (hierarchical
//! Gauss–Newton steps, the SQP only). Every key is optional; defaults are those of
//! [`NmpcSettings`]:
//!
//! ```toml
//! [controller]
//! kind = "nmpc"
//! gradient = "adjoint"             # adjoint | forward
//! hessian = "hybrid"               # hybrid (Gauss-Newton, BFGS from it where it is slow) | gauss_newton | bfgs
//! hybrid_switch = 0.2              # hybrid: BFGS after a step lowering the merit by less than this fraction
//! hybrid_rate = 0.5                # hybrid: ... and longer than this fraction of the step before
//! # proximal_weight = 1e-6         # pull towards the previous plan (default: 1e-6 if some move weight is 0, else 0)
//! max_iterations = 50              # SQP iterations per sample
//! tolerance = 1e-6                 # stop when the largest scaled step is below it ...
//! step_test = "contraction"        # ... or the distance to the solution estimated from two full steps | step
//! # kkt_tolerance = 1e-8           # or when the QP's stationarity residual ||H·U||inf is (default: none)
//! armijo = 1e-4                    # sufficient decrease of the merit line search
//! min_step = 1e-6                  # smallest step length tried
//! hessian_regularisation = 1e-9    # relative diagonal shift of the move block of H
//! input_scaling = { T1 = 40.0 }    # s per input (default: width of the input bounds, else 1)
//! qp_backend = "automatic"         # automatic | active_set | clarabel
//! nlp_solver = "sqp"               # sqp | panoc (Optimization Engine; ALM with rate/output bounds) | rti (one QP per sample)
//! panoc_max_iterations = 2000      # PANOC's iteration cap per sample (all ALM rounds together)
//! panoc_constraint_tolerance = 1e-6  # ALM: scaled rate and output rows met to this
//! panoc_max_outer_iterations = 20  # ALM: penalty and multiplier updates per sample
//! # max_duration = 0.01            # time budget per step, seconds (default: none)
//! # with [[problem.levels]]: how much a lower level may cost a higher one's optimum
//! # priority_tolerance = { relative = 1e-6, absolute = 1e-6 }
//! # level_solver = "automatic"     # automatic (exact over one decision) | qp
//! ```

use super::super::error::Problems;
use super::super::{BuildContext, BuiltController, ScenarioError, limits, tables};
use super::SettingsContext;
use crate::control::{NmpcController, NmpcSettings, TrackingQpSettings};

/// Reads the `nmpc` keys of `table` (flat: NMPC's own and the tracking QP's), every error
/// kept in `problems`; with the bounds known, the input scales are completed and the settings
/// checked.
pub(super) fn parse(
    table: &toml::Table,
    context: &SettingsContext<'_>,
    problems: &mut Problems,
) -> NmpcSettings {
    let mut table = table.clone();
    super::resolve_input_scaling(&mut table, context.info, problems);
    let shared = tables::fields_of::<TrackingQpSettings>();
    let keys = super::accepted_keys("nmpc", &[tables::fields_of::<NmpcSettings>(), shared]);
    let (tracking, own) = tables::split(&table, shared);
    let mut settings: NmpcSettings = tables::read(&own, "controller", &keys, problems);
    settings.tracking = tables::read(&tracking, "controller", &keys, problems);
    for (value, limit, field) in [
        (
            settings.max_iterations,
            limits::MAX_ITERATIONS,
            "controller.max_iterations",
        ),
        (
            settings.panoc_max_iterations,
            limits::MAX_PANOC_ITERATIONS,
            "controller.panoc_max_iterations",
        ),
        (
            settings.panoc_max_outer_iterations,
            limits::MAX_ITERATIONS,
            "controller.panoc_max_outer_iterations",
        ),
    ] {
        super::limited(value, limit, field, problems);
    }
    if let Some(bounds) = context.bounds {
        super::fill_input_scaling(&mut settings.tracking, bounds);
        super::keep_control_errors(settings.problems(context.info), problems);
    }
    settings
}

/// The NMPC controller of `settings` on the scenario's problem.
pub(super) fn build(
    settings: &NmpcSettings,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let problem = super::problem(context, "nmpc")?;
    let mut controller = NmpcController::new(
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
