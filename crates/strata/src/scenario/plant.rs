//! Turns a scenario's `[plant]` and `[model]` sections into the simulated plant, the
//! controller's prediction model and the parameter resolver used by events: built-in plants
//! by name (`kind = "cstr"`) here; equation plants (`kind = "equations"` with `der.NAME`, or
//! `kind = "difference_equations"` with `next.NAME`) are compiled in `equation_plant`.

use std::collections::BTreeMap;

use super::equation_plant::{EQUATION_KINDS, build_equations, compile};
use super::file::{ModelSection, ParameterValue, PlantSection};
use super::{Scenario, ScenarioError};
use crate::equations::EquationModel;
use crate::figure::compact_number;
use crate::model::{DiscreteModel, Integrator, Parameter};
use crate::plants::{PlantKind, PlantSpec};

/// The plant, the controller's model and how to read parameter values of events.
#[derive(Debug)]
pub(crate) struct PlantModels {
    /// The simulated plant.
    pub plant: Box<dyn DiscreteModel>,
    /// The controller's prediction model.
    pub model: Box<dyn DiscreteModel>,
    /// Resolves `name = value` of `[model.parameters]` and of plant events.
    pub parameters: ParameterResolver,
    /// How the model differs from the plant (`substeps 4 (plant 8)`, parameters that differ),
    /// `None` when it is an exact copy.
    pub model_difference: Option<String>,
}

/// One integrated model's discretisation: substeps per sample and the integrator (`None` for
/// a plant that is not integrated).
pub(super) type Discretisation = Option<(usize, Integrator)>;

/// How `model` differs from `plant`: the discretisation and every parameter whose value
/// differs, each as `what model-value (plant plant-value)`; `None` when the model is an exact
/// copy.
pub(super) fn model_difference(
    plant: (&dyn DiscreteModel, Discretisation),
    model: (&dyn DiscreteModel, Discretisation),
) -> Option<String> {
    let mut parts = Vec::new();
    if let (Some((ps, pi)), Some((ms, mi))) = (plant.1, model.1) {
        if ms != ps {
            parts.push(format!("substeps {ms} (plant {ps})"));
        }
        if mi != pi {
            parts.push(format!("integrator {} (plant {})", mi.name(), pi.name()));
        }
    }
    let plant_parameters = plant.0.parameters();
    for m in model.0.parameters() {
        let p = plant_parameters.iter().find(|p| p.name == m.name);
        match p {
            Some(p) if p.value.to_bits() == m.value.to_bits() => {}
            Some(p) => parts.push(format!(
                "{} {} (plant {})",
                m.name,
                compact_number(m.value, 6),
                compact_number(p.value, 6)
            )),
            None => parts.push(format!(
                "{} {} (not in the plant)",
                m.name,
                compact_number(m.value, 6)
            )),
        }
    }
    (!parts.is_empty()).then(|| parts.join(", "))
}

/// Reads parameter values written in a scenario: numbers, or `"nominal"`, `"+"`, `"-"` for a
/// parameter with a known uncertainty.
#[derive(Debug, Clone)]
pub(crate) struct ParameterResolver {
    pub(super) parameters: Vec<Parameter>,
}

impl ParameterResolver {
    /// The value of parameter `name` written as `value` at `field`.
    pub(crate) fn value(
        &self,
        name: &str,
        value: &ParameterValue,
        field: &str,
    ) -> Result<f64, ScenarioError> {
        let Some(parameter) = self.parameters.iter().find(|p| p.name == name) else {
            return Err(ScenarioError::invalid(
                field,
                format!("no parameter called `{name}`"),
                self.parameters
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            ));
        };
        match value {
            ParameterValue::Number(v) => Ok(*v),
            ParameterValue::Text(text) => {
                let extreme = |plus: bool| {
                    parameter
                        .extremes()
                        .map(|(low, high)| if plus { high } else { low })
                        .ok_or_else(|| {
                            ScenarioError::invalid(
                                field,
                                format!("`{name}` has no published uncertainty, so \"{text}\" has no meaning"),
                                "a number",
                            )
                        })
                };
                match text.as_str() {
                    "nominal" => Ok(parameter.nominal),
                    "+" => extreme(true),
                    "-" | "−" => extreme(false),
                    _ => Err(ScenarioError::invalid(
                        field,
                        format!("\"{text}\" is not a parameter value"),
                        "a number, \"nominal\", or \"+\" / \"-\" (ends of the published uncertainty)",
                    )),
                }
            }
        }
    }

    pub(super) fn resolve_all(
        &self,
        table: &BTreeMap<String, ParameterValue>,
        section: &str,
    ) -> Result<Vec<(String, f64)>, ScenarioError> {
        table
            .iter()
            .map(|(name, value)| {
                let field = format!("{section}.{name}");
                self.value(name, value, &field).map(|v| (name.clone(), v))
            })
            .collect()
    }
}

pub(super) fn substeps(value: Option<i64>, field: &str) -> Result<usize, ScenarioError> {
    match value {
        None => Ok(4),
        Some(n) if (1..=100_000).contains(&n) => Ok(n as usize),
        Some(n) => Err(ScenarioError::invalid(
            field,
            format!("{n} substeps"),
            "an integer from 1 to 100000",
        )),
    }
}

pub(super) fn integrator(value: &Option<String>, field: &str) -> Result<Integrator, ScenarioError> {
    match value {
        None => Ok(Integrator::Rk4),
        Some(name) => Integrator::from_name(name).ok_or_else(|| {
            ScenarioError::invalid(field, format!("unknown integrator `{name}`"), "rk4, euler")
        }),
    }
}

fn build_model(spec: &PlantSpec, field: &str) -> Result<Box<dyn DiscreteModel>, ScenarioError> {
    spec.build().map_err(|e| {
        ScenarioError::invalid(
            field,
            e.to_string(),
            "see the plant's parameters with `strata plants`",
        )
    })
}

fn kind_names() -> String {
    let mut names: Vec<&str> = PlantKind::ALL.iter().map(|k| k.name()).collect();
    names.extend(EQUATION_KINDS.iter().map(|(n, _)| *n));
    names.join(", ")
}

/// Builds the plant, the model and the resolver. `text` is the scenario file's text (for the
/// line of an expression in messages).
pub(crate) fn build(
    plant: &PlantSection,
    model: Option<&ModelSection>,
    text: &str,
) -> Result<PlantModels, ScenarioError> {
    if let Some(ts) = plant.sample_time
        && !(ts.is_finite() && ts > 0.0)
    {
        return Err(ScenarioError::invalid(
            "plant.sample_time",
            format!("{ts} s"),
            "a finite number of seconds > 0",
        ));
    }
    if let Some((_, form)) = EQUATION_KINDS.iter().find(|(n, _)| *n == plant.kind) {
        let compiled = compile(plant, *form, text)?;
        return build_equations(plant, model, compiled);
    }
    let kind = PlantKind::from_name(&plant.kind).ok_or_else(|| {
        ScenarioError::invalid(
            "plant.kind",
            format!("unknown plant `{}`", plant.kind),
            kind_names(),
        )
    })?;
    reject_equation_fields(plant)?;
    if !kind.is_continuous() {
        let integrated = [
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
        if let Some((field, _)) = integrated.iter().find(|(_, given)| *given) {
            return Err(ScenarioError::invalid(
                *field,
                format!(
                    "has no effect: `{}` is a discrete plant, it is not integrated",
                    kind.name()
                ),
                "substeps and integrator with a continuous plant (see `strata plants`)",
            ));
        }
    }
    let resolver = ParameterResolver {
        parameters: kind.parameters(),
    };
    let overrides: BTreeMap<String, ParameterValue> = plant
        .parameters
        .iter()
        .map(|(k, v)| (k.clone(), v.get_ref().clone()))
        .collect();
    let plant_spec = PlantSpec {
        kind,
        parameters: resolver.resolve_all(&overrides, "plant.parameters")?,
        sample_time: plant.sample_time,
        substeps: substeps(plant.substeps, "plant.substeps")?,
        integrator: integrator(&plant.integrator, "plant.integrator")?,
    };
    let built_plant = build_model(&plant_spec, "plant")?;
    // No `[model]`: the controller's model is an exact copy of the plant (its parameters,
    // substeps and integrator); a model that differs is written.
    let model_spec = match model {
        None => plant_spec.clone(),
        Some(section) => PlantSpec {
            kind,
            parameters: resolver.resolve_all(&section.parameters, "model.parameters")?,
            sample_time: plant.sample_time,
            substeps: substeps(section.substeps, "model.substeps")?,
            integrator: integrator(&section.integrator, "model.integrator")?,
        },
    };
    let built_model = build_model(&model_spec, "model")?;
    let discretisation = |spec: &PlantSpec| {
        kind.is_continuous()
            .then_some((spec.substeps, spec.integrator))
    };
    let model_difference = model_difference(
        (built_plant.as_ref(), discretisation(&plant_spec)),
        (built_model.as_ref(), discretisation(&model_spec)),
    );
    Ok(PlantModels {
        plant: built_plant,
        model: built_model,
        parameters: resolver,
        model_difference,
    })
}

fn reject_equation_fields(plant: &PlantSection) -> Result<(), ScenarioError> {
    let given = [
        ("name", plant.name.is_some()),
        ("description", plant.description.is_some()),
        ("time_unit", plant.time_unit.is_some()),
        ("states", plant.states.is_some()),
        ("inputs", plant.inputs.is_some()),
        ("outputs", plant.outputs.is_some()),
        ("uncertainty", plant.uncertainty.is_some()),
        ("let", plant.lets.is_some()),
        ("der", plant.der.is_some()),
        ("next", plant.next.is_some()),
        ("output", plant.output.is_some()),
    ];
    if let Some((field, _)) = given.iter().find(|(_, g)| *g) {
        return Err(ScenarioError::invalid(
            format!("plant.{field}"),
            format!(
                "`{field}` describes an equation plant, but kind = \"{}\" is built in",
                plant.kind
            ),
            "kind = \"equations\" or \"difference_equations\" to write the plant as equations; for a built-in plant: sample_time, substeps, integrator, parameters",
        ));
    }
    Ok(())
}

/// A scenario's plant and the controller's model, built as for a run (the listing of
/// `strata plants --file` shows the plant).
#[derive(Debug)]
pub struct ScenarioPlant {
    /// `kind` as written (`cstr`, `equations`, …).
    pub kind: String,
    /// One-line description.
    pub description: String,
    /// Whether the plant is integrated (continuous) rather than a difference equation.
    pub continuous: bool,
    /// The simulated plant (signals, sample time, parameters with their uncertainty).
    pub plant: Box<dyn DiscreteModel>,
    /// The controller's prediction model (`[model]`).
    pub model: Box<dyn DiscreteModel>,
}

impl Scenario {
    /// The scenario's plant, built as for a run (`strata plants --file`).
    pub fn plant(&self) -> Result<ScenarioPlant, ScenarioError> {
        let section = &self.raw().plant;
        let built = build(section, self.raw().model.as_ref(), self.text())?;
        let (description, continuous) = match PlantKind::from_name(&section.kind) {
            Some(kind) => (kind.description().to_string(), kind.is_continuous()),
            None => (
                section.description.clone().unwrap_or_default(),
                section.kind == "equations",
            ),
        };
        Ok(ScenarioPlant {
            kind: section.kind.clone(),
            description,
            continuous,
            plant: built.plant,
            model: built.model,
        })
    }

    /// The equations of an equation plant (`None` for a built-in plant), compiled with the
    /// parameter values of `[plant.parameters]`.
    pub fn equations(&self) -> Result<Option<EquationModel>, ScenarioError> {
        let section = &self.raw().plant;
        match EQUATION_KINDS.iter().find(|(n, _)| *n == section.kind) {
            Some((_, form)) => compile(section, *form, self.text()).map(Some),
            None => Ok(None),
        }
    }
}
