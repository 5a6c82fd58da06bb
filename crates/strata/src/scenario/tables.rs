//! General helpers for the TOML tables of a scenario file: a table read into a serde struct
//! (with the error of every key, or the first), the field names of such a struct (to split one
//! flat table between two structs), and one number or one number per input.

use std::collections::BTreeMap;

use serde::Deserialize;
use serde::de::DeserializeOwned;

use super::{ScenarioError, error::Problems, names};
use crate::model::Signal;

/// The field names of the serde struct `T`, as its derived `Deserialize` asks for them
/// (renamed fields by their file name, `#[serde(skip)]` fields left out).
pub(crate) fn fields_of<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    let mut names: &'static [&'static str] = &[];
    // The struct's `Deserialize` hands its field names to `deserialize_struct`.
    let _ = T::deserialize(FieldNames(&mut names));
    names
}

/// A deserialiser that records the field names a struct asks for, and deserialises nothing.
struct FieldNames<'a>(&'a mut &'static [&'static str]);

impl<'de> serde::Deserializer<'de> for FieldNames<'_> {
    type Error = serde::de::value::Error;

    fn deserialize_any<V: serde::de::Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
        Err(serde::de::Error::custom("not a struct"))
    }

    fn deserialize_struct<V: serde::de::Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        _visitor: V,
    ) -> Result<V::Value, Self::Error> {
        *self.0 = fields;
        Err(serde::de::Error::custom("field names recorded"))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
        ignored_any
    }
}

/// `table` split into the keys named in `names` and the others.
pub(crate) fn split(table: &toml::Table, names: &[&str]) -> (toml::Table, toml::Table) {
    table
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .partition(|(k, _)| names.contains(&k.as_str()))
}

/// `table` read into `T` (a `#[serde(default, deny_unknown_fields)]` settings struct), with
/// every key's error: a key that `T` refuses, or does not have, is reported as
/// `PREFIX.KEY` (located at that key) and left out, and the rest read again, so that one
/// pass names every bad key. `keys` is what an unknown key's message accepts.
pub(crate) fn read<T: DeserializeOwned + Default>(
    table: &toml::Table,
    prefix: &str,
    keys: &str,
    problems: &mut Problems,
) -> T {
    let mut table = table.clone();
    // Each round either succeeds or removes one key.
    for _ in 0..=table.len() {
        let error = match table.clone().try_into::<T>() {
            Ok(value) => return value,
            Err(error) => error,
        };
        let (key, error) = key_error(&error, prefix, keys);
        problems.push(error);
        match key {
            Some(key) if table.remove(&key).is_some() => {}
            _ => break,
        }
    }
    T::default()
}

/// The key a serde error of a table is about, and the error as a scenario error: serde's
/// "problem\nin `key`" and "unknown field `key`, expected …" name the key; a message of this
/// crate's settings ends with "; accepted: …".
fn key_error(error: &toml::de::Error, prefix: &str, keys: &str) -> (Option<String>, ScenarioError) {
    let message = super::limits::plain(error.to_string().trim_end());
    if let Some(rest) = message.strip_prefix("unknown field `")
        && let Some((key, _)) = rest.split_once('`')
    {
        let error = ScenarioError::invalid(format!("{prefix}.{key}"), "unknown key", keys);
        return (Some(key.to_string()), error);
    }
    let (problem, key) = match message.rsplit_once("\nin `") {
        Some((problem, key)) if key.ends_with('`') => (
            problem.to_string(),
            Some(key.trim_end_matches('`').to_string()),
        ),
        _ => (message.clone(), None),
    };
    let (problem, accepted) = match problem.split_once("; accepted: ") {
        Some((problem, accepted)) => (problem.to_string(), accepted.to_string()),
        None => (problem, keys.to_string()),
    };
    let field = match &key {
        Some(key) => format!("{prefix}.{key}"),
        None => prefix.to_string(),
    };
    (key, ScenarioError::invalid(field, problem, accepted))
}

/// The keys of `names` for a message: `a, b, c`.
pub(crate) fn key_list(names: &[&[&str]]) -> String {
    names.concat().join(", ")
}

/// Deserialises a table into a section type, naming `field` in errors.
pub(crate) fn parse_table<T: serde::de::DeserializeOwned>(
    table: &toml::Table,
    field: &str,
    accepted: &str,
) -> Result<T, ScenarioError> {
    table.clone().try_into().map_err(|e: toml::de::Error| {
        // serde's "problem\nin `key`": the key belongs in the field.
        let message = super::limits::plain(e.to_string().trim_end());
        match message.rsplit_once("\nin `") {
            Some((problem, key)) if key.ends_with('`') => ScenarioError::invalid(
                format!("{field}.{}", key.trim_end_matches('`')),
                problem,
                accepted,
            ),
            _ => ScenarioError::invalid(field, message, accepted),
        }
    })
}

/// A number, or one value per input by name.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum PerInput {
    One(f64),
    Each(BTreeMap<String, f64>),
}

/// A number for every input, or one for all.
pub(crate) fn per_input(
    value: Option<PerInput>,
    default: Vec<f64>,
    inputs: &[Signal],
    field: &str,
) -> Result<Vec<f64>, ScenarioError> {
    match value {
        None => Ok(default),
        Some(PerInput::One(v)) => Ok(vec![v]),
        Some(PerInput::Each(table)) => names::complete(inputs, &table, field),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{EpsacSettings, TrackingQpSettings};

    #[test]
    fn field_names_are_those_of_the_file() {
        assert_eq!(
            fields_of::<TrackingQpSettings>(),
            [
                "hessian_regularisation",
                "input_scaling",
                "qp_backend",
                "max_duration"
            ]
        );
        let epsac = fields_of::<EpsacSettings>();
        assert!(epsac.contains(&"sensitivity") && !epsac.contains(&"tracking"));
    }

    #[test]
    fn every_bad_key_is_reported_and_the_rest_read() {
        let table: toml::Table = toml::from_str(
            "max_iterations = -1\nsensitivity = \"exact\"\nspeed = 3\ntolerance = 1e-3",
        )
        .expect("toml");
        let mut problems = Problems::default();
        let settings: EpsacSettings = read(&table, "controller", "the keys", &mut problems);
        assert!((settings.tolerance - 1e-3).abs() < 1e-18);
        let errors = problems
            .into_result()
            .err()
            .map(ScenarioError::into_errors)
            .unwrap_or_default();
        let fields: Vec<String> = errors
            .iter()
            .map(|e| match e {
                ScenarioError::Invalid { field, .. } => field.clone(),
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(
            fields,
            [
                "controller.max_iterations",
                "controller.sensitivity",
                "controller.speed"
            ],
            "{errors:?}"
        );
        let message = errors[1].to_string();
        assert!(
            message.contains("unknown choice `exact`") && message.contains("accepted: lti, ltv"),
            "{message}"
        );
    }
}
