//! The steps of a run that did not end solved, counted per status.

use super::Trajectory;
use crate::control::ControlStatus;

/// Whether a step with this status counts as solved: `solved` or `open`.
pub fn counts_as_solved(status: ControlStatus) -> bool {
    matches!(status, ControlStatus::Solved | ControlStatus::Open)
}

/// The steps of a run that did not end solved (see [`counts_as_solved`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnsolvedSteps {
    /// Count per status, in the order the statuses first occur.
    pub counts: Vec<(ControlStatus, usize)>,
    /// Index of the first unsolved step.
    pub first: Option<usize>,
    /// Status of the first unsolved step.
    pub first_status: Option<ControlStatus>,
}

impl UnsolvedSteps {
    /// Counts the unsolved steps of `trajectory`.
    pub fn of(trajectory: &Trajectory) -> Self {
        let mut result = Self::default();
        for (k, step) in trajectory.steps.iter().enumerate() {
            result.push(k, step.status);
        }
        result
    }

    /// Counts step `k`, which ended with `status` (steps come in order).
    pub fn push(&mut self, k: usize, status: ControlStatus) {
        if counts_as_solved(status) {
            return;
        }
        if self.first.is_none() {
            self.first = Some(k);
            self.first_status = Some(status);
        }
        match self.counts.iter_mut().find(|(s, _)| *s == status) {
            Some((_, n)) => *n += 1,
            None => self.counts.push((status, 1)),
        }
    }

    /// Total number of unsolved steps.
    pub fn total(&self) -> usize {
        self.counts.iter().map(|(_, n)| n).sum()
    }

    /// `status = count` pairs, comma-separated (empty when every step is solved).
    pub fn describe(&self) -> String {
        self.counts
            .iter()
            .map(|(s, n)| format!("{} = {n}", s.as_str()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}
