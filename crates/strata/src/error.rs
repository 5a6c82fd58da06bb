//! Error types of the ground floor: every layer may use them, and they use no other module.
//! A numerical failure inside a controller is a *status* (see
//! [`ControlStatus`](crate::control::ControlStatus)); these are failures of input or setup.
//! The umbrella [`StrataError`](crate::StrataError) sits at the top, in `strata_error`.

use thiserror::Error;

/// Errors of the model layer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A parameter name the model does not have.
    #[error("model `{model}` has no parameter `{name}`; known parameters: {known}")]
    UnknownParameter {
        /// Model name.
        model: String,
        /// The name asked for.
        name: String,
        /// Comma-separated list of accepted names.
        known: String,
    },
    /// A parameter value outside its accepted range.
    #[error("parameter `{name}` = {value} is not accepted; accepted: {accepted}")]
    InvalidParameter {
        /// Parameter name.
        name: String,
        /// The value given.
        value: f64,
        /// What would be accepted.
        accepted: String,
    },
    /// An invalid setting of a discretisation or solver.
    #[error("`{field}` = {value} is not accepted; accepted: {accepted}")]
    InvalidSetting {
        /// Field name.
        field: String,
        /// The value given.
        value: String,
        /// What would be accepted.
        accepted: String,
    },
    /// Vectors of the wrong length.
    #[error("`{what}` has {found} entries, expected {expected}")]
    DimensionMismatch {
        /// Which vector.
        what: String,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
}

/// Errors of a controller's construction or of one control step that cannot be answered with
/// a status (wrong dimensions, invalid settings).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    /// An invalid controller setting.
    #[error("controller setting `{field}` = {value} is not accepted; accepted: {accepted}")]
    InvalidSetting {
        /// Field name.
        field: String,
        /// The value given.
        value: String,
        /// What would be accepted.
        accepted: String,
    },
    /// Vectors of the wrong length.
    #[error("`{what}` has {found} entries, expected {expected}")]
    DimensionMismatch {
        /// Which vector.
        what: String,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A name (of an output, a parameter) that the controller does not know.
    #[error("`{what}` names `{name}`; accepted: {accepted}")]
    UnknownName {
        /// What was named (`reference`, `measured`).
        what: String,
        /// The name given.
        name: String,
        /// What would be accepted.
        accepted: String,
    },
    /// An error of the prediction model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Several problems of one settings struct at once (its `validate` reports them all).
    #[error("{}", problems.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "))]
    InvalidSettings {
        /// Each problem, in the order of the fields.
        problems: Vec<ControlError>,
    },
}

impl ControlError {
    /// [`ControlError::InvalidSetting`]: `field` = `value` is not accepted; `accepted` says
    /// what would be.
    pub fn invalid(
        field: impl Into<String>,
        value: impl ToString,
        accepted: impl Into<String>,
    ) -> Self {
        Self::InvalidSetting {
            field: field.into(),
            value: value.to_string(),
            accepted: accepted.into(),
        }
    }

    /// `Ok` without problems, the one problem, or [`ControlError::InvalidSettings`] with all.
    pub fn from_problems(mut problems: Vec<ControlError>) -> Result<(), ControlError> {
        match problems.len() {
            0 => Ok(()),
            1 => Err(problems.remove(0)),
            _ => Err(Self::InvalidSettings { problems }),
        }
    }

    /// The problems this error stands for: those of [`ControlError::InvalidSettings`], else
    /// the error itself.
    pub fn into_problems(self) -> Vec<ControlError> {
        match self {
            Self::InvalidSettings { problems } => {
                problems.into_iter().flat_map(Self::into_problems).collect()
            }
            other => vec![other],
        }
    }
}

/// Errors that stop a closed-loop simulation; the trajectory simulated until then is kept in
/// the [`SimOutcome`](crate::sim::SimOutcome).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The plant produced a non-finite state.
    #[error("the plant state `{state}` became {value} at step {step} (t = {time} s)")]
    NonFiniteState {
        /// Step index k at which x(k+1) was computed.
        step: usize,
        /// Time of step k in seconds.
        time: f64,
        /// Name of the state.
        state: String,
        /// The non-finite value.
        value: f64,
    },
    /// The controller returned a non-finite input.
    #[error("the controller returned input `{input}` = {value} at step {step} (t = {time} s)")]
    NonFiniteInput {
        /// Step index.
        step: usize,
        /// Time in seconds.
        time: f64,
        /// Name of the input.
        input: String,
        /// The non-finite value.
        value: f64,
    },
    /// The controller failed.
    #[error("controller failed at step {step}: {source}")]
    Controller {
        /// Step index.
        step: usize,
        /// The controller's error.
        source: ControlError,
    },
    /// An event could not be applied.
    #[error("event at t = {time} s failed: {source}")]
    Event {
        /// Event time in seconds.
        time: f64,
        /// The model's error.
        source: ModelError,
    },
}
