//! Timed events of a closed-loop run.

/// Something that happens to the loop at a given time.
#[derive(Debug, Clone, PartialEq)]
pub enum EventAction {
    /// The reference of one output changes.
    SetReference {
        /// Output index.
        output: usize,
        /// New reference value.
        value: f64,
    },
    /// A plant parameter changes (model mismatch, a disturbance such as ϑ0 or c_A0).
    SetPlantParameter {
        /// Parameter name.
        name: String,
        /// New value.
        value: f64,
        /// Whether the controller is told the new value (a measured disturbance).
        measured: bool,
    },
}

/// An action at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time in seconds; applied at the first sample `k` with `k·Ts ≥ time`.
    pub time: f64,
    /// What happens.
    pub action: EventAction,
}
