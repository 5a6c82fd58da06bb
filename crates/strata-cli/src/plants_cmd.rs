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
    let mut out = String::new();
    entry(
        &mut out,
        &heading,
        &format!("{} s (from {})", plant.plant.sample_time(), path.display()),
        plant.continuous,
        info,
        &plant.plant.parameters(),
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
