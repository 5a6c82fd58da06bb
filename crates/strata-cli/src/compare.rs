//! `strata compare A.toml B.toml [C.toml …] --out DIR`: runs scenarios of one plant and writes
//! compare.md, compare.json and compare.svg — closed-loop cost with the first scenario's
//! weights, IAE per output, violations, statuses, step times and their ratio to the first run.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::json;
use strata::scenario::{BuiltScenario, Scenario};
use strata::sim::{RunComparison, SimOutcome, comparison_weights};

use crate::error::CliError;
use crate::output::write_atomic;
use crate::run::progress_bar;

struct Compared {
    path: PathBuf,
    built: BuiltScenario,
    outcome: SimOutcome,
    measures: RunComparison,
}

fn label(c: &Compared) -> String {
    format!("{} ({})", c.built.name, c.built.controller.name())
}

fn number(v: f64) -> serde_json::Value {
    if v.is_finite() {
        json!(v)
    } else {
        serde_json::Value::Null
    }
}

/// Runs the scenarios and writes the comparison.
pub fn compare(paths: &[PathBuf], out: &Path) -> Result<ExitCode, CliError> {
    let mut built = Vec::new();
    for path in paths {
        let text = crate::run::read_scenario(path)?;
        let scenario_error = |source| CliError::Scenario {
            path: path.clone(),
            source,
        };
        let scenario =
            Scenario::from_toml_str(&text, &path.display().to_string()).map_err(scenario_error)?;
        let one = scenario.build().map_err(scenario_error)?;
        for warning in &one.warnings {
            crate::console::warn(&format!("warning: {}: {warning}", path.display()));
        }
        built.push((path.clone(), one));
    }
    let Some((first_path, first)) = built.first() else {
        return Err(CliError::Compare {
            message: "no scenario given; accepted: two or more scenario files of one plant".into(),
        });
    };
    let signals = |b: &BuiltScenario| {
        let info = b.simulation.plant().info();
        (
            info.outputs
                .iter()
                .map(|s| s.name.clone())
                .collect::<Vec<_>>(),
            info.inputs
                .iter()
                .map(|s| s.name.clone())
                .collect::<Vec<_>>(),
        )
    };
    let reference_signals = signals(first);
    for (path, b) in &built[1..] {
        if signals(b) != reference_signals {
            return Err(CliError::Compare {
                message: format!(
                    "`{}` has other outputs or inputs than `{}`; accepted: scenarios of one plant (the same signals)",
                    path.display(),
                    first_path.display()
                ),
            });
        }
    }
    let (outputs, inputs) = (reference_signals.0.len(), reference_signals.1.len());
    let (gamma, lambda) = comparison_weights(
        first.problem.as_ref().map(|p| &p.objective),
        outputs,
        inputs,
    );
    let bounds = first.bounds.clone();
    let _claimed =
        crate::output::OutputDir::claim_for(out, &["compare.md", "compare.json", "compare.svg"])?;
    let mut runs = Vec::new();
    for (path, mut b) in built {
        let bar = progress_bar(b.simulation.steps() as u64, &b.name);
        let outcome = b.run(&mut |done, _| {
            if done % 25 == 0 {
                bar.set_position(done as u64);
            }
        });
        bar.finish_and_clear();
        let measures = RunComparison::of(&outcome.trajectory, &b.bounds, &gamma, &lambda);
        runs.push(Compared {
            path,
            built: b,
            outcome,
            measures,
        });
    }
    let base_time = runs[0].measures.step_time_us.0;
    let output_names = &reference_signals.0;
    // compare.md
    let mut md = String::new();
    md.push_str("# Comparison\n\n");
    md.push_str(&format!(
        "Closed-loop cost `Σ_k Σ_i γ_i (w_i − y_i(k+1))² + Σ_k Σ_i λ_i Δu_i(k)²` with the weights of the first scenario (γ = {gamma:?}, λ = {lambda:?}); IAE `Σ_k |w_i − y_i(k)|·Ts`; step times are the controller's wall clock in this run (not a benchmark).\n\n"
    ));
    md.push_str("| run | file | cost | ");
    for name in output_names {
        md.push_str(&format!("IAE {name} | "));
    }
    md.push_str("violations | statuses | step µs median / p95 / max | time ratio to the first | iterations median / max |\n|");
    for _ in 0..(8 + output_names.len()) {
        md.push_str("---|");
    }
    md.push('\n');
    let mut rows = Vec::new();
    for run in &runs {
        let m = &run.measures;
        let statuses = m
            .statuses
            .iter()
            .map(|(n, c)| format!("{n} {c}"))
            .collect::<Vec<_>>()
            .join(", ");
        let ratio = m.step_time_us.0 / base_time;
        md.push_str(&format!(
            "| {} | `{}` | {:.6e} | ",
            label(run),
            run.path.display(),
            m.cost
        ));
        for v in &m.iae {
            md.push_str(&if v.is_finite() {
                format!("{v:.4e} | ")
            } else {
                "– | ".into()
            });
        }
        md.push_str(&format!(
            "{} | {statuses} | {:.1} / {:.1} / {:.1} | {ratio:.2} | {} / {} |\n",
            m.violations,
            m.step_time_us.0,
            m.step_time_us.1,
            m.step_time_us.2,
            m.iterations.0,
            m.iterations.1
        ));
        if let Some(e) = &run.outcome.error {
            md.push_str(&format!(
                "\n> `{}` stopped early: {e}\n\n",
                run.path.display()
            ));
        }
        rows.push(json!({
            "scenario": run.built.name,
            "file": run.path.display().to_string(),
            "controller": run.built.controller.name(),
            "steps": run.outcome.trajectory.len(),
            "cost": number(m.cost),
            "iae": output_names.iter().zip(&m.iae).map(|(n, v)| (n.clone(), number(*v))).collect::<serde_json::Map<_, _>>(),
            "violations": m.violations,
            "statuses": m.statuses.iter().map(|(n, c)| ((*n).to_string(), json!(c))).collect::<serde_json::Map<_, _>>(),
            "unsolved_steps": m.unsolved(),
            "step_time_us": {"median": number(m.step_time_us.0), "p95": number(m.step_time_us.1), "max": number(m.step_time_us.2)},
            "time_ratio_to_first": number(ratio),
            "iterations": {"median": m.iterations.0, "max": m.iterations.1},
            "error": run.outcome.error.as_ref().map(|e| e.to_string()),
        }));
    }
    md.push_str("\n![the runs overlaid](compare.svg)\n");
    let document = json!({
        "output_weights": gamma,
        "move_weights": lambda,
        "runs": rows,
    });
    let mut events: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.built.simulation.events().iter().map(|e| e.time))
        .collect();
    events.sort_by(f64::total_cmp);
    events.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let overlaid: Vec<(String, &strata::sim::Trajectory)> = runs
        .iter()
        .map(|r| (label(r), &r.outcome.trajectory))
        .collect();
    let title = format!(
        "{} runs of {}",
        runs.len(),
        runs[0].built.simulation.plant().info().name
    );
    let svg_path = out.join("compare.svg");
    let svg = strata::io::comparison_svg(&title, &overlaid, &bounds, &events).map_err(|e| {
        CliError::Plot {
            path: svg_path.clone(),
            message: e.to_string(),
        }
    })?;
    write_atomic(&svg_path, svg.as_bytes())?;
    write_atomic(&out.join("compare.md"), md.as_bytes())?;
    let text = serde_json::to_string_pretty(&document).unwrap_or_else(|_| "{}".into());
    write_atomic(&out.join("compare.json"), text.as_bytes())?;
    for run in &runs {
        let m = &run.measures;
        crate::console::say(&format!(
            "{}: cost {:.6e}, {} violations, {} unsolved steps, median {:.1} µs per step ({:.2}× the first)",
            label(run),
            m.cost,
            m.violations,
            m.unsolved(),
            m.step_time_us.0,
            m.step_time_us.0 / base_time
        ));
    }
    crate::console::say(&format!(
        "wrote {}, {} and {}",
        out.join("compare.md").display(),
        out.join("compare.json").display(),
        svg_path.display()
    ));
    let stopped = runs.iter().any(|r| r.outcome.error.is_some());
    Ok(if stopped {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}
