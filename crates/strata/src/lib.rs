//! # strata — nonlinear model predictive control
//!
//! strata states a nonlinear plant `x(k+1) = F(x(k), u(k))`, `y = g(x)` (or a continuous
//! `ẋ = f(x, u)` discretised over the sample time), its bounds
//! `u_min ≤ u ≤ u_max`, `Δu_min ≤ Δu ≤ Δu_max`, `y_min ≤ y ≤ y_max`, and goals, and runs
//! controllers on it in closed-loop simulation.
//!
//! The library never prints and never exits; the `strata` binary owns files and the terminal.
//!
//! ## Quick start
//! ```
//! use strata::control::HoldController;
//! use strata::plants::{PlantKind, PlantSpec};
//! use strata::problem::Bounds;
//! use strata::sim::Simulation;
//!
//! let plant = PlantSpec::new(PlantKind::TwoTank).build().unwrap();
//! let bounds = Bounds::unbounded(plant.info());
//! let sim = Simulation {
//!     plant,
//!     initial_state: vec![80.0, 0.0],
//!     initial_input: vec![20.0],
//!     initial_reference: vec![f64::NAN; 2],
//!     steps: 100,
//!     events: vec![],
//!     bounds,
//!     noise: None,
//! };
//! let mut hold = HoldController::new(vec![20.0]).unwrap();
//! let outcome = sim.run(&mut hold, &mut |_, _| {});
//! assert!(outcome.error.is_none());
//! assert_eq!(outcome.trajectory.len(), 100);
//! ```
#![deny(missing_docs)]

pub mod analysis;
pub mod catalogue;
pub mod control;
pub mod equations;
pub mod error;
pub mod estimate;
pub mod figure;
pub mod ga;
pub mod io;
pub mod model;
pub mod parametrize;
pub mod plants;
pub mod problem;
pub mod scenario;
pub mod sim;
pub mod solve;

/// The README's code blocks, compiled and run as documentation tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
mod readme {}

pub use error::{ControlError, ModelError, SimError, StrataError};
