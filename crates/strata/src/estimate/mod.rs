//! Estimation: the EPSAC disturbance model (the model run in parallel with the plant).

mod disturbance;

pub use disturbance::{DisturbanceFilter, ParallelModelDisturbance};
