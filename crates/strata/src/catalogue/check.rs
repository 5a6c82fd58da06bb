//! One comparison of a measured number with a published, derived, fitted or chosen one.

use crate::analysis::reduce::is_nan_free;

/// Where a check's expected value (or limit) comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SourceKind {
    /// Not stated yet: every check of the catalogue states its source (a test enforces it).
    #[default]
    Unstated,
    /// A number printed in one of the two works, or a claim made there (SPEC A, B).
    Published,
    /// Computed from published equations or parameters (a formula, an equilibrium, a
    /// consequence of the model), not printed as such.
    Derived,
    /// A threshold or reference chosen in this project (a tolerance, a window, a limit), with
    /// its reason.
    Chosen,
    /// A published number that a setting of this project was fitted to (a parameter tuned
    /// until the run reproduces it): the check confirms the fit, it cannot test a claim.
    Fitted,
}

impl SourceKind {
    /// The lower-case name written to `checks.json` (`published`, `derived`, `chosen`,
    /// `fitted`, `unstated`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Unstated => "unstated",
            Self::Published => "published",
            Self::Derived => "derived",
            Self::Chosen => "chosen",
            Self::Fitted => "fitted",
        }
    }
}

/// The source of a check's expected value: its kind and where exactly it comes from (the SPEC
/// section and figure, the derivation, or the reason for the choice).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Source {
    /// Published, derived, chosen or fitted.
    pub kind: SourceKind,
    /// The citation, the derivation or the reason.
    pub detail: String,
}

/// A check: `pass` says whether `measured` is within `tolerance` of `expected` in the sense of
/// `comparison`. A non-finite `measured` never passes.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Unique name, `experiment/what`.
    pub name: String,
    /// Published, derived, fitted or chosen value (see `source`).
    pub expected: f64,
    /// Value measured by this run.
    pub measured: f64,
    /// Tolerance in the sense of `comparison`.
    pub tolerance: f64,
    /// Whether the check passed.
    pub pass: bool,
    /// How the numbers are compared: `abs` (|m − e| ≤ tol), `rel` (|m − e| ≤ tol·|e|),
    /// `at_most` (m ≤ e + tol), `at_least` (m ≥ e − tol), `holds` (a condition: e = 1, m = 1 or 0).
    pub comparison: &'static str,
    /// Where the numbers come from, the window used, anything a reader needs.
    pub detail: String,
    /// Where `expected` comes from.
    pub source: Source,
}

/// Whether `measured` passes against `expected` and `tolerance` in the sense of `comparison`
/// (see [`Check::comparison`]); false for a non-finite `measured`, a NaN `expected` or
/// `tolerance`, and an unknown comparison. Every constructor of [`Check`] decides `pass` with
/// this function, so a check can be re-evaluated with another measured value
/// ([`Check::with_measured`]).
pub fn passes(comparison: &str, expected: f64, measured: f64, tolerance: f64) -> bool {
    if !measured.is_finite() || !is_nan_free(&[expected, tolerance]) {
        return false;
    }
    match comparison {
        "abs" => (measured - expected).abs() <= tolerance,
        "rel" => (measured - expected).abs() <= tolerance * expected.abs(),
        "at_most" => measured <= expected + tolerance,
        "at_least" => measured >= expected - tolerance,
        "holds" => measured.to_bits() == 1.0f64.to_bits(),
        _ => false,
    }
}

impl Check {
    fn make(
        name: &str,
        expected: f64,
        measured: f64,
        tolerance: f64,
        comparison: &'static str,
    ) -> Self {
        Self {
            name: name.to_string(),
            expected,
            measured,
            tolerance,
            pass: passes(comparison, expected, measured, tolerance),
            comparison,
            detail: String::new(),
            source: Source::default(),
        }
    }

    /// Passes when `|measured − expected| ≤ tolerance`.
    pub fn absolute(name: &str, expected: f64, measured: f64, tolerance: f64) -> Self {
        Self::make(name, expected, measured, tolerance, "abs")
    }

    /// Passes when `|measured − expected| ≤ tolerance·|expected|`.
    pub fn relative(name: &str, expected: f64, measured: f64, tolerance: f64) -> Self {
        Self::make(name, expected, measured, tolerance, "rel")
    }

    /// Passes when `measured ≤ limit`.
    pub fn at_most(name: &str, limit: f64, measured: f64) -> Self {
        Self::make(name, limit, measured, 0.0, "at_most")
    }

    /// Passes when `measured ≥ limit`.
    pub fn at_least(name: &str, limit: f64, measured: f64) -> Self {
        Self::make(name, limit, measured, 0.0, "at_least")
    }

    /// Passes when `condition` holds (expected 1, measured 1 or 0).
    pub fn holds(name: &str, condition: bool) -> Self {
        let measured = if condition { 1.0 } else { 0.0 };
        Self::make(name, 1.0, measured, 0.0, "holds")
    }

    /// The same check with another measured value, decided by the same rule ([`passes`]).
    /// The mutation tests use it to show that every check can fail.
    pub fn with_measured(&self, measured: f64) -> Self {
        let mut check = self.clone();
        check.measured = measured;
        check.pass = passes(self.comparison, self.expected, measured, self.tolerance);
        check
    }

    /// Adds an explanation.
    pub fn with_detail(mut self, detail: impl Into<String>) -> Self {
        self.detail = detail.into();
        self
    }

    /// The expected value is printed in one of the works; `citation` says where (SPEC section,
    /// figure, table).
    pub fn published(self, citation: impl Into<String>) -> Self {
        self.with_source(SourceKind::Published, citation)
    }

    /// The expected value is computed from published equations or parameters; `derivation`
    /// says how.
    pub fn derived(self, derivation: impl Into<String>) -> Self {
        self.with_source(SourceKind::Derived, derivation)
    }

    /// The expected value or limit is chosen here; `reason` says why.
    pub fn chosen(self, reason: impl Into<String>) -> Self {
        self.with_source(SourceKind::Chosen, reason)
    }

    /// The expected value is a published number that a setting was fitted to; `fit` says
    /// which setting and how, so that a reader does not take the check for a confirmation.
    pub fn fitted(self, fit: impl Into<String>) -> Self {
        self.with_source(SourceKind::Fitted, fit)
    }

    fn with_source(mut self, kind: SourceKind, detail: impl Into<String>) -> Self {
        self.source = Source {
            kind,
            detail: detail.into(),
        };
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_never_passes_any_comparison() {
        for comparison in ["abs", "rel", "at_most", "at_least", "holds"] {
            assert!(!passes(comparison, 1.0, f64::NAN, 0.5), "{comparison}");
            assert!(!passes(comparison, f64::NAN, 1.0, 0.5), "{comparison}");
            assert!(!passes(comparison, 1.0, 1.0, f64::NAN), "{comparison}");
        }
        assert!(!passes("at_most", 1.0, f64::NEG_INFINITY, 0.0));
        assert!(!passes("at_least", 1.0, f64::INFINITY, 0.0));
    }

    #[test]
    fn comparisons_decide_as_documented() {
        assert!(passes("abs", 1.0, 1.4, 0.5) && !passes("abs", 1.0, 1.6, 0.5));
        assert!(passes("rel", 10.0, 10.9, 0.1) && !passes("rel", 10.0, 11.1, 0.1));
        assert!(passes("at_most", 1.0, 1.0, 0.0) && !passes("at_most", 1.0, 1.1, 0.0));
        assert!(passes("at_least", 1.0, 1.0, 0.0) && !passes("at_least", 1.0, 0.9, 0.0));
        assert!(passes("holds", 1.0, 1.0, 0.0) && !passes("holds", 1.0, 0.0, 0.0));
        assert!(!passes("unknown", 1.0, 1.0, 1.0));
    }

    #[test]
    fn with_measured_reevaluates_and_keeps_the_rest() {
        let check = Check::absolute("x/y", 2.0, 2.1, 0.2).chosen("a test");
        assert!(check.pass);
        let moved = check.with_measured(3.0);
        assert!(!moved.pass);
        assert_eq!(moved.source, check.source);
        assert_eq!(moved.measured.to_bits(), 3.0f64.to_bits());
        assert!(!check.with_measured(f64::NAN).pass);
    }
}
