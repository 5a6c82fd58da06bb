//! The prediction layer shared by every controller: how decisions become an input plan
//! ([`MovePlan`]), the rollout of the model over the horizon (one and a lockstep batch), and the
//! sensitivities of the predicted outputs to the decisions (exact through the integrator, or by
//! finite differences with one perturbation rule).

mod gradient;
mod move_plan;
mod receding;
mod sensitivity;
mod step_jacobians;

pub use crate::model::rollout::{rollout, rollout_lockstep};
pub use gradient::{
    GradientBuffers, GradientMethod, TrackingTerms, output_gradient_from_jacobians,
    tracking_gradient, tracking_gradient_from_jacobians, tracking_gradient_from_sensitivities,
};
pub use move_plan::MovePlan;
pub use receding::RecedingPlan;
pub use sensitivity::{
    PredictionDims, SensitivityBuffers, SensitivityMethod, output_sensitivities,
    output_sensitivities_from_jacobians, perturbation_steps, prediction_matrix,
};
pub use step_jacobians::StepJacobians;
