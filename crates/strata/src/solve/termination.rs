//! When an iterative step solver stops: the tolerance, the iteration cap and the deadline of
//! the sample, one rule for EPSAC's iteration, the SQP and PANOC (argmin's termination
//! criteria, kept apart from the algorithms).

use std::time::{Duration, Instant};

/// The stopping rule of one sample's iterative solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Termination {
    /// Convergence tolerance `ε` on the solver's own measure (EPSAC: `Σ(δu/s)²`; the SQP: the
    /// largest scaled step; PANOC: `γ·‖fpr‖`).
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// The end of the sample's time budget (none: unbounded).
    pub deadline: Option<Instant>,
}

impl Termination {
    /// The iterations to run, `1..=max_iterations`.
    pub fn iterations(&self) -> std::ops::RangeInclusive<usize> {
        1..=self.max_iterations
    }

    /// Whether the budget is spent before `iteration` starts (the first iteration always
    /// runs, so that a step past its deadline still answers with an iterate).
    pub fn out_of_time(&self, iteration: usize) -> bool {
        iteration > 1 && self.deadline.is_some_and(|t| Instant::now() >= t)
    }

    /// Whether `measure` is below the tolerance.
    pub fn converged(&self, measure: f64) -> bool {
        measure < self.tolerance
    }

    /// The time left until the deadline (none: unbounded; zero once it has passed).
    pub fn time_left(&self) -> Option<Duration> {
        self.deadline
            .map(|t| t.saturating_duration_since(Instant::now()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_iteration_runs_past_the_deadline_and_the_second_does_not() {
        let past = Termination {
            tolerance: 1e-6,
            max_iterations: 5,
            deadline: Some(Instant::now()),
        };
        assert!(!past.out_of_time(1));
        assert!(past.out_of_time(2));
        assert_eq!(past.time_left(), Some(Duration::ZERO));
        let unbounded = Termination {
            deadline: None,
            ..past
        };
        assert!(!unbounded.out_of_time(2));
        assert_eq!(unbounded.iterations().count(), 5);
        assert!(unbounded.converged(1e-7) && !unbounded.converged(1e-6));
    }
}
