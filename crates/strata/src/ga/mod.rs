//! The real-coded genetic algorithm of the lexicographic chapter (SPEC A.4), independent of the
//! control problem: it maximises a fitness over a box-initialised real vector.
//!
//! One run: initialise `M` individuals uniformly inside the feasible set (Step 1), then per
//! generation create `M` offspring by linear crossover with coefficient `λ` plus Gaussian
//! mutation, eq. (10) (Step 2), evaluate them, an infeasible one dies (lethal penalty) (Step 3),
//! keep the best `M` of the `2M` (Step 4), stop after the set number of generations and return
//! the best (Step 5). The random stream is a [`rand_chacha::ChaCha8Rng`] owned by the caller,
//! so one seed gives bit-identical results; the algorithm is sequential inside a run.

mod operators;
mod optimiser;
mod population;
mod settings;

pub use optimiser::{GaOutcome, GaProblem, GeneticOptimiser};
pub use population::Population;
pub use settings::GaSettings;
