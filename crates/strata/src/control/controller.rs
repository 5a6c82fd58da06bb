//! The interface between the closed-loop simulator and every controller.

use crate::error::ControlError;
pub use crate::observation::Observation;

/// Outcome of a control step that produced an input. Anything but
/// [`ControlStatus::Solved`] still comes with a safe input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ControlStatus {
    /// The optimiser finished normally.
    Solved,
    /// The iteration limit was reached; the best iterate is applied.
    MaxIterations,
    /// An iterative scheme did not converge; the last iterate is applied.
    NotConverged,
    /// No candidate satisfied the constraints; the safest feasible input is applied.
    NoFeasibleCandidate,
    /// The optimisation problem was infeasible; a fallback input is applied.
    Infeasible,
    /// A numerical failure (non-finite values, solver breakdown); a fallback input is applied.
    NumericalFailure,
    /// The controller holds or schedules inputs and optimises nothing.
    Open,
    /// The time budget of the step ran out; the best iterate found so far is applied.
    OutOfTime,
    /// The optimiser finished, on an estimate that was degraded at this sample (the output
    /// offset was disabled because it was not finite); see the `estimate_status` diagnostic.
    DegradedEstimate,
}

impl ControlStatus {
    /// Every status, in declaration order.
    pub const ALL: [Self; 9] = [
        Self::Solved,
        Self::MaxIterations,
        Self::NotConverged,
        Self::NoFeasibleCandidate,
        Self::Infeasible,
        Self::NumericalFailure,
        Self::Open,
        Self::OutOfTime,
        Self::DegradedEstimate,
    ];

    /// The status whose [`as_str`](Self::as_str) is `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.as_str() == name)
    }

    /// Lower-case name for CSV and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::MaxIterations => "max_iterations",
            Self::NotConverged => "not_converged",
            Self::NoFeasibleCandidate => "no_feasible_candidate",
            Self::Infeasible => "infeasible",
            Self::NumericalFailure => "numerical_failure",
            Self::Open => "open",
            Self::OutOfTime => "out_of_time",
            Self::DegradedEstimate => "degraded_estimate",
        }
    }
}

/// The input computed at one sample, with diagnostics. Reused from step to step by
/// [`Controller::compute_into`], so that a step allocates nothing once the buffers have their
/// size.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlOutput {
    /// Input `u(k)` to apply.
    pub input: Vec<f64>,
    /// How the step ended.
    pub status: ControlStatus,
    /// Iterations (generations, SQP or EPSAC iterations) used.
    pub iterations: usize,
    /// Further named diagnostics (for example the final `Σδu²` or the best fitness), written as
    /// `diag.NAME` columns of the trajectory.
    pub diagnostics: Vec<(&'static str, f64)>,
}

impl Default for ControlOutput {
    /// No input, status `Open`.
    fn default() -> Self {
        Self::new(Vec::new(), ControlStatus::Open, 0)
    }
}

impl ControlOutput {
    /// An output with no diagnostics.
    pub fn new(input: Vec<f64>, status: ControlStatus, iterations: usize) -> Self {
        Self {
            input,
            status,
            iterations,
            diagnostics: Vec::new(),
        }
    }

    /// Overwrites the output in place (no allocation once the buffers have their size).
    pub fn set(
        &mut self,
        input: &[f64],
        status: ControlStatus,
        iterations: usize,
        diagnostics: &[(&'static str, f64)],
    ) {
        self.input.clear();
        self.input.extend_from_slice(input);
        self.status = status;
        self.iterations = iterations;
        self.diagnostics.clear();
        self.diagnostics.extend_from_slice(diagnostics);
    }
}

/// A feedback controller, called once per sample by the simulator.
///
/// Numerical trouble is reported through [`ControlOutput::status`] with a safe input; an `Err`
/// is for what no input can answer (wrong dimensions, invalid settings).
pub trait Controller: Send {
    /// Short name for reports.
    fn name(&self) -> &str;
    /// Computes `u(k)` into `output`, overwriting it (its buffers are reused: the optimising
    /// controllers allocate nothing in a step after the first).
    fn compute_into(
        &mut self,
        observation: &Observation<'_>,
        output: &mut ControlOutput,
    ) -> Result<(), ControlError>;
    /// Prepares the next sample after `u(k)` was applied, before the next measurement
    /// arrives (the preparation phase of a real-time iteration: `compute_into` is then its
    /// feedback phase). Returns whether the controller prepared anything; the default, for
    /// controllers with nothing to prepare, does nothing. Calling it is optional: without it
    /// the next `compute_into` prepares for itself (at the estimate rather than at the
    /// model's prediction of it).
    fn prepare(&mut self) -> Result<bool, ControlError> {
        Ok(false)
    }
    /// Computes `u(k)` into a new [`ControlOutput`].
    fn compute(&mut self, observation: &Observation<'_>) -> Result<ControlOutput, ControlError> {
        let mut output = ControlOutput::default();
        self.compute_into(observation, &mut output)?;
        Ok(output)
    }
}

impl std::fmt::Debug for dyn Controller + '_ {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Controller({})", self.name())
    }
}

/// Checks the observation of a tracking controller: `outputs` outputs and references,
/// `inputs` previous inputs, all previous inputs finite.
pub(crate) fn check_observation(
    obs: &Observation<'_>,
    outputs: usize,
    inputs: usize,
) -> Result<(), ControlError> {
    let checks = [
        ("outputs", obs.outputs.len(), outputs),
        ("previous_input", obs.previous_input.len(), inputs),
        ("reference", obs.reference.len(), outputs),
    ];
    for (what, found, expected) in checks {
        if found != expected {
            return Err(ControlError::DimensionMismatch {
                what: what.into(),
                expected,
                found,
            });
        }
    }
    if let Some(v) = obs.previous_input.iter().find(|v| !v.is_finite()) {
        return Err(ControlError::InvalidSetting {
            field: "previous_input".into(),
            value: v.to_string(),
            accepted: "finite inputs u(k−1) (the input applied at the previous sample)".into(),
        });
    }
    Ok(())
}
