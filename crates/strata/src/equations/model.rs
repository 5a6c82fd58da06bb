//! A compiled equation model: the validated expressions, the current parameter values and the
//! two tapes (dynamics and outputs) built from them. Parameters are constants of the tapes, so
//! a parameter change recompiles them (microseconds; parameter events are rare).

use std::sync::Arc;

use super::compile::{Resolved, TapeBuilder, Value};
use super::error::EquationError;
use super::syntax::{CONSTANTS, Function};
use super::system::{EquationForm, EquationSystem, NameKind, OutputSource, Uncertainty, Validated};
use super::tape::Tape;
use crate::error::ModelError;
use crate::model::{ModelInfo, Parameter, Scalar};

/// Names listed in an "unknown name" message before it is cut short.
const LISTED_NAMES: usize = 40;

#[derive(Debug)]
struct Shared {
    system: EquationSystem,
    validated: Validated,
    info: ModelInfo,
    outputs_are_states: bool,
}

/// An equation model ready to evaluate, generic over the scalar type.
#[derive(Debug, Clone)]
pub struct EquationModel {
    shared: Arc<Shared>,
    values: Vec<f64>,
    dynamics: Tape,
    outputs: Tape,
}

fn known_names(validated: &Validated) -> String {
    let mut list: Vec<&str> = validated.known.iter().map(String::as_str).collect();
    list.extend(CONSTANTS.iter().map(|(c, _)| *c));
    let more = list.len().saturating_sub(LISTED_NAMES);
    list.truncate(LISTED_NAMES);
    let mut text = list.join(", ");
    if more > 0 {
        text.push_str(&format!(", … ({more} more)"));
    }
    text
}

/// Context for name resolution while lowering one expression.
struct Scope<'a> {
    shared_validated: &'a Validated,
    values: &'a [f64],
    lets: &'a [Option<Value>],
    /// `Some(reason)`: inputs may not appear (output expressions).
    no_inputs: bool,
}

impl Scope<'_> {
    fn resolve(&self, name: &str, column: usize) -> Result<Resolved, EquationError> {
        match self.shared_validated.names.get(name) {
            Some(NameKind::State(i)) => Ok(Resolved::State(*i as u32)),
            Some(NameKind::Input(i)) => {
                if self.no_inputs {
                    Err(EquationError::at(
                        column,
                        format!("`{name}` is an input, and outputs are y = g(x)"),
                        "states, parameters and lets that use no input",
                    ))
                } else {
                    Ok(Resolved::Input(*i as u32))
                }
            }
            Some(NameKind::Parameter(i)) => Ok(Resolved::Value(Value::Constant(self.values[*i]))),
            Some(NameKind::Let(i)) => match self.lets.get(*i).copied().flatten() {
                Some(v) => Ok(Resolved::Value(v)),
                None if self.no_inputs => Err(EquationError::at(
                    column,
                    format!("the let `{name}` uses an input, and outputs are y = g(x)"),
                    "states, parameters and lets that use no input",
                )),
                None => Err(EquationError::at(
                    column,
                    format!("`{name}` is defined by a later let (a cycle or a forward reference)"),
                    "earlier lets only",
                )),
            },
            None => {
                if let Some((_, value)) = CONSTANTS.iter().find(|(c, _)| *c == name) {
                    return Ok(Resolved::Value(Value::Constant(*value)));
                }
                if Function::from_name(name).is_some() {
                    return Err(EquationError::at(
                        column,
                        format!("`{name}` is a function"),
                        format!("a call such as {name}(x)"),
                    ));
                }
                Err(EquationError::at(
                    column,
                    format!("unknown name `{name}`"),
                    format!("known names: {}", known_names(self.shared_validated)),
                ))
            }
        }
    }
}

fn lower_lets(
    builder: &mut TapeBuilder,
    system: &EquationSystem,
    validated: &Validated,
    values: &[f64],
    for_outputs: bool,
) -> Result<Vec<Option<Value>>, EquationError> {
    let mut lets: Vec<Option<Value>> = Vec::with_capacity(validated.lets.len());
    for (j, expr) in validated.lets.iter().enumerate() {
        if for_outputs && validated.let_uses_input[j] {
            lets.push(None);
            continue;
        }
        let scope = Scope {
            shared_validated: validated,
            values,
            lets: &lets,
            no_inputs: for_outputs,
        };
        let (name, text) = &system.lets[j];
        let value = builder
            .lower(expr, &|n, c| scope.resolve(n, c))
            .map_err(|e| e.in_expression(&format!("let.{name}"), text))?;
        lets.push(Some(value));
    }
    Ok(lets)
}

/// The dynamics and output tapes; `unfused`: without fused instructions.
fn build_tapes(
    system: &EquationSystem,
    validated: &Validated,
    values: &[f64],
    unfused: bool,
) -> Result<(Tape, Tape), EquationError> {
    let table = system.form.table();
    let mut builder = TapeBuilder::new(unfused);
    let lets = lower_lets(&mut builder, system, validated, values, false)?;
    let scope = Scope {
        shared_validated: validated,
        values,
        lets: &lets,
        no_inputs: false,
    };
    let mut results = Vec::with_capacity(validated.equations.len());
    for (i, expr) in validated.equations.iter().enumerate() {
        let state = &system.states[i].name;
        let text = system
            .equations
            .iter()
            .find(|(s, _)| s == state)
            .map_or("", |(_, t)| t.as_str());
        let value = builder
            .lower(expr, &|n, c| scope.resolve(n, c))
            .map_err(|e| e.in_expression(&format!("{table}.{state}"), text))?;
        results.push(value);
    }
    let (n, m) = (system.states.len(), system.inputs.len());
    let dynamics = builder.finish(&results, n, m).map_err(|e| EquationError {
        field: table.into(),
        ..e
    })?;
    let mut builder = TapeBuilder::new(unfused);
    let lets = lower_lets(&mut builder, system, validated, values, true)?;
    let scope = Scope {
        shared_validated: validated,
        values,
        lets: &lets,
        no_inputs: true,
    };
    let mut results = Vec::with_capacity(validated.outputs.len());
    for (i, source) in validated.outputs.iter().enumerate() {
        let value = match source {
            OutputSource::State(k) => builder.load(Resolved::State(*k as u32))?,
            OutputSource::Expression(expr) => {
                let name = &validated.output_signals[i].name;
                let text = system
                    .output_expressions
                    .iter()
                    .find(|(s, _)| s == name)
                    .map_or("", |(_, t)| t.as_str());
                builder
                    .lower(expr, &|n, c| scope.resolve(n, c))
                    .map_err(|e| e.in_expression(&format!("output.{name}"), text))?
            }
        };
        results.push(value);
    }
    let outputs = builder.finish(&results, n, 0).map_err(|e| EquationError {
        field: "output".into(),
        ..e
    })?;
    Ok((dynamics, outputs))
}

impl EquationSystem {
    /// Validates and compiles the model.
    pub fn compile(&self) -> Result<EquationModel, EquationError> {
        let validated = self.validate()?;
        let values: Vec<f64> = self.parameters.iter().map(|p| p.value).collect();
        let (dynamics, outputs) = build_tapes(self, &validated, &values, false)?;
        let outputs_are_states = validated.outputs.len() == self.states.len()
            && validated
                .outputs
                .iter()
                .enumerate()
                .all(|(i, s)| *s == OutputSource::State(i));
        let info = ModelInfo {
            name: self.name.clone(),
            states: self.states.clone(),
            inputs: self.inputs.clone(),
            outputs: validated.output_signals.clone(),
            seconds_per_time_unit: self.seconds_per_time_unit,
        };
        Ok(EquationModel {
            shared: Arc::new(Shared {
                system: self.clone(),
                validated,
                info,
                outputs_are_states,
            }),
            values,
            dynamics,
            outputs,
        })
    }
}

impl EquationModel {
    /// Names, units and dimensions.
    pub fn info(&self) -> &ModelInfo {
        &self.shared.info
    }

    /// Whether the equations are derivatives or next states.
    pub fn form(&self) -> EquationForm {
        self.shared.system.form
    }

    /// The model as written.
    pub fn system(&self) -> &EquationSystem {
        &self.shared.system
    }

    /// Whether every output is the state of the same position.
    pub fn outputs_are_states(&self) -> bool {
        self.shared.outputs_are_states
    }

    /// Instructions of the dynamics tape and of the output tape (a measure of its cost).
    pub fn instruction_counts(&self) -> (usize, usize) {
        (self.dynamics.code.len(), self.outputs.code.len())
    }

    /// The dynamics tape.
    #[cfg(test)]
    pub(crate) fn dynamics_tape(&self) -> &Tape {
        &self.dynamics
    }

    /// The same model compiled without fused instructions.
    #[cfg(test)]
    pub(crate) fn unfused(&self) -> EquationModel {
        let (dynamics, outputs) = build_tapes(
            &self.shared.system,
            &self.shared.validated,
            &self.values,
            true,
        )
        .expect("the model compiled once");
        EquationModel {
            dynamics,
            outputs,
            ..self.clone()
        }
    }

    /// Writes the right-hand sides (derivatives or next states) at `(x, u)` into `out`.
    #[inline]
    pub fn evaluate<S: Scalar>(&self, x: &[S], u: &[S], out: &mut [S]) {
        self.dynamics.evaluate(x, u, out);
    }

    /// Writes the outputs at `x` into `y`.
    #[inline]
    pub fn evaluate_outputs<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        if self.shared.outputs_are_states {
            y.copy_from_slice(x);
        } else {
            self.outputs.evaluate(x, &[], y);
        }
    }

    /// Current parameters; the nominal value is the one written in the model.
    pub fn parameters(&self) -> Vec<Parameter> {
        self.shared
            .system
            .parameters
            .iter()
            .zip(&self.values)
            .map(|(p, &value)| {
                let parameter = Parameter::new(&p.name, value, "", "").with_nominal(p.value);
                match p.uncertainty {
                    Some(Uncertainty::Interval(low, high)) => parameter.with_interval(low, high),
                    Some(Uncertainty::HalfWidth(d)) => parameter.with_uncertainty(d),
                    None => parameter,
                }
            })
            .collect()
    }

    /// Sets a parameter (any finite value) and recompiles the tapes.
    pub fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        let Some(index) = self
            .shared
            .system
            .parameters
            .iter()
            .position(|p| p.name == name)
        else {
            return Err(ModelError::UnknownParameter {
                model: self.shared.info.name.clone(),
                name: name.to_string(),
                known: self
                    .shared
                    .system
                    .parameters
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        if !value.is_finite() {
            return Err(ModelError::InvalidParameter {
                name: name.to_string(),
                value,
                accepted: "a finite number".into(),
            });
        }
        let mut values = self.values.clone();
        values[index] = value;
        let (dynamics, outputs) =
            build_tapes(&self.shared.system, &self.shared.validated, &values, false).map_err(
                |e| ModelError::InvalidParameter {
                    name: name.to_string(),
                    value,
                    accepted: e.to_string(),
                },
            )?;
        self.values = values;
        self.dynamics = dynamics;
        self.outputs = outputs;
        Ok(())
    }
}
