//! Names, units and parameters of a model.

/// One named signal (state, input or output) with its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// ASCII name used in scenario files and CSV headers (for example `c_B`).
    pub name: String,
    /// Unit as printed on plot axes (for example `mol/l`).
    pub unit: String,
    /// One-line description.
    pub description: String,
}

impl Signal {
    /// Creates a signal description.
    pub fn new(name: &str, unit: &str, description: &str) -> Self {
        Self {
            name: name.to_string(),
            unit: unit.to_string(),
            description: description.to_string(),
        }
    }
}

/// One named model parameter with its current value.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// ASCII name used in scenario files (for example `k10`).
    pub name: String,
    /// Current value.
    pub value: f64,
    /// The paper's (nominal) value.
    pub nominal: f64,
    /// Half-width of the published uncertainty interval, if the paper gives one; the "+" extreme
    /// is `nominal + uncertainty`, the "−" extreme `nominal − uncertainty`.
    pub uncertainty: Option<f64>,
    /// An uncertainty interval `[low, high]` that need not be symmetric (equation plants);
    /// when set, the "−" and "+" extremes are its ends.
    pub interval: Option<[f64; 2]>,
    /// Unit.
    pub unit: String,
    /// What the parameter means, with the paper's symbol.
    pub description: String,
}

impl Parameter {
    /// A parameter whose current value is its nominal value.
    pub fn new(name: &str, value: f64, unit: &str, description: &str) -> Self {
        Self {
            name: name.to_string(),
            value,
            nominal: value,
            uncertainty: None,
            interval: None,
            unit: unit.to_string(),
            description: description.to_string(),
        }
    }

    /// Sets the nominal value (the paper's value) when it differs from the current one.
    pub fn with_nominal(mut self, nominal: f64) -> Self {
        self.nominal = nominal;
        self
    }

    /// Sets the published uncertainty half-width.
    pub fn with_uncertainty(mut self, uncertainty: f64) -> Self {
        self.uncertainty = Some(uncertainty);
        self
    }

    /// Sets an uncertainty interval `[low, high]`.
    pub fn with_interval(mut self, low: f64, high: f64) -> Self {
        self.interval = Some([low, high]);
        self
    }

    /// The "−" and "+" extremes: the interval's ends, else `nominal ∓ uncertainty`; `None`
    /// when no uncertainty is known.
    pub fn extremes(&self) -> Option<(f64, f64)> {
        match (self.interval, self.uncertainty) {
            (Some([low, high]), _) => Some((low, high)),
            (None, Some(d)) => Some((self.nominal - d, self.nominal + d)),
            (None, None) => None,
        }
    }
}

/// Dimensions, names and units of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInfo {
    /// Model name (for example `cstr`).
    pub name: String,
    /// State signals `x`.
    pub states: Vec<Signal>,
    /// Input signals `u`.
    pub inputs: Vec<Signal>,
    /// Output signals `y = g(x)`.
    pub outputs: Vec<Signal>,
    /// Seconds per unit of the model's own time (3600 for a model written in hours).
    pub seconds_per_time_unit: f64,
}

impl ModelInfo {
    /// Number of states `n`.
    pub fn state_dim(&self) -> usize {
        self.states.len()
    }
    /// Number of inputs `m`.
    pub fn input_dim(&self) -> usize {
        self.inputs.len()
    }
    /// Number of outputs `p`.
    pub fn output_dim(&self) -> usize {
        self.outputs.len()
    }
    /// Index of the state called `name`.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|s| s.name == name)
    }
    /// Index of the input called `name`.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|s| s.name == name)
    }
    /// Index of the output called `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|s| s.name == name)
    }
}
