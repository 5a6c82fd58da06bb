//! `strata plants [--file SCENARIO]`: the built-in plants, or a scenario file's plant, with
//! their signals and parameters.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;

use strata::model::{ModelInfo, Parameter};
use strata::plants::PlantKind;
use strata::scenario::Scenario;

use crate::error::CliError;

fn number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// One plant's entry: the heading, the sample-time line, signals and parameters.
fn entry(
    out: &mut String,
    heading: &str,
    sample_time: &str,
    continuous: bool,
    info: &ModelInfo,
    parameters: &[Parameter],
) {
    let _ = writeln!(out, "{heading}");
    let _ = writeln!(
        out,
        "  sample time {sample_time}{}",
        if continuous {
            format!(", model time unit {} s", info.seconds_per_time_unit)
        } else {
            String::new()
        }
    );
    for (title, signals) in [
        ("states", &info.states),
        ("inputs", &info.inputs),
        ("outputs", &info.outputs),
    ] {
        let list: Vec<String> = signals
            .iter()
            .map(|s| format!("{} [{}]", s.name, s.unit))
            .collect();
        let _ = writeln!(out, "  {title}: {}", list.join(", "));
    }
    let _ = writeln!(
        out,
        "  parameters (name, default, ± published uncertainty, unit):"
    );
    for p in parameters {
        let value = match (p.interval, p.uncertainty) {
            (Some([low, high]), _) => {
                format!("{} in [{}, {}]", number(p.value), number(low), number(high))
            }
            (None, Some(d)) => format!("{} ± {}", number(p.value), number(d)),
            (None, None) => number(p.value),
        };
        let line = format!(
            "    {:<18} {:<22} {:<13} {}",
            p.name, value, p.unit, p.description
        );
        let _ = writeln!(out, "{}", line.trim_end());
    }
    out.push('\n');
}

/// The listing of the built-in plants as text.
pub fn listing() -> String {
    let mut out = String::new();
    for kind in PlantKind::ALL {
        entry(
            &mut out,
            &format!("{} — {}", kind.name(), kind.description()),
            &format!("{} s (default)", kind.default_sample_time()),
            kind.is_continuous(),
            &kind.info(),
            &kind.parameters(),
        );
    }
    out
}

/// The trailing comments of the `[plant.parameters]` lines of a scenario file, by parameter
/// name: an equation file gives its parameters' units there (`k10 = 1.287e12  # 1/h`,
/// `c_a0 = 5.10  # mol/l, feed concentration`). A line without a comment right after one of
/// the same family (`A2 = 32.0` after `A1 = 28.0  # cm^2, cross-sections`: the name without its
/// trailing digits) shares that comment.
fn parameter_comments(text: &str) -> Vec<(String, String)> {
    let family = |name: &str| {
        name.trim_end_matches(|c: char| c.is_ascii_digit())
            .to_string()
    };
    let mut previous: Option<(String, String)> = None;
    let mut section = String::new();
    let mut comments = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(header) = line.strip_prefix('[') {
            section = header
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .replace([' ', '"'], "");
            continue;
        }
        if section != "plant.parameters" {
            continue;
        }
        let Some((name, _)) = line.split_once('=') else {
            continue;
        };
        let name = name.trim().trim_matches('"');
        if name.is_empty() || name.contains('#') {
            continue;
        }
        let comment = match line.split_once('#') {
            Some((_, comment)) if !comment.trim().is_empty() => comment.trim().to_string(),
            _ => match &previous {
                Some((kin, comment)) if *kin == family(name) && !kin.is_empty() => comment.clone(),
                _ => {
                    previous = None;
                    continue;
                }
            },
        };
        previous = Some((family(name), comment.clone()));
        comments.push((name.to_string(), comment));
    }
    comments
}

/// A parameter's comment as (unit, description): the text before the first comma is a unit
/// when it looks like one (short, and a symbol such as `/`, `^`, `%`, a digit or a bracket, or a
/// single short word: `1/h`, `kJ/(kg K)`, `cm^2`, `K`, `degC`); else the whole comment is the
/// description.
fn unit_and_description(comment: &str) -> (String, String) {
    let (head, rest) = comment
        .split_once(',')
        .map_or((comment, ""), |(h, r)| (h.trim(), r.trim()));
    let symbolic = head
        .chars()
        .any(|c| "/^%()[]*·".contains(c) || c.is_ascii_digit());
    let one_word = !head.contains(' ') && head.chars().count() <= 5;
    if !head.is_empty() && head.chars().count() <= 14 && (symbolic || one_word) {
        (head.to_string(), rest.to_string())
    } else {
        (String::new(), comment.to_string())
    }
}

/// The listing of a scenario file's plant as text.
pub fn file_listing(path: &Path) -> Result<String, CliError> {
    let text = crate::run::read_scenario(path)?;
    let scenario_error = |source| CliError::Scenario {
        path: path.to_path_buf(),
        source,
    };
    let scenario =
        Scenario::from_toml_str(&text, &path.display().to_string()).map_err(scenario_error)?;
    let plant = scenario.plant().map_err(scenario_error)?;
    let info = plant.plant.info();
    let mut heading = format!("{} (kind = \"{}\")", info.name, plant.kind);
    if !plant.description.is_empty() {
        heading.push_str(&format!(" — {}", plant.description));
    }
    // An equation plant's parameters have the units and descriptions of the file's comments.
    let comments = parameter_comments(&text);
    let mut parameters = plant.plant.parameters();
    for p in &mut parameters {
        if let Some((_, comment)) = comments.iter().find(|(n, _)| *n == p.name)
            && p.unit.is_empty()
            && p.description.is_empty()
        {
            (p.unit, p.description) = unit_and_description(comment);
        }
    }
    let mut out = String::new();
    entry(
        &mut out,
        &heading,
        &format!("{} s (from {})", plant.plant.sample_time(), path.display()),
        plant.continuous,
        info,
        &parameters,
    );
    Ok(out)
}

pub fn plants(file: Option<&Path>) -> Result<ExitCode, CliError> {
    let text = match file {
        None => listing(),
        Some(path) => file_listing(path)?,
    };
    // A closed pipe (`strata plants | head`) is not an error worth a message.
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(ExitCode::SUCCESS)
}
