//! NMPC with prioritised goals solved by a genetic algorithm: the LMGA (lexicographic) and
//! PSMGA (partially stratified) controllers of the lexicographic chapter (SPEC A.2–A.6).
//!
//! Per sample: take the estimator's state and output offset (by default the feedback
//! compensation `e(k) = y(k) − ŷ(k|k−1)`), the setpoint goals' reference trajectories, then run
//! the GA over the decision vector of the problem's
//! [`Parametrization`](crate::parametrize::Parametrization), each individual's fitness being the
//! combined fitness of the [`Priorities`](crate::problem::Priorities) over the compensated
//! prediction. Inputs of equal priority form one vector individual;
//! prioritised inputs are solved one after the other (SPEC A.5).

mod controller;
mod evaluator;
mod settings;

pub use controller::{GaInfo, GaSolver, GridOptimum, LmgaController};
pub use settings::{InputPriority, LmgaSettings, Optimiser};
