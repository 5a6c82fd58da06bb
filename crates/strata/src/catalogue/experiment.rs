//! A registered experiment and what it produces.

use super::Check;
use crate::figure::Figure;
use crate::strata_error::StrataError;

/// What one experiment produced.
#[derive(Debug, Clone, Default)]
pub struct ExperimentResult {
    /// Comparisons with published or derived numbers.
    pub checks: Vec<Check>,
    /// Figures to render and link from the report.
    pub figures: Vec<Figure>,
    /// Findings worth a sentence in the report (honest deviations, choices).
    pub notes: Vec<String>,
}

/// A registered experiment.
#[derive(Debug, Clone, Copy)]
pub struct Experiment {
    /// Short identifier (`cstr-model`).
    pub id: &'static str,
    /// Title for the report.
    pub title: &'static str,
    /// Runs it.
    pub run: fn() -> Result<ExperimentResult, StrataError>,
}
