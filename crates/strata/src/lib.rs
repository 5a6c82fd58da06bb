//! # strata — nonlinear model predictive control
//!
//! strata states a nonlinear plant `x(k+1) = F(x(k), u(k))`, `y = g(x)` (or a continuous
//! `ẋ = f(x, u)` discretised over the sample time), its bounds
//! `u_min ≤ u ≤ u_max`, `Δu_min ≤ Δu ≤ Δu_max`, `y_min ≤ y ≤ y_max`, and goals, and runs
//! controllers on it in closed-loop simulation.
//!
//! The library never prints and never exits; the `strata` binary owns files and the terminal.
//!
//! One [`ControlProblem`](problem::ControlProblem) — the model, the horizons, the input
//! parametrisation, the bounds (each output bound hard or soft) and the objective (tracking,
//! or prioritised goals) — is solved by any controller that can: the GA of the lexicographic
//! chapter ([`LmgaController`](control::LmgaController)) or nonlinear EPSAC
//! ([`EpsacController`](control::EpsacController)). Each predicts from an
//! [`Estimator`](estimate::Estimator)'s estimate, never from the plant's true state.
//!
//! ## Quick start
//! ```
//! use strata::control::{EpsacController, EpsacSettings};
//! use strata::plants::{PlantKind, PlantSpec};
//! use strata::problem::{ControlProblem, Horizon, Objective, Tracking};
//! use strata::sim::Simulation;
//!
//! let plant = PlantSpec::new(PlantKind::Robot).build().unwrap();
//! let mut problem = ControlProblem::new(plant.clone(), Objective::Tracking(Tracking::default()));
//! problem.horizon = Horizon::new(10, 2);
//! problem.bounds = strata::catalogue::robot_bounds();
//! let x0 = vec![0.0, 0.5, 0.0, 0.0];
//! let mut epsac = EpsacController::new(problem, EpsacSettings::default(), x0.clone()).unwrap();
//! let sim = Simulation::new(plant, x0, vec![0.0, 0.0], 50)
//!     .unwrap()
//!     .with_reference("r", 0.8)
//!     .unwrap();
//! let outcome = sim.run(&mut epsac);
//! assert!(outcome.error.is_none());
//! assert_eq!(outcome.trajectory.len(), 50);
//! ```
#![deny(missing_docs)]

pub mod analysis;
pub mod bench;
mod bounds;
pub mod catalogue;
pub mod control;
pub mod equations;
pub mod error;
pub mod estimate;
pub mod figure;
pub mod ga;
pub mod io;
pub mod model;
mod number;
pub mod observation;
pub mod online;
pub mod parametrize;
pub mod plants;
pub mod predict;
pub mod problem;
pub mod scenario;
pub mod sim;
pub mod solve;
pub mod sweep;

mod strata_error;

/// The README's code blocks, compiled and run as documentation tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
mod readme {}

pub use error::{ControlError, ModelError, SimError};
pub use strata_error::StrataError;
