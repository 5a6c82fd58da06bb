//! Whether a buffer of numbers is finite: the test every rollout, Jacobian and QP input
//! passes before it is used.

/// Whether every value is finite, taken in blocks without an early exit so that the test
/// vectorises (it runs on every rollout, every Jacobian and every QP).
pub(crate) fn all_finite(values: &[f64]) -> bool {
    values
        .chunks(64)
        .all(|block| block.iter().fold(true, |ok, v| ok & v.is_finite()))
}
