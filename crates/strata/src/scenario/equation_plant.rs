//! Equation plants of a scenario: `kind = "equations"` (`der.NAME`, integrated) and
//! `kind = "difference_equations"` (`next.NAME`), compiled from the expressions, signals and
//! parameters of `[plant]` into the simulated plant and the controller's model.

use std::collections::BTreeMap;

use toml::Spanned;

use super::ScenarioError;
use super::file::{ModelSection, ParameterValue, PlantSection, SignalSection, UncertaintyValue};
use super::pair::Pair;
use super::plant::{ParameterResolver, PlantModels, integrator, model_difference, substeps};
use crate::equations::{
    ContinuousEquations, DifferenceEquations, EquationError, EquationForm, EquationModel,
    EquationSystem, ParameterDefinition, Uncertainty,
};
use crate::model::{Discretized, ExactDiscrete, Signal};

/// The scenario-file names of the two equation kinds.
pub(super) const EQUATION_KINDS: [(&str, EquationForm); 2] = [
    ("equations", EquationForm::Continuous),
    ("difference_equations", EquationForm::Difference),
];

/// Accepted `time_unit` values and their seconds.
const TIME_UNITS: [(&str, f64); 3] = [("s", 1.0), ("min", 60.0), ("h", 3600.0)];

fn signals(list: &Option<Vec<SignalSection>>) -> Vec<Signal> {
    list.iter()
        .flatten()
        .map(|s| Signal::new(&s.name, &s.unit, &s.description))
        .collect()
}

/// Entries of a spanned table in file order.
fn in_file_order(table: &Option<BTreeMap<String, Spanned<String>>>) -> Vec<(String, String)> {
    let mut entries: Vec<(usize, String, String)> = table
        .iter()
        .flatten()
        .map(|(k, v)| (v.span().start, k.clone(), v.get_ref().clone()))
        .collect();
    entries.sort_by_key(|e| e.0);
    entries.into_iter().map(|(_, k, v)| (k, v)).collect()
}

/// Line (1-based) of byte `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    text.get(..offset)
        .map_or(0, |before| before.matches('\n').count())
        + 1
}

fn scenario_error(plant: &PlantSection, text: &str, error: EquationError) -> ScenarioError {
    let span = error.field.split_once('.').and_then(|(table, name)| {
        let map = match table {
            "der" => &plant.der,
            "next" => &plant.next,
            "let" => &plant.lets,
            "output" => &plant.output,
            _ => return None,
        };
        map.as_ref()?.get(name).map(|v| v.span().start)
    });
    let mut problem = error.located_problem();
    if let Some(start) = span {
        problem = format!("line {} of the file, {problem}", line_of(text, start));
    }
    ScenarioError::invalid(format!("plant.{}", error.field), problem, error.accepted)
}

pub(super) fn compile(
    plant: &PlantSection,
    form: EquationForm,
    text: &str,
) -> Result<EquationModel, ScenarioError> {
    let (own, other) = match form {
        EquationForm::Continuous => (&plant.der, ("next", &plant.next)),
        EquationForm::Difference => (&plant.next, ("der", &plant.der)),
    };
    if other.1.is_some() {
        return Err(ScenarioError::invalid(
            format!("plant.{}", other.0),
            format!(
                "kind = \"{}\" takes {}.NAME equations",
                plant.kind,
                form.table()
            ),
            format!(
                "[plant.{}] (or kind = \"{}\")",
                form.table(),
                if other.0 == "der" {
                    "equations"
                } else {
                    "difference_equations"
                }
            ),
        ));
    }
    let seconds_per_time_unit = match &plant.time_unit {
        None => 1.0,
        Some(unit) => TIME_UNITS
            .iter()
            .find(|(n, _)| n == unit)
            .map(|(_, s)| *s)
            .ok_or_else(|| {
                ScenarioError::invalid(
                    "plant.time_unit",
                    format!("unknown time unit \"{}\"", unit.escape_debug()),
                    "s, min, h (the unit of the model's own time; scenario times stay seconds)",
                )
            })?,
    };
    let uncertainty = plant.uncertainty.clone().unwrap_or_default();
    if let Some(name) = uncertainty
        .keys()
        .find(|n| !plant.parameters.contains_key(*n))
    {
        return Err(ScenarioError::invalid(
            format!("plant.uncertainty.{name}"),
            format!("no parameter called `{name}`"),
            plant
                .parameters
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
        ));
    }
    let mut parameters: Vec<(usize, ParameterDefinition)> = Vec::new();
    for (name, spanned) in &plant.parameters {
        let field = format!("plant.parameters.{name}");
        let value = match spanned.get_ref() {
            ParameterValue::Number(v) => *v,
            ParameterValue::Text(t) => t.trim().parse::<f64>().map_err(|_| {
                ScenarioError::invalid(
                    &field,
                    format!("\"{}\" is not a number", t.escape_debug()),
                    "a number; \"nominal\", \"+\" and \"-\" select values in [model.parameters] and plant events, from plant.uncertainty",
                )
            })?,
        };
        let uncertainty = uncertainty.get(name).map(|u| match u {
            UncertaintyValue::HalfWidth(d) => Uncertainty::HalfWidth(*d),
            UncertaintyValue::Interval(Pair([low, high])) => Uncertainty::Interval(*low, *high),
        });
        parameters.push((
            spanned.span().start,
            ParameterDefinition {
                name: name.clone(),
                value,
                uncertainty,
            },
        ));
    }
    parameters.sort_by_key(|p| p.0);
    let system = EquationSystem {
        name: plant.name.clone().unwrap_or_else(|| plant.kind.clone()),
        form,
        seconds_per_time_unit,
        states: signals(&plant.states),
        inputs: signals(&plant.inputs),
        outputs: plant.outputs.as_ref().map(|_| signals(&plant.outputs)),
        parameters: parameters.into_iter().map(|p| p.1).collect(),
        lets: in_file_order(&plant.lets),
        equations: in_file_order(own),
        output_expressions: in_file_order(&plant.output),
    };
    system.compile().map_err(|e| scenario_error(plant, text, e))
}

pub(super) fn build_equations(
    plant: &PlantSection,
    model: Option<&ModelSection>,
    compiled: EquationModel,
) -> Result<PlantModels, ScenarioError> {
    let Some(ts) = plant.sample_time else {
        return Err(ScenarioError::invalid(
            "plant.sample_time",
            "missing",
            "the sample time in seconds (equation plants have no default)",
        ));
    };
    let resolver = ParameterResolver {
        parameters: compiled.parameters(),
    };
    let mut model_compiled = compiled.clone();
    // No `[model]`: the controller's model is an exact copy of the plant (its parameters,
    // substeps and integrator); a model that differs is written.
    let plant_substeps = substeps(plant.substeps, "plant.substeps")?;
    let (model_substeps, model_integrator) = match model {
        None => (plant_substeps, None),
        Some(section) => {
            for (name, value) in resolver.resolve_all(&section.parameters, "model.parameters")? {
                model_compiled.set_parameter(&name, value).map_err(|e| {
                    ScenarioError::invalid(
                        format!("model.parameters.{name}"),
                        e.to_string(),
                        "a finite number",
                    )
                })?;
            }
            (
                substeps(section.substeps, "model.substeps")?,
                section.integrator.clone(),
            )
        }
    };
    let setting = |field: &str, e: crate::error::ModelError| {
        ScenarioError::invalid(field, e.to_string(), "see `strata plants --file`")
    };
    match compiled.form() {
        EquationForm::Continuous => {
            let plant_model = Discretized::new(
                ContinuousEquations::new(compiled).map_err(|e| setting("plant", e))?,
                ts,
                plant_substeps,
                integrator(&plant.integrator, "plant.integrator")?,
            )
            .map_err(|e| setting("plant", e))?;
            let prediction_model = Discretized::new(
                ContinuousEquations::new(model_compiled).map_err(|e| setting("model", e))?,
                ts,
                model_substeps,
                match model {
                    None => plant_model.integrator(),
                    Some(_) => integrator(&model_integrator, "model.integrator")?,
                },
            )
            .map_err(|e| setting("model", e))?;
            let model_difference = model_difference(
                (
                    &plant_model,
                    Some((plant_model.substeps(), plant_model.integrator())),
                ),
                (
                    &prediction_model,
                    Some((prediction_model.substeps(), prediction_model.integrator())),
                ),
            );
            Ok(PlantModels {
                plant: Box::new(plant_model),
                model: Box::new(prediction_model),
                parameters: resolver,
                model_difference,
            })
        }
        EquationForm::Difference => {
            let discrete_only = [
                ("plant.substeps", plant.substeps.is_some()),
                ("plant.integrator", plant.integrator.is_some()),
                (
                    "model.substeps",
                    model.is_some_and(|m| m.substeps.is_some()),
                ),
                (
                    "model.integrator",
                    model.is_some_and(|m| m.integrator.is_some()),
                ),
            ];
            if let Some((field, _)) = discrete_only.iter().find(|(_, g)| *g) {
                return Err(ScenarioError::invalid(
                    *field,
                    "difference equations are not integrated",
                    "sample_time and parameters (substeps and integrator are for kind = \"equations\")",
                ));
            }
            let plant_model =
                DifferenceEquations::new(compiled, ts).map_err(|e| setting("plant", e))?;
            let prediction_model =
                DifferenceEquations::new(model_compiled, ts).map_err(|e| setting("model", e))?;
            let (plant_model, prediction_model) = (
                ExactDiscrete::new(plant_model),
                ExactDiscrete::new(prediction_model),
            );
            let model_difference =
                model_difference((&plant_model, None), (&prediction_model, None));
            Ok(PlantModels {
                plant: Box::new(plant_model),
                model: Box::new(prediction_model),
                parameters: resolver,
                model_difference,
            })
        }
    }
}
