//! `strata plants`: the built-in plants with their signals and parameters.

use std::fmt::Write as _;
use std::io::Write as _;
use std::process::ExitCode;

use strata::plants::PlantKind;

use crate::error::CliError;

fn number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The listing as text.
pub fn listing() -> String {
    let mut out = String::new();
    for kind in PlantKind::ALL {
        let info = kind.info();
        let _ = writeln!(out, "{} — {}", kind.name(), kind.description());
        let _ = writeln!(
            out,
            "  sample time {} s (default){}",
            kind.default_sample_time(),
            if kind.is_continuous() {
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
        for p in kind.parameters() {
            let value = match p.uncertainty {
                Some(d) => format!("{} ± {}", number(p.value), number(d)),
                None => number(p.value),
            };
            let _ = writeln!(
                out,
                "    {:<18} {:<22} {:<13} {}",
                p.name, value, p.unit, p.description
            );
        }
        out.push('\n');
    }
    out
}

pub fn plants() -> Result<ExitCode, CliError> {
    // A closed pipe (`strata plants | head`) is not an error worth a message.
    let _ = std::io::stdout().lock().write_all(listing().as_bytes());
    Ok(ExitCode::SUCCESS)
}
