//! Several scenarios of one plant run and measured alike (`strata compare`, and the bindings):
//! the study's closed-loop cost with the first scenario's weights for every run, IAE,
//! violations, statuses, step times and their ratio to the first run.

use serde_json::{Value, json};

use super::BuiltScenario;
use crate::io::{OutputError, comparison_svg};
use crate::problem::Bounds;
use crate::sim::{RunComparison, SimOutcome, Trajectory, comparison_weights};

/// One scenario of a comparison, run and measured.
#[derive(Debug)]
pub struct ComparedRun {
    /// Where the scenario comes from (a path, for messages and the table).
    pub file: String,
    /// The scenario.
    pub built: BuiltScenario,
    /// Its run.
    pub outcome: SimOutcome,
    /// Its measures, with the comparison's weights.
    pub measures: RunComparison,
}

impl ComparedRun {
    /// `name (controller)`.
    pub fn label(&self) -> String {
        format!("{} ({})", self.built.name, self.built.controller.name())
    }
}

/// Runs of one plant, measured with one set of weights.
#[derive(Debug)]
pub struct Comparison {
    /// The runs, in the order given.
    pub runs: Vec<ComparedRun>,
    /// `γ` of the first scenario's tracking objective (1 where it has none).
    pub output_weights: Vec<f64>,
    /// `λ` of the first scenario's tracking objective (0 where it has none).
    pub move_weights: Vec<f64>,
    /// The first scenario's bounds (drawn in the figure).
    pub bounds: Bounds,
}

fn signals(b: &BuiltScenario) -> (Vec<String>, Vec<String>) {
    let info = b.simulation.plant().info();
    (
        info.outputs.iter().map(|s| s.name.clone()).collect(),
        info.inputs.iter().map(|s| s.name.clone()).collect(),
    )
}

fn number(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

impl Comparison {
    /// Runs `scenarios` (`(file, scenario)`) one after the other; `progress(run, done, total)`
    /// after every sample of run `run`. An error (as text) when there is no scenario or when
    /// one has other outputs or inputs than the first.
    pub fn run(
        scenarios: Vec<(String, BuiltScenario)>,
        progress: &mut dyn FnMut(usize, usize, usize),
    ) -> Result<Self, String> {
        Self::check(&scenarios)?;
        let first = &scenarios[0].1;
        let expected = signals(first);
        let (output_weights, move_weights) = comparison_weights(
            first.problem.as_ref().map(|p| &p.objective),
            expected.0.len(),
            expected.1.len(),
        );
        let bounds = first.bounds.clone();
        let mut runs = Vec::with_capacity(scenarios.len());
        for (i, (file, mut built)) in scenarios.into_iter().enumerate() {
            let outcome = built.run(&mut |done, total| progress(i, done, total));
            let measures = RunComparison::of(
                &outcome.trajectory,
                &built.bounds,
                &output_weights,
                &move_weights,
            );
            runs.push(ComparedRun {
                file,
                built,
                outcome,
                measures,
            });
        }
        Ok(Self {
            runs,
            output_weights,
            move_weights,
            bounds,
        })
    }

    /// Whether `scenarios` can be compared: at least one, all with the first one's outputs
    /// and inputs; the reason (as text) when not.
    pub fn check(scenarios: &[(String, BuiltScenario)]) -> Result<(), String> {
        let Some((first_file, first)) = scenarios.first() else {
            return Err(
                "no scenario given; accepted: two or more scenario files of one plant".into(),
            );
        };
        let expected = signals(first);
        for (file, b) in &scenarios[1..] {
            if signals(b) != expected {
                return Err(format!(
                    "`{file}` has other outputs or inputs than `{first_file}`; accepted: scenarios of one plant (the same signals)"
                ));
            }
        }
        Ok(())
    }

    /// Median step time of run `i` over the first run's.
    pub fn time_ratio(&self, i: usize) -> f64 {
        self.runs[i].measures.step_time_us.0 / self.runs[0].measures.step_time_us.0
    }

    /// Output names (the first run's).
    pub fn output_names(&self) -> Vec<String> {
        signals(&self.runs[0].built).0
    }

    /// Input names (the first run's).
    pub fn input_names(&self) -> Vec<String> {
        signals(&self.runs[0].built).1
    }

    /// The `compare.json` document: the weights and a row per run.
    pub fn json(&self) -> String {
        let names = self.output_names();
        let input_names = self.input_names();
        let rows: Vec<Value> = self
            .runs
            .iter()
            .enumerate()
            .map(|(i, run)| {
                let m = &run.measures;
                json!({
                    "scenario": run.built.name,
                    "file": run.file,
                    "controller": run.built.controller.name(),
                    "steps": run.outcome.trajectory.len(),
                    "cost": number(m.cost),
                    "iae": names.iter().zip(&m.iae).map(|(n, v)| (n.clone(), number(*v))).collect::<serde_json::Map<_, _>>(),
                    "violations": m.violations,
                    "statuses": m.statuses.iter().map(|(n, c)| ((*n).to_string(), json!(c))).collect::<serde_json::Map<_, _>>(),
                    "unsolved_steps": m.unsolved(),
                    "step_time_us": {"median": number(m.step_time_us.0), "p95": number(m.step_time_us.1), "max": number(m.step_time_us.2)},
                    "feedback_time_us": {"median": number(m.feedback_time_us.0), "p95": number(m.feedback_time_us.1), "max": number(m.feedback_time_us.2)},
                    "prepared": m.prepared,
                    "time_ratio_to_first": number(self.time_ratio(i)),
                    "iterations": {"median": m.iterations.0, "max": m.iterations.1},
                    "input_total_variation": input_names.iter().zip(&m.input_total_variation).map(|(n, v)| (n.clone(), number(*v))).collect::<serde_json::Map<_, _>>(),
                    "levels_met": m.levels_met.iter().map(|v| number(*v)).collect::<Vec<_>>(),
                    "error": run.outcome.error.as_ref().map(|e| e.to_string()),
                })
            })
            .collect();
        let document = json!({
            "output_weights": self.output_weights,
            "move_weights": self.move_weights,
            "runs": rows,
        });
        serde_json::to_string_pretty(&document).unwrap_or_else(|_| "{}".into())
    }

    /// `compare.svg`: every run overlaid, one panel per output and input, with the bounds
    /// and the event times.
    pub fn svg(&self) -> Result<String, OutputError> {
        let mut events: Vec<f64> = self
            .runs
            .iter()
            .flat_map(|r| r.built.simulation.events().iter().map(|e| e.time))
            .collect();
        events.sort_by(f64::total_cmp);
        events.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let overlaid: Vec<(String, &Trajectory)> = self
            .runs
            .iter()
            .map(|r| (r.label(), &r.outcome.trajectory))
            .collect();
        let title = format!(
            "{} runs of {}",
            self.runs.len(),
            self.runs[0].built.simulation.plant().info().name
        );
        comparison_svg(&title, &overlaid, &self.bounds, &events)
    }
}
