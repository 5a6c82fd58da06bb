//! `strata plants`: the built-in plants with their signals and parameters.

use std::process::ExitCode;

use strata::plants::PlantKind;

use crate::error::CliError;

pub fn plants() -> Result<ExitCode, CliError> {
    for kind in PlantKind::ALL {
        let info = kind.info();
        println!("{} — {}", kind.name(), kind.description());
        println!(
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
            println!("  {title}: {}", list.join(", "));
        }
        println!("  parameters:");
        for p in kind.parameters() {
            let uncertainty = p.uncertainty.map(|d| format!(" ± {d}")).unwrap_or_default();
            println!(
                "    {:<18} {:>14}{:<14} {:<14} {}",
                p.name, p.value, uncertainty, p.unit, p.description
            );
        }
        println!();
    }
    Ok(ExitCode::SUCCESS)
}
