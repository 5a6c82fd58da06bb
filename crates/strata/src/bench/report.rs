//! A benchmark report: the cases, the scaling curve and the targets they are held to, as a
//! terminal table, `bench.md` and `bench.json`.

use serde_json::{Value, json};

use super::{CaseResult, Machine, ScalingPoint};

/// A ratio the measurements are held to.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Short name, e.g. `robot: EPSAC faster than NMPC`.
    pub name: String,
    /// What is required, in words.
    pub required: String,
    /// The measured ratio.
    pub measured: f64,
    /// Whether it is met.
    pub met: bool,
}

/// Everything one `strata bench` measured.
#[derive(Debug, Clone)]
pub struct BenchReport {
    /// Where and when.
    pub machine: Machine,
    /// `--quick` (one loop per case, fewer scaling runs).
    pub quick: bool,
    /// The cases, in order.
    pub cases: Vec<CaseResult>,
    /// The per-step time against N2.
    pub scaling: Vec<ScalingPoint>,
}

fn number(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn micros(us: f64) -> String {
    if !us.is_finite() {
        "–".into()
    } else if us >= 1e4 {
        format!("{:.1} ms", us / 1e3)
    } else if us >= 1e3 {
        format!("{:.2} ms", us / 1e3)
    } else if us >= 10.0 {
        format!("{us:.1} µs")
    } else {
        format!("{us:.2} µs")
    }
}

impl BenchReport {
    /// The case `id`, if measured.
    pub fn case(&self, id: &str) -> Option<&CaseResult> {
        self.cases.iter().find(|c| c.case.id == id)
    }

    fn median_ratio(&self, slower: &str, faster: &str) -> Option<f64> {
        Some(self.case(slower)?.step_time_us.median / self.case(faster)?.step_time_us.median)
    }

    /// The targets the measured cases can be held to: EPSAC at least 5× faster than NMPC per
    /// step on the robot (the study: 18.7×); the SQP at least as fast as the PANOC backend at
    /// the same tolerance on the CSTR; the GA's step within 1.5× of its bare cost
    /// (its `M × generations` rollouts back to back); priority levels solved exactly: EPSAC on
    /// Fig. 6 at most 1/10 of the LMGA's step, NMPC on the CSTR's two-input levels at most 2 ms
    /// per step.
    pub fn targets(&self) -> Vec<Target> {
        let mut list = Vec::new();
        for exact in ["two_tank/epsac_levels", "two_tank/nmpc_levels"] {
            if let Some(r) = self.median_ratio(exact, "two_tank/lmga") {
                list.push(Target {
                    name: format!("{exact}: the exact levels against the LMGA per step"),
                    required: "exact / LMGA ≤ 0.1".into(),
                    measured: r,
                    met: r <= 0.1,
                });
            }
        }
        if let Some(c) = self.case("cstr_levels/nmpc_levels") {
            let ms = c.step_time_us.median / 1e3;
            list.push(Target {
                name: "cstr_levels/nmpc_levels: exact NMPC per step".into(),
                required: "median ≤ 2 ms".into(),
                measured: ms,
                met: ms <= 2.0,
            });
        }
        if let Some(r) = self.median_ratio("robot/nmpc", "robot/epsac") {
            list.push(Target {
                name: "robot: EPSAC faster than NMPC per step".into(),
                required: "NMPC / EPSAC ≥ 5 (the study: 18.7)".into(),
                measured: r,
                met: r >= 5.0,
            });
        }
        for problem in ["cstr_n20", "cstr_n200"] {
            if let Some(r) =
                self.median_ratio(&format!("{problem}/nmpc_panoc"), &format!("{problem}/nmpc"))
            {
                list.push(Target {
                    name: format!("{problem}: SQP at least as fast as PANOC"),
                    required: "PANOC / SQP ≥ 1".into(),
                    measured: r,
                    met: r >= 1.0,
                });
            }
        }
        for id in ["two_tank/lmga", "two_tank/psmga"] {
            if let Some(c) = self.case(id) {
                let r = c.step_time_us.median / c.bare_cost_us();
                list.push(Target {
                    name: format!("{id}: step within 1.5× of its bare cost"),
                    required: format!(
                        "step / ({:.0} rollouts back to back) ≤ 1.5",
                        c.rollouts_per_step()
                    ),
                    measured: r,
                    met: r <= 1.5,
                });
            }
        }
        list
    }

    /// The table of the cases, the scaling curve and the targets, in Markdown.
    pub fn markdown(&self) -> String {
        let m = &self.machine;
        let mut s = format!(
            "# strata bench\n\n{} · {} · {} threads · {} · strata {}{}{}\n\n",
            m.date,
            m.cpu,
            m.cores,
            m.os,
            m.version,
            if m.release_build {
                ""
            } else {
                " · DEBUG BUILD (times mean little)"
            },
            if self.quick { " · --quick" } else { "" },
        );
        s.push_str(
            "Per-step time: the controller's wall clock per sample, pooled over the timed closed loops. \
             Model work per step from one counted loop (F: model steps in f64; sensitivity passes: \
             steps with forward derivatives along that many directions). Bare cost, a lower bound: \
             for the GA its counted rollouts back to back, otherwise one rollout of the horizon. \
             Model work: every counted evaluation at its own speed, back to back (an estimate).\n\n",
        );
        s.push_str("| case | controller | samples × loops | median | p95 | max | unsolved | F per step | sensitivity passes (directions) | Jacobians | bare cost | step / bare | model work | step / model work |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for c in &self.cases {
            let e = &c.evaluations;
            let (bare, work) = (c.bare_cost_us(), c.model_work_us());
            s.push_str(&format!(
                "| {} | {} | {} × {} | {} | {} | {} | {} | {:.0} | {:.0} ({:.1}) | {:.0} | {} | {:.1} | {} | {:.2} |\n",
                c.case.id,
                c.controller,
                c.samples,
                c.runs,
                match &c.feedback_time_us {
                    Some(f) => format!(
                        "{} (feedback {})",
                        micros(c.step_time_us.median),
                        micros(f.median)
                    ),
                    None => micros(c.step_time_us.median),
                },
                micros(c.step_time_us.p95),
                micros(c.step_time_us.max),
                c.unsolved_steps,
                e.steps,
                e.tangent_passes,
                e.directions_per_pass,
                e.jacobians,
                micros(bare),
                c.step_time_us.median / bare,
                micros(work),
                c.step_time_us.median / work,
            ));
        }
        if !self.scaling.is_empty() {
            s.push_str(
                "\n## Per-step time against the prediction horizon (CSTR, Nu = 3)\n\n| N2 |",
            );
            let controllers = self.scaling_controllers();
            for c in &controllers {
                s.push_str(&format!(" {c} median |"));
            }
            s.push_str("\n|---|");
            for _ in &controllers {
                s.push_str("---|");
            }
            s.push('\n');
            let mut horizons: Vec<usize> =
                self.scaling.iter().map(|p| p.prediction_horizon).collect();
            horizons.sort_unstable();
            horizons.dedup();
            for n2 in horizons {
                s.push_str(&format!("| {n2} |"));
                for c in &controllers {
                    let v = self
                        .scaling
                        .iter()
                        .find(|p| p.prediction_horizon == n2 && &p.controller == c)
                        .map_or(f64::NAN, |p| p.step_time_us.median);
                    s.push_str(&format!(" {} |", micros(v)));
                }
                s.push('\n');
            }
        }
        let with_levels: Vec<&CaseResult> =
            self.cases.iter().filter(|c| !c.levels.is_empty()).collect();
        if !with_levels.is_empty() {
            s.push_str(
                "\n## Priority levels: what each level got (first timed loop)\n\n\
                 Per level (1 = highest): the samples at which it was met, those at which it gave \
                 way (unmet below met levels) and its largest violation `J` with its time. The GA \
                 accounts only for the levels its fitness looked at.\n\n\
                 | case | level | met | gave way | worst J (time) |\n|---|---|---|---|---|\n",
            );
            for c in with_levels {
                for l in &c.levels {
                    s.push_str(&format!(
                        "| {} | {} | {} of {} | {} | {} |\n",
                        c.case.id,
                        l.level,
                        l.met,
                        l.samples,
                        l.gave_way,
                        if l.worst_violation.is_finite() {
                            format!("{:.3e} ({} s)", l.worst_violation, l.worst_time)
                        } else {
                            "–".into()
                        },
                    ));
                }
            }
        }
        let targets = self.targets();
        if !targets.is_empty() {
            s.push_str(
                "\n## Targets\n\n| target | required | measured | met |\n|---|---|---|---|\n",
            );
            for t in &targets {
                s.push_str(&format!(
                    "| {} | {} | {:.2} | {} |\n",
                    t.name,
                    t.required,
                    t.measured,
                    if t.met { "yes" } else { "**no**" }
                ));
            }
        }
        s
    }

    /// The controllers of the scaling curve, in their first order.
    pub fn scaling_controllers(&self) -> Vec<String> {
        let mut list: Vec<String> = Vec::new();
        for p in &self.scaling {
            if !list.contains(&p.controller) {
                list.push(p.controller.clone());
            }
        }
        list
    }

    /// `bench.json`: the machine, every case with its times, model work and primitives, the
    /// scaling curve and the targets.
    pub fn json(&self) -> String {
        let m = &self.machine;
        let timing = |t: &crate::sim::TimingStats| json!({ "median": number(t.median), "p95": number(t.p95), "max": number(t.max) });
        let cases: Vec<Value> = self
            .cases
            .iter()
            .map(|c| {
                let e = &c.evaluations;
                let p = &c.primitives;
                json!({
                    "id": c.case.id,
                    "problem": c.case.problem,
                    "description": c.case.description,
                    "source": c.case.source,
                    "scenario": c.scenario,
                    "controller": c.controller,
                    "prediction_horizon": c.prediction_horizon,
                    "samples": c.samples,
                    "loops": c.runs,
                    "step_time_us": timing(&c.step_time_us),
                    "feedback_time_us": c.feedback_time_us.as_ref().map(timing),
                    "unsolved_steps": c.unsolved_steps,
                    "completed": c.completed,
                    "evaluations_per_step": {
                        "model_steps": number(e.steps),
                        "sensitivity_passes": number(e.tangent_passes),
                        "directions_per_pass": number(e.directions_per_pass),
                        "jacobians": number(e.jacobians),
                        "rollouts_of_the_horizon": number(c.rollouts_per_step()),
                    },
                    "primitives_us": {
                        "model_step": number(p.step_us),
                        "sensitivity_pass": number(p.tangent_pass_us),
                        "sensitivity_pass_directions": p.directions,
                        "jacobians": number(p.jacobians_us),
                        "rollout": number(p.rollout_us),
                    },
                    "bare_cost_us": number(c.bare_cost_us()),
                    "step_over_bare_cost": number(c.step_time_us.median / c.bare_cost_us()),
                    "model_work_us": number(c.model_work_us()),
                    "step_over_model_work": number(c.step_time_us.median / c.model_work_us()),
                    "levels": c.levels.iter().map(|l| json!({
                        "level": l.level,
                        "samples": l.samples,
                        "met": l.met,
                        "gave_way": l.gave_way,
                        "worst_violation": number(l.worst_violation),
                        "worst_time_s": number(l.worst_time),
                    })).collect::<Vec<Value>>(),
                })
            })
            .collect();
        let scaling: Vec<Value> = self
            .scaling
            .iter()
            .map(|p| {
                json!({
                    "controller": p.controller,
                    "prediction_horizon": p.prediction_horizon,
                    "loops": p.runs,
                    "step_time_us": timing(&p.step_time_us),
                })
            })
            .collect();
        let targets: Vec<Value> = self
            .targets()
            .iter()
            .map(|t| json!({ "name": t.name, "required": t.required, "measured": number(t.measured), "met": t.met }))
            .collect();
        let doc = json!({
            "machine": {
                "cpu": m.cpu,
                "cores": m.cores,
                "os": m.os,
                "strata_version": m.version,
                "release_build": m.release_build,
                "date": m.date,
            },
            "quick": self.quick,
            "cases": cases,
            "scaling": scaling,
            "targets": targets,
        });
        serde_json::to_string_pretty(&doc).unwrap_or_else(|_| "{}".into())
    }
}
