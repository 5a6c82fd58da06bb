//! Model layer: continuous and discrete dynamics, discretisation, Jacobians.

mod counted;
mod discrete;
mod discretized;
mod dynamics;
mod exact;
mod finite;
mod generic;
mod info;
mod integrator;
mod jacobian;
pub(crate) mod rollout;
mod scalar;
mod tangent;

pub use counted::{Counted, Evaluations, ModelCounts};
pub use discrete::DiscreteModel;
pub use discretized::Discretized;
pub use dynamics::{ContinuousDynamics, DiscreteDynamics};
pub use exact::ExactDiscrete;
pub(crate) use finite::all_finite;
pub use info::{ModelInfo, Parameter, Signal};
pub use integrator::Integrator;
pub use jacobian::{
    continuous_jacobians, finite_difference_jacobians, finite_difference_jacobians_scaled,
    finite_difference_output_jacobian,
};
pub use scalar::{Real, Scalar};
