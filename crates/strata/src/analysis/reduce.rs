//! NaN-propagating reductions for checks and convergence tests.
//!
//! `f64::max(a, NaN)` returns `a`, so `fold(0.0, f64::max)` silently drops NaN: a computation
//! that failed would pass an `at_most` check with the value 0. Every reduction that feeds a
//! check or a convergence decision goes through these helpers instead, which return NaN as soon
//! as one element is NaN.

/// Largest element, NaN if any element is NaN, `−∞` for an empty sequence.
pub(crate) fn max_of(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for v in values {
        if v.is_nan() {
            return f64::NAN;
        }
        if v > best {
            best = v;
        }
    }
    best
}

/// Smallest element, NaN if any element is NaN, `+∞` for an empty sequence.
pub(crate) fn min_of(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut best = f64::INFINITY;
    for v in values {
        if v.is_nan() {
            return f64::NAN;
        }
        if v < best {
            best = v;
        }
    }
    best
}

/// Largest absolute value, NaN if any element is NaN, 0 for an empty sequence.
pub(crate) fn max_abs(values: impl IntoIterator<Item = f64>) -> f64 {
    max_of(values.into_iter().map(f64::abs).chain(std::iter::once(0.0)))
}

/// Largest element of a set that a check needs in full, and how many elements it saw: NaN
/// unless it saw exactly `needed` elements, at least one, none of them NaN. An empty or
/// partial set is not a measurement (a maximum over nothing is no evidence), so it fails every
/// comparison.
pub(crate) fn max_of_complete(
    values: impl IntoIterator<Item = f64>,
    needed: usize,
) -> (f64, usize) {
    let mut seen = 0;
    let largest = max_of(values.into_iter().inspect(|_| seen += 1));
    if seen == needed && seen > 0 {
        (largest, seen)
    } else {
        (f64::NAN, seen)
    }
}

/// Whether no element is NaN.
pub(crate) fn is_nan_free(values: &[f64]) -> bool {
    values.iter().all(|v| !v.is_nan())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_anywhere_gives_nan() {
        for values in [
            vec![f64::NAN, 1.0, 2.0],
            vec![1.0, f64::NAN, 2.0],
            vec![1.0, 2.0, f64::NAN],
        ] {
            assert!(max_of(values.iter().copied()).is_nan());
            assert!(min_of(values.iter().copied()).is_nan());
            assert!(max_abs(values.iter().copied()).is_nan());
            assert!(!is_nan_free(&values));
        }
        // The reduction it replaces drops the NaN.
        assert!(!(0..3).map(|_| f64::NAN).fold(0.0, f64::max).is_nan());
    }

    #[test]
    fn an_empty_or_partial_set_is_not_measured() {
        assert!(max_of_complete([], 0).0.is_nan());
        assert!(max_of_complete([], 3).0.is_nan());
        let (partial, seen) = max_of_complete([1.0, 2.0], 3);
        assert!(partial.is_nan() && seen == 2);
        assert!(max_of_complete([1.0, f64::NAN, 2.0], 3).0.is_nan());
        assert!(max_of_complete([1.0, 2.0, 0.5, 4.0], 3).0.is_nan());
        let (complete, seen) = max_of_complete([1.0, 2.0, 0.5], 3);
        assert!((complete - 2.0).abs() < 1e-15 && seen == 3);
    }

    #[test]
    fn finite_values_reduce_as_usual() {
        let values = [-3.0, 1.5, 2.0];
        assert!((max_of(values) - 2.0).abs() < 1e-15);
        assert!((min_of(values) + 3.0).abs() < 1e-15);
        assert!((max_abs(values) - 3.0).abs() < 1e-15);
        assert!(max_abs([]).abs() < 1e-15);
        assert!(max_of([]).is_infinite() && min_of([]).is_infinite());
        assert!(max_of([1.0, f64::INFINITY]).is_infinite());
    }
}
