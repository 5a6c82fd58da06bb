//! An equation model as written by a user — signals, parameters, intermediate expressions and
//! one equation per state — and its validation.

use std::collections::HashMap;

use super::error::{EquationError, Limits};
use super::lexer::{name_continue, name_start};
use super::parser::parse;
use super::syntax::{Expr, ExprKind, reserved};
use crate::model::Signal;

/// Whether the equations give derivatives or next states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EquationForm {
    /// `der.x = f(x, u)`: continuous time, discretised by an integrator.
    Continuous,
    /// `next.x = F(x, u)`: a difference equation over one sample.
    Difference,
}

impl EquationForm {
    /// The table the equations are written in (`der` or `next`).
    pub fn table(self) -> &'static str {
        match self {
            Self::Continuous => "der",
            Self::Difference => "next",
        }
    }
}

/// The uncertainty of a parameter, whose ends the scenario values `"-"` and `"+"` select.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Uncertainty {
    /// `value ± d`.
    HalfWidth(f64),
    /// `[low, high]`, containing the value.
    Interval(f64, f64),
}

/// A parameter of an equation model: its value and, optionally, its uncertainty.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterDefinition {
    /// Name used in the expressions.
    pub name: String,
    /// Value (the nominal value).
    pub value: f64,
    /// Uncertainty, if known.
    pub uncertainty: Option<Uncertainty>,
}

/// An equation model as written: everything a scenario file's `[plant]` section states.
#[derive(Debug, Clone, PartialEq)]
pub struct EquationSystem {
    /// Model name (for listings and messages).
    pub name: String,
    /// Derivatives or next states.
    pub form: EquationForm,
    /// Seconds per unit of the model's own time (60 for a model written in minutes).
    pub seconds_per_time_unit: f64,
    /// States `x`, in order.
    pub states: Vec<Signal>,
    /// Inputs `u`, in order.
    pub inputs: Vec<Signal>,
    /// Outputs `y`; `None`: the states. An output without an expression must be a state.
    pub outputs: Option<Vec<Signal>>,
    /// Parameters, in order.
    pub parameters: Vec<ParameterDefinition>,
    /// Named intermediate expressions `(name, expression)`, evaluated in order; each may use
    /// states, inputs, parameters and earlier ones.
    pub lets: Vec<(String, String)>,
    /// `(state, expression)`: one equation per state.
    pub equations: Vec<(String, String)>,
    /// `(output, expression)` for outputs that are not simply a state; states, parameters
    /// and lets that do not depend on an input may appear (`y = g(x)`).
    pub output_expressions: Vec<(String, String)>,
}

/// What a name stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum NameKind {
    State(usize),
    Input(usize),
    Parameter(usize),
    Let(usize),
}

/// Where an output's value comes from.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum OutputSource {
    State(usize),
    Expression(Expr),
}

/// A validated equation model: names resolved, expressions parsed.
#[derive(Debug, Clone)]
pub(crate) struct Validated {
    pub names: HashMap<String, NameKind>,
    /// Every usable name in declaration order, for messages.
    pub known: Vec<String>,
    pub lets: Vec<Expr>,
    /// Whether a let depends on an input (directly or through earlier lets).
    pub let_uses_input: Vec<bool>,
    /// One per state, in state order.
    pub equations: Vec<Expr>,
    pub outputs: Vec<OutputSource>,
    pub output_signals: Vec<Signal>,
}

fn check_text(field: &str, what: &str, text: &str) -> Result<(), EquationError> {
    if let Some((i, c)) = text.chars().enumerate().find(|(_, c)| c.is_control()) {
        return Err(EquationError::field(
            field,
            format!(
                "the {what} has the control character U+{:04X} at character {}",
                c as u32,
                i + 1
            ),
            format!("a {what} of printable characters"),
        ));
    }
    Ok(())
}

/// Checks that `name` is an identifier that is not reserved.
pub(crate) fn check_name(field: &str, name: &str) -> Result<(), EquationError> {
    let mut chars = name.chars();
    let valid = chars.next().is_some_and(name_start) && chars.all(name_continue);
    if !valid {
        return Err(EquationError::field(
            field,
            format!("`{}` is not a name", name.escape_debug()),
            "a letter or `_`, then letters, digits or `_` (ASCII), as in c_A or h1",
        ));
    }
    if let Some(what) = reserved(name) {
        return Err(EquationError::field(
            field,
            format!("`{name}` is {what} and cannot be redefined"),
            "another name (functions and the constants pi, e are reserved)",
        ));
    }
    Ok(())
}

fn check_signals(list: &str, signals: &[Signal], need_one: bool) -> Result<(), EquationError> {
    if need_one && signals.is_empty() {
        return Err(EquationError::field(
            list,
            "no signals",
            "at least one entry { name, unit, description }",
        ));
    }
    if signals.len() > Limits::SIGNALS {
        return Err(EquationError::field(
            list,
            format!(
                "{} entries, more than the limit of {}",
                signals.len(),
                Limits::SIGNALS
            ),
            format!("at most {} entries", Limits::SIGNALS),
        ));
    }
    for (i, s) in signals.iter().enumerate() {
        check_name(&format!("{list}[{i}].name"), &s.name)?;
        check_text(&format!("{list}[{i}].unit"), "unit", &s.unit)?;
        check_text(
            &format!("{list}[{i}].description"),
            "description",
            &s.description,
        )?;
    }
    Ok(())
}

/// Collects the names an expression uses, with their columns.
fn names_in<'e>(expr: &'e Expr, out: &mut Vec<(&'e str, usize)>) {
    match &expr.kind {
        ExprKind::Number(_) => {}
        ExprKind::Name(n) => out.push((n, expr.column)),
        ExprKind::Negate(a) => names_in(a, out),
        ExprKind::Binary(_, a, b) => {
            names_in(a, out);
            names_in(b, out);
        }
        ExprKind::Call(_, args) => args.iter().for_each(|a| names_in(a, out)),
    }
}

fn parse_field(field: &str, text: &str) -> Result<Expr, EquationError> {
    parse(text).map_err(|e| e.in_expression(field, text))
}

impl EquationSystem {
    /// Validates names, units, parameters and every expression; errors name the field and,
    /// inside an expression, the column.
    pub(crate) fn validate(&self) -> Result<Validated, EquationError> {
        let table = self.form.table();
        check_signals("states", &self.states, true)?;
        check_signals("inputs", &self.inputs, false)?;
        if let Some(outputs) = &self.outputs {
            check_signals("outputs", outputs, true)?;
        }
        if !(self.seconds_per_time_unit.is_finite() && self.seconds_per_time_unit > 0.0) {
            return Err(EquationError::field(
                "time_unit",
                format!("{} s per time unit", self.seconds_per_time_unit),
                "s, min or h",
            ));
        }
        for (what, count) in [
            ("parameters", self.parameters.len()),
            ("let", self.lets.len()),
        ] {
            if count > Limits::NAMES {
                return Err(EquationError::field(
                    what,
                    format!("{count} entries, more than the limit of {}", Limits::NAMES),
                    format!("at most {} entries", Limits::NAMES),
                ));
            }
        }
        let mut names: HashMap<String, NameKind> = HashMap::new();
        let mut known = Vec::new();
        let mut declare = |name: &str, kind: NameKind, field: String| {
            if let Some(previous) = names.get(name) {
                let what = match previous {
                    NameKind::State(_) => "a state",
                    NameKind::Input(_) => "an input",
                    NameKind::Parameter(_) => "a parameter",
                    NameKind::Let(_) => "a let",
                };
                return Err(EquationError::field(
                    field,
                    format!("`{name}` is already {what}"),
                    "a name used once among states, inputs, parameters and lets",
                ));
            }
            names.insert(name.to_string(), kind);
            known.push(name.to_string());
            Ok(())
        };
        for (i, s) in self.states.iter().enumerate() {
            declare(&s.name, NameKind::State(i), format!("states[{i}].name"))?;
        }
        for (i, s) in self.inputs.iter().enumerate() {
            declare(&s.name, NameKind::Input(i), format!("inputs[{i}].name"))?;
        }
        for (i, p) in self.parameters.iter().enumerate() {
            let field = format!("parameters.{}", p.name);
            check_name(&field, &p.name)?;
            if !p.value.is_finite() {
                return Err(EquationError::field(
                    field,
                    format!("{} is not finite", p.value),
                    "a finite number",
                ));
            }
            match p.uncertainty {
                Some(Uncertainty::Interval(low, high))
                    if !(low.is_finite()
                        && high.is_finite()
                        && low <= p.value
                        && p.value <= high) =>
                {
                    return Err(EquationError::field(
                        format!("uncertainty.{}", p.name),
                        format!("[{low}, {high}] does not contain the value {}", p.value),
                        "[low, high], finite, with low ≤ value ≤ high",
                    ));
                }
                Some(Uncertainty::HalfWidth(d)) if !(d.is_finite() && d >= 0.0) => {
                    return Err(EquationError::field(
                        format!("uncertainty.{}", p.name),
                        format!("half-width {d}"),
                        "a finite half-width ≥ 0, or [low, high]",
                    ));
                }
                _ => {}
            }
            declare(&p.name, NameKind::Parameter(i), field)?;
        }
        for (i, (name, _)) in self.lets.iter().enumerate() {
            let field = format!("let.{name}");
            check_name(&field, name)?;
            declare(name, NameKind::Let(i), field)?;
        }
        let mut lets = Vec::with_capacity(self.lets.len());
        let mut let_uses_input = Vec::with_capacity(self.lets.len());
        for (j, (name, text)) in self.lets.iter().enumerate() {
            let field = format!("let.{name}");
            let expr = parse_field(&field, text)?;
            let mut used = Vec::new();
            names_in(&expr, &mut used);
            let mut uses_input = false;
            for (used_name, column) in used {
                match names.get(used_name) {
                    Some(NameKind::Let(i)) if *i >= j => {
                        let problem = if *i == j {
                            format!("`{used_name}` refers to itself")
                        } else {
                            format!(
                                "`{used_name}` is defined by a later let (a cycle or a forward reference)"
                            )
                        };
                        return Err(EquationError::at(
                            column,
                            problem,
                            "lets are evaluated in file order; each may use states, inputs, parameters and earlier lets",
                        )
                        .in_expression(&field, text));
                    }
                    Some(NameKind::Let(i)) => uses_input |= let_uses_input[*i],
                    Some(NameKind::Input(_)) => uses_input = true,
                    _ => {}
                }
            }
            lets.push(expr);
            let_uses_input.push(uses_input);
        }
        let mut equations: Vec<Option<Expr>> = vec![None; self.states.len()];
        for (state, text) in &self.equations {
            let field = format!("{table}.{state}");
            let Some(&NameKind::State(i)) = names.get(state) else {
                return Err(EquationError::field(
                    field,
                    format!("`{state}` is not a state"),
                    format!("an equation per state: {}", signal_names(&self.states)),
                ));
            };
            if equations[i].is_some() {
                return Err(EquationError::field(
                    field,
                    format!("a second equation for `{state}`"),
                    "one equation per state",
                ));
            }
            equations[i] = Some(parse_field(&field, text)?);
        }
        let mut complete = Vec::with_capacity(equations.len());
        for (i, e) in equations.into_iter().enumerate() {
            match e {
                Some(e) => complete.push(e),
                None => {
                    return Err(EquationError::field(
                        format!("{table}.{}", self.states[i].name),
                        format!("the state `{}` has no equation", self.states[i].name),
                        format!(
                            "{table}.NAME = \"expression\" for every state: {}",
                            signal_names(&self.states)
                        ),
                    ));
                }
            }
        }
        let output_signals = self.outputs.clone().unwrap_or_else(|| self.states.clone());
        if self.outputs.is_none()
            && let Some((name, _)) = self.output_expressions.first()
        {
            return Err(EquationError::field(
                format!("output.{name}"),
                "an output expression without an `outputs` list",
                "outputs = [{ name, unit, description }, …] naming every output",
            ));
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (i, s) in output_signals.iter().enumerate() {
            if seen.insert(&s.name, i).is_some() {
                return Err(EquationError::field(
                    format!("outputs[{i}].name"),
                    format!("`{}` is already an output", s.name),
                    "distinct output names",
                ));
            }
        }
        let mut sources: Vec<Option<OutputSource>> = vec![None; output_signals.len()];
        for (name, text) in &self.output_expressions {
            let field = format!("output.{name}");
            let Some(&i) = seen.get(name.as_str()) else {
                return Err(EquationError::field(
                    field,
                    format!("`{name}` is not an output"),
                    format!("one of the outputs: {}", signal_names(&output_signals)),
                ));
            };
            sources[i] = Some(OutputSource::Expression(parse_field(&field, text)?));
        }
        let mut outputs = Vec::with_capacity(sources.len());
        for (i, source) in sources.into_iter().enumerate() {
            let name = &output_signals[i].name;
            match source {
                Some(s) => outputs.push(s),
                None => match names.get(name) {
                    Some(&NameKind::State(k)) => outputs.push(OutputSource::State(k)),
                    _ => {
                        return Err(EquationError::field(
                            format!("output.{name}"),
                            format!("the output `{name}` is not a state and has no expression"),
                            format!("[plant.output] {name} = \"expression of the states\""),
                        ));
                    }
                },
            }
        }
        Ok(Validated {
            names,
            known,
            lets,
            let_uses_input,
            equations: complete,
            outputs,
            output_signals,
        })
    }
}

/// Names of signals, comma-separated.
pub(crate) fn signal_names(signals: &[Signal]) -> String {
    signals
        .iter()
        .map(|s| s.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}
