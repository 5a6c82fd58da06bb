//! Numerical solvers used by the controllers: the quadratic-programming layer.

pub mod qp;
