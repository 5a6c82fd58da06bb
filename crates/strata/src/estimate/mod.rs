//! Estimation between the plant and the controllers: every controller predicts from an
//! [`Estimator`]'s state estimate `x̂(k)` plus its output offset, and never reads the plant's
//! true state itself (do-mpc's estimator seam).
//!
//! - [`StateFeedback`]: the plant's true state (the only estimator that reads it).
//! - [`OutputsAsStates`]: the measured outputs are the states (a model whose outputs are its
//!   states, by name).
//! - [`OneStepCompensation`]: the chapter's feedback compensation `e(k) = y(k) − ŷ(k|k−1)`
//!   added to every prediction (SPEC A.4, Step 3).
//! - [`ExtendedKalmanFilter`]: the extended Kalman filter on the controller's model, with
//!   parameters augmented as random walks (SPEC B.6).
//! - [`OutputDisturbance`]: EPSAC's model run in parallel with the plant and the disturbance
//!   `n = y − x`, integrating or filtered (SPEC B.4).
//!
//! The estimators with a model of their own apply measured disturbances to it
//! ([`MeasuredDisturbances`]).

mod disturbance;
mod ekf;
mod estimator;
mod measured;
mod one_step;
mod output_disturbance;
mod state;

pub use disturbance::{DisturbanceFilter, ParallelModelDisturbance};
pub use ekf::{EkfSettings, ExtendedKalmanFilter};
pub use estimator::{EstimateStatus, Estimator};
pub use measured::MeasuredDisturbances;
pub use one_step::{OneStepCompensation, StateSource};
pub use output_disturbance::OutputDisturbance;
pub use state::{OutputsAsStates, StateFeedback};
