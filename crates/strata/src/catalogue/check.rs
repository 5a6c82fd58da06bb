//! One comparison of a measured number with a published (or derived) one.

/// A check: `pass` says whether `measured` is within `tolerance` of `expected` in the sense of
/// `comparison`.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Unique name, `experiment/what`.
    pub name: String,
    /// Published or derived value.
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
}

impl Check {
    fn make(
        name: &str,
        expected: f64,
        measured: f64,
        tolerance: f64,
        comparison: &'static str,
        pass: bool,
    ) -> Self {
        Self {
            name: name.to_string(),
            expected,
            measured,
            tolerance,
            pass: pass && measured.is_finite(),
            comparison,
            detail: String::new(),
        }
    }

    /// Passes when `|measured − expected| ≤ tolerance`.
    pub fn absolute(name: &str, expected: f64, measured: f64, tolerance: f64) -> Self {
        let pass = (measured - expected).abs() <= tolerance;
        Self::make(name, expected, measured, tolerance, "abs", pass)
    }

    /// Passes when `|measured − expected| ≤ tolerance·|expected|`.
    pub fn relative(name: &str, expected: f64, measured: f64, tolerance: f64) -> Self {
        let pass = (measured - expected).abs() <= tolerance * expected.abs();
        Self::make(name, expected, measured, tolerance, "rel", pass)
    }

    /// Passes when `measured ≤ limit`.
    pub fn at_most(name: &str, limit: f64, measured: f64) -> Self {
        Self::make(name, limit, measured, 0.0, "at_most", measured <= limit)
    }

    /// Passes when `measured ≥ limit`.
    pub fn at_least(name: &str, limit: f64, measured: f64) -> Self {
        Self::make(name, limit, measured, 0.0, "at_least", measured >= limit)
    }

    /// Passes when `condition` holds (expected 1, measured 1 or 0).
    pub fn holds(name: &str, condition: bool) -> Self {
        let measured = if condition { 1.0 } else { 0.0 };
        Self::make(name, 1.0, measured, 0.0, "holds", condition)
    }

    /// Adds an explanation.
    pub fn with_detail(mut self, detail: impl Into<String>) -> Self {
        self.detail = detail.into();
        self
    }
}
