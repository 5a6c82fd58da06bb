//! Every shipped scenario, every file under `scenarios/` (listed by the build script, so a
//! new file is counted), ends every step with a status that counts as solved, unless an
//! experiment explains its unsolved steps with a check of its own ([`EXPECTED_UNSOLVED`]); a
//! campaign (a file with `[sweep]`) is run by its own experiment.
//!
//! A step counts as solved when its status is `solved` (the optimiser converged) or `open`
//! (the controller holds or schedules inputs and optimises nothing). Every other status
//! (`max_iterations`, `not_converged`, `no_feasible_candidate`, `infeasible`,
//! `numerical_failure`, `out_of_time`, `degraded_estimate`) is unsolved: the input applied is
//! a fallback, a last iterate or computed on a degraded estimate.

use super::{Check, Experiment, ExperimentResult};
use crate::scenario::{BuiltScenario, Scenario};
use crate::sim::{SimOutcome, UnsolvedSteps};
use crate::strata_error::StrataError;

/// The experiment.
pub(super) const SCENARIOS_SOLVED: Experiment = Experiment {
    id: "scenarios-solved",
    title: "Every shipped scenario solves every step (statuses solved or open)",
    run,
};

// `SCENARIO_FILES`: every `*.toml` under `scenarios/`, listed by the build script.
include!(concat!(env!("OUT_DIR"), "/scenario_files.rs"));

/// The campaigns (files with a `[sweep]` table, many runs each) and the experiment that runs
/// and checks each. A campaign not listed here fails this experiment.
const CAMPAIGNS: [(&str, &str); 2] = [
    ("cstr/epsac_ekf_sweep.toml", "ekf-cstr-campaign"),
    ("cstr/nmpc_ekf_sweep.toml", "ekf-cstr-campaign-nmpc"),
];

/// Scenarios with steps that end unsolved, each explained by a check of an experiment: the
/// number measured when that check was written (pinned: more or fewer is a change to look
/// at), the check that explains them, and why.
/// None today: every shipped scenario solves every step.
const EXPECTED_UNSOLVED: [(&str, usize, &str); 0] = [];

/// The `description` of the shipped scenario whose `name` is `name` (a human title for its
/// figures), `None` when no shipped scenario has that name.
pub fn scenario_description(name: &str) -> Option<String> {
    SCENARIO_FILES.iter().find_map(|(_, text)| {
        let table: toml::Table = toml::from_str(text).ok()?;
        let named = table.get("name").and_then(|v| v.as_str()) == Some(name);
        named
            .then(|| table.get("description").and_then(|v| v.as_str()))
            .flatten()
            .map(str::to_string)
    })
}

/// Whether a scenario text is a campaign (has a `[sweep]` table).
fn is_campaign(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("sweep"))
}

fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    for &(file, text) in SCENARIO_FILES {
        let name = format!("scenarios-solved/{file}");
        if is_campaign(text) {
            let runner = CAMPAIGNS.iter().find(|(f, _)| *f == file);
            result.checks.push(
                Check::holds(&format!("{name}/run-by-an-experiment"), runner.is_some())
                    .with_detail(match runner {
                        Some((_, id)) => format!("a campaign: run and checked by experiment {id}"),
                        None => "a campaign that no experiment runs".into(),
                    })
                    .chosen("every shipped scenario is checked: a campaign by its own experiment"),
            );
            continue;
        }
        let mut built = Scenario::from_toml_str(text, file).and_then(|s| s.build())?;
        let outcome = built.run(&mut |_, _| {});
        result.checks.push(solved_check(file, &built, &outcome));
    }
    Ok(result)
}

/// The check of one scenario run: the number of steps that did not end solved or open, at
/// most 0, or the count `EXPECTED_UNSOLVED` lists for it; not measured (NaN) when the run
/// stopped early or recorded fewer steps than planned.
pub fn solved_check(file: &str, built: &BuiltScenario, outcome: &SimOutcome) -> Check {
    let name = format!("scenarios-solved/{file}");
    let unsolved = UnsolvedSteps::of(&outcome.trajectory);
    let planned = built.simulation.steps();
    let expected = EXPECTED_UNSOLVED.iter().find(|(f, _, _)| *f == file);
    let (limit, reason) = match expected {
        Some((_, n, why)) => (*n, *why),
        None => (
            0,
            "a shipped scenario must solve every step (statuses solved or open)",
        ),
    };
    let complete = outcome.trajectory.len() == planned && planned > 0;
    let detail = match (&outcome.error, unsolved.first) {
        (Some(e), _) => format!("stopped early: {e}"),
        (None, _) if !complete => format!(
            "not measured: {} of {planned} steps recorded",
            outcome.trajectory.len()
        ),
        (None, None) => format!("{} steps, all solved or open", outcome.trajectory.len()),
        (None, Some(k)) => format!(
            "{} of {} steps unsolved ({}); the first at step {k}",
            unsolved.total(),
            outcome.trajectory.len(),
            unsolved.describe()
        ),
    };
    let measured = if outcome.error.is_some() || !complete {
        f64::NAN
    } else {
        unsolved.total() as f64
    };
    let check = if limit == 0 {
        Check::at_most(&format!("{name}/unsolved-steps"), 0.0, measured)
    } else {
        Check::absolute(
            &format!("{name}/unsolved-steps"),
            limit as f64,
            measured,
            0.0,
        )
    };
    check.with_detail(detail).chosen(reason)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn listed_on_disk(dir: &std::path::Path, prefix: &str, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).expect("scenarios/") {
            let path = entry.expect("an entry").path();
            let name = path
                .file_name()
                .expect("a name")
                .to_string_lossy()
                .into_owned();
            if path.is_dir() {
                listed_on_disk(&path, &format!("{prefix}{name}/"), out);
            } else if name.ends_with(".toml") {
                out.push(format!("{prefix}{name}"));
            }
        }
    }

    #[test]
    fn every_file_of_the_scenarios_directory_is_counted() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut on_disk = Vec::new();
        listed_on_disk(&dir, "", &mut on_disk);
        on_disk.sort();
        let listed: Vec<String> = SCENARIO_FILES.iter().map(|(f, _)| f.to_string()).collect();
        assert_eq!(listed, on_disk);
        for (file, _) in CAMPAIGNS {
            let text = SCENARIO_FILES
                .iter()
                .find(|(f, _)| *f == file)
                .expect(file)
                .1;
            assert!(is_campaign(text), "{file}");
        }
        for (file, _, _) in EXPECTED_UNSOLVED {
            assert!(listed.iter().any(|f| f == file), "{file}");
        }
    }
}
