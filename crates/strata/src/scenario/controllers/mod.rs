//! Builds the controller named by `[controller] kind = "..."`; one file per kind.

mod epsac;
mod hold;
mod lmga;
mod schedule;

use super::{BuildContext, BuiltController, ScenarioError};

/// Every accepted controller kind.
pub const KINDS: &[&str] = &["hold", "schedule", "lmga", "psmga", "epsac"];

pub(crate) fn build(
    table: &toml::Table,
    context: &BuildContext<'_>,
) -> Result<BuiltController, ScenarioError> {
    let kind = match table.get("kind") {
        Some(toml::Value::String(kind)) => kind.as_str(),
        Some(other) => {
            return Err(ScenarioError::invalid(
                "controller.kind",
                format!("{other} is not a string"),
                KINDS.join(", "),
            ));
        }
        None => {
            return Err(ScenarioError::invalid(
                "controller.kind",
                "missing",
                KINDS.join(", "),
            ));
        }
    };
    let mut rest = table.clone();
    rest.remove("kind");
    match kind {
        "hold" => hold::build(&rest, context),
        "schedule" => schedule::build(&rest, context),
        "lmga" | "psmga" => lmga::build(&rest, context, kind),
        "epsac" => epsac::build(&rest, context),
        other => Err(ScenarioError::invalid(
            "controller.kind",
            format!("unknown controller `{other}`"),
            KINDS.join(", "),
        )),
    }
}

/// Deserialises a controller table into its section type, naming the controller in errors.
pub(crate) fn section<T: serde::de::DeserializeOwned>(
    table: &toml::Table,
    kind: &str,
) -> Result<T, ScenarioError> {
    table.clone().try_into().map_err(|e: toml::de::Error| {
        ScenarioError::invalid(
            "controller",
            format!("{e}").trim_end().to_string(),
            format!("the fields of a `{kind}` controller (see the README)"),
        )
    })
}
