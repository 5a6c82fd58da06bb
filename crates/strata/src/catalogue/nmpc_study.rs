//! Standard NMPC against nonlinear EPSAC, the comparison of the study (SPEC B.2-B.6): the
//! robot setpoint, CSTR setpoint changes with two horizons (and the two local minima of the
//! long one), and the CSTR Fig. 2 scenario with Chen et al.'s NMPC settings.

use super::epsac_study::segment_checks;
use super::{Check, Experiment, ExperimentResult};
use crate::control::ControlStatus;
use crate::error::{SimError, StrataError};
use crate::scenario::{BuiltScenario, Scenario};
use crate::sim::{SimOutcome, Summary, Trajectory};

/// The robot: NMPC and EPSAC on one problem.
pub(super) const ROBOT: Experiment = Experiment {
    id: "nmpc-robot",
    title: "Standard NMPC (single shooting, SQP, adjoint gradients) against EPSAC on the 1R-1P robot",
    run: run_robot,
};

/// CSTR setpoint change 1.09 → 0.8 with N2 = 20, Nu = 20 and N2 = 200, Nu = 3.
pub(super) const CSTR_SETPOINT: Experiment = Experiment {
    id: "nmpc-cstr-setpoint",
    title: "NMPC against EPSAC on the CSTR: c_B 1.09 → 0.8 with N2 = 20, Nu = 20 and N2 = 200, Nu = 3",
    run: run_setpoint,
};

/// The Fig. 2 scenario with Chen et al.'s NMPC settings.
pub(super) const CSTR_FIG2: Experiment = Experiment {
    id: "nmpc-cstr-fig2",
    title: "NMPC with Chen et al.'s settings (N2 = 200, Nu = 3, blocks of 2, λ = 0) on the CSTR Fig. 2 scenario",
    run: run_fig2,
};

const ROBOT_SCENARIOS: [(&str, &str); 2] = [
    (
        "epsac_setpoint.toml",
        include_str!("../../../../scenarios/robot/epsac_setpoint.toml"),
    ),
    (
        "epsac_setpoint_r027.toml",
        include_str!("../../../../scenarios/robot/epsac_setpoint_r027.toml"),
    ),
];
const SETPOINT_N20: &str = include_str!("../../../../scenarios/cstr/nmpc_setpoint_n20.toml");
const SETPOINT_N200: &str = include_str!("../../../../scenarios/cstr/nmpc_setpoint_n200.toml");
const FIG2: &str = include_str!("../../../../scenarios/cstr/nmpc_fig2.toml");

/// The study reports the whole robot experiment as 39.2 min (NMPC) against 2.1 min (EPSAC).
const STUDY_TIME_RATIO: f64 = 39.2 / 2.1;
/// Closed-loop costs of NMPC and EPSAC on the robot within 1 % of each other (the study:
/// "almost identical responses"; the band is chosen).
const ROBOT_COST_TOLERANCE: f64 = 0.01;
/// Outputs of the two within 1e-2 at every sample (chosen for "almost identical").
const ROBOT_TRAJECTORY_TOLERANCE: f64 = 1e-2;
/// First moves of NMPC and converged exact-LTV EPSAC within 1e-4 of the input range.
const FIRST_MOVE_TOLERANCE: f64 = 1e-4;
/// Closed-loop costs of solvers of one problem within 0.1 %.
const SAME_COST: f64 = 1e-3;

/// Replaces the first `from` of a scenario text, or fails.
fn variant(text: &str, from: &str, to: &str) -> Result<String, StrataError> {
    if !text.contains(from) {
        return Err(StrataError::Sim(SimError::Controller {
            step: 0,
            source: crate::error::ControlError::InvalidSetting {
                field: "scenario".into(),
                value: from.into(),
                accepted: "a scenario line to replace".into(),
            },
        }));
    }
    Ok(text.replacen(from, to, 1))
}

/// A finished run.
struct Run {
    built: BuiltScenario,
    outcome: SimOutcome,
}

fn run(text: &str, file: &str) -> Result<Run, StrataError> {
    let mut built = Scenario::from_toml_str(text, file)?.build()?;
    let outcome = built.run(&mut |_, _| {});
    if let Some(error) = outcome.error.clone() {
        return Err(StrataError::Sim(error));
    }
    Ok(Run { built, outcome })
}

/// The study's closed-loop cost `Σ_k Σ_i γ_i (w_i − y_i(k+1))² + Σ_k Σ_i λ_i Δu_i(k)²` of a
/// trajectory, with unit γ on the outputs that have a reference and the given λ.
pub(crate) fn closed_loop_cost(t: &Trajectory, move_weights: &[f64]) -> f64 {
    let mut cost = 0.0;
    let mut previous = t.initial_input.clone();
    for (k, s) in t.steps.iter().enumerate() {
        if let Some(next) = t.steps.get(k + 1) {
            for (y, w) in next.outputs.iter().zip(&s.reference) {
                if w.is_finite() {
                    cost += (w - y) * (w - y);
                }
            }
        }
        for ((u, before), lambda) in s.input.iter().zip(&previous).zip(move_weights) {
            cost += lambda * (u - before) * (u - before);
        }
        previous.clone_from(&s.input);
    }
    cost
}

fn unsolved(t: &Trajectory) -> usize {
    t.steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .count()
}

fn median_time(t: &Trajectory) -> f64 {
    let mut times: Vec<f64> = t.steps.iter().map(|s| s.compute_time_us).collect();
    times.sort_by(f64::total_cmp);
    times.get(times.len() / 2).copied().unwrap_or(f64::NAN)
}

fn with_kind(text: &str, kind: &str) -> Result<String, StrataError> {
    variant(text, "\nkind = \"epsac\"", &format!("\nkind = \"{kind}\""))
}

/// Torque ranges of the robot, N m (SPEC B.5).
const TORQUE_RANGES: [f64; 2] = [40.0, 20.0];
/// Move bounds of the robot's rate-bounded variant, N m per sample (a choice: they bind in the
/// first samples of both setpoint changes).
const ROBOT_RATE_BOUNDS: [f64; 2] = [4.0, 2.0];
/// PANOC's tolerance in the cross-checks (on γ·‖fixed-point residual‖).
const PANOC_TOLERANCE: f64 = 1e-9;

/// The largest first-move difference relative to the torque ranges over the sample pairs
/// `both` keeps (NaN if any is), and the number of pairs kept.
fn first_move_distance(
    a: &Trajectory,
    b: &Trajectory,
    both: impl Fn(&crate::sim::StepRecord, &crate::sim::StepRecord) -> bool,
) -> (f64, usize) {
    let kept: Vec<_> = a
        .steps
        .iter()
        .zip(&b.steps)
        .filter(|(x, y)| both(x, y))
        .collect();
    let largest = kept
        .iter()
        .flat_map(|(x, y)| (0..2).map(move |l| (x.input[l] - y.input[l]).abs() / TORQUE_RANGES[l]))
        .fold(0.0f64, |m, v| if v.is_nan() { f64::NAN } else { m.max(v) });
    (largest, kept.len())
}

/// Both steps ended `solved`.
fn both_solved(a: &crate::sim::StepRecord, b: &crate::sim::StepRecord) -> bool {
    a.status == ControlStatus::Solved && b.status == ControlStatus::Solved
}

fn run_robot() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    const ROBOT_MOVE_WEIGHTS: [f64; 2] = [0.01, 0.01];
    for (file, text) in ROBOT_SCENARIOS {
        let epsac = run(text, file)?;
        let nmpc = run(&with_kind(text, "nmpc")?, file)?;
        // EPSAC with the exact LTV sensitivities, iterated to convergence: a fixed point of
        // it is a stationary point of the NMPC problem (SPEC B.3).
        let ltv = variant(text, "sensitivity = \"lti\"", "sensitivity = \"ltv\"")?;
        let ltv = variant(&ltv, "max_iterations = 10", "max_iterations = 100")?;
        let ltv = variant(&ltv, "tolerance = 1e-8 ", "tolerance = 1e-20 ")?;
        let exact = run(&ltv, file)?;
        let name = format!("nmpc-robot/{}", epsac.built.name);
        let (te, tn, tx) = (
            &epsac.outcome.trajectory,
            &nmpc.outcome.trajectory,
            &exact.outcome.trajectory,
        );
        let (ce, cn) = (
            closed_loop_cost(te, &ROBOT_MOVE_WEIGHTS),
            closed_loop_cost(tn, &ROBOT_MOVE_WEIGHTS),
        );
        result.checks.push(
            Check::relative(&format!("{name}/cost-nmpc-vs-epsac"), ce, cn, ROBOT_COST_TOLERANCE)
                .with_detail(format!(
                    "closed-loop cost Σ(w − y)² + 0.01·ΣΔu² over 10 s: NMPC {cn:.6}, EPSAC (LTI, as shipped) {ce:.6}"
                ))
                .chosen("the study: NMPC and EPSAC give almost identical responses (SPEC B.5); 1 % is the band chosen here"),
        );
        let distance = |a: &Trajectory, b: &Trajectory| {
            a.steps
                .iter()
                .zip(&b.steps)
                .flat_map(|(x, y)| x.outputs.iter().zip(&y.outputs).map(|(p, q)| (p - q).abs()))
                .fold(0.0f64, |m, v| if v.is_nan() { f64::NAN } else { m.max(v) })
        };
        let lti_distance = distance(tn, te);
        result.checks.push(
            Check::at_most(
                &format!("{name}/outputs-nmpc-vs-exact-epsac"),
                ROBOT_TRAJECTORY_TOLERANCE,
                distance(tn, tx),
            )
            .with_detail(format!(
                "largest |φ, r| difference over all samples between NMPC and EPSAC with exact LTV sensitivities iterated to convergence; against the shipped EPSAC (LTI G, approximate fixed point) it is {lti_distance:.3e}{}",
                if lti_distance > ROBOT_TRAJECTORY_TOLERANCE { ", more than 1e-2" } else { "" }
            ))
            .chosen("\"almost identical\" (SPEC B.5) read as 1e-2 rad / m at every sample"),
        );
        let (first_moves, _) = first_move_distance(tn, tx, |_, _| true);
        result.checks.push(
            Check::at_most(&format!("{name}/first-move-nmpc-vs-exact-epsac"), FIRST_MOVE_TOLERANCE, first_moves)
                .with_detail("largest |u_NMPC − u_EPSAC| over all samples, relative to the torque ranges (40 and 20 N m); EPSAC with exact LTV G iterated to convergence")
                .derived("SPEC B.3: a converged fixed point of EPSAC with the exact sensitivity is a stationary point of the NMPC problem"),
        );
        // PANOC (Optimization Engine) on the shipped problem: its ALM takes the soft output
        // bounds as constraint rows. PANOC stops on γ·‖fixed-point residual‖, so it is given
        // a tighter tolerance than the SQP's step tolerance for the same accuracy.
        let panoc_of = |text: &str| {
            variant(
                &with_kind(text, "nmpc")?,
                "[controller.epsac]",
                &format!(
                    "nlp_solver = \"panoc\"\n[controller.nmpc]\ntolerance = {PANOC_TOLERANCE:e}\n[controller.epsac]"
                ),
            )
        };
        let panoc = run(&panoc_of(text)?, file)?;
        let tp = &panoc.outcome.trajectory;
        let (panoc_moves, both) = first_move_distance(tn, tp, both_solved);
        result.checks.push(
            Check::at_most(&format!("{name}/first-move-sqp-vs-panoc"), FIRST_MOVE_TOLERANCE, panoc_moves)
                .with_detail(format!(
                    "largest |u_SQP − u_PANOC| relative to the torque ranges over the samples where both converged ({both} of {}), with the soft output bounds (PANOC inside Optimization Engine's augmented Lagrangian, tolerance {PANOC_TOLERANCE:e}); PANOC median step {:.0} µs against the SQP's {:.0} µs",
                    tn.len(),
                    median_time(tp),
                    median_time(tn)
                ))
                .chosen("two NLP solvers of one problem reach the same first move where both converge (1e-4 of the range)"),
        );
        // The same with move bounds, active in the first samples: the ALM's rate rows.
        let rated = variant(
            text,
            "[bounds.output]",
            &format!(
                "[bounds.input_rate]\nT1 = [{a}, {b}]\nT2 = [{c}, {d}]\n[bounds.output]",
                a = -ROBOT_RATE_BOUNDS[0],
                b = ROBOT_RATE_BOUNDS[0],
                c = -ROBOT_RATE_BOUNDS[1],
                d = ROBOT_RATE_BOUNDS[1]
            ),
        )?;
        let sqp_rated = run(&with_kind(&rated, "nmpc")?, file)?;
        let panoc_rated = run(&panoc_of(&rated)?, file)?;
        let (ts, tr) = (
            &sqp_rated.outcome.trajectory,
            &panoc_rated.outcome.trajectory,
        );
        let (rated_moves, both) = first_move_distance(ts, tr, both_solved);
        let largest_move = ts
            .steps
            .iter()
            .scan(ts.initial_input.clone(), |previous, s| {
                let moved = (s.input[0] - previous[0]).abs() / ROBOT_RATE_BOUNDS[0];
                previous.clone_from(&s.input);
                Some(moved)
            })
            .fold(0.0f64, f64::max);
        result.checks.push(
            Check::at_most(&format!("{name}/first-move-sqp-vs-panoc-rate-bounds"), FIRST_MOVE_TOLERANCE, rated_moves)
                .with_detail(format!(
                    "as first-move-sqp-vs-panoc with |ΔT1| ≤ {} and |ΔT2| ≤ {} N m per sample ({both} of {} samples both converged; the SQP's largest |ΔT1| is {largest_move:.3} of its bound); PANOC median step {:.0} µs against the SQP's {:.0} µs",
                    ROBOT_RATE_BOUNDS[0],
                    ROBOT_RATE_BOUNDS[1],
                    ts.len(),
                    median_time(tr),
                    median_time(ts)
                ))
                .chosen("two NLP solvers of one problem reach the same first move where both converge (1e-4 of the range); the move bounds are a choice that binds in the first samples"),
        );
        result.checks.push(
            Check::at_most(
                &format!("{name}/nmpc-unsolved-steps"),
                0.0,
                unsolved(tn) as f64,
            )
            .with_detail("NMPC steps that did not end `solved`")
            .chosen("every SQP solve must converge on this problem"),
        );
        let summary = Summary::of(tn, &nmpc.built.bounds);
        result.checks.push(
            Check::at_most(
                &format!("{name}/nmpc-bound-violations"),
                0.0,
                summary.total_violations() as f64,
            )
            .with_detail(format!(
                "samples outside the torque bounds or the φ, r ranges; {}",
                summary.describe_violations("")
            ))
            .published("SPEC B.5 constraints"),
        );
        let (me, mn) = (median_time(te), median_time(tn));
        result.notes.push(format!(
            "{name}: per-step time median NMPC {mn:.1} µs, EPSAC (LTI) {me:.1} µs: ratio NMPC/EPSAC {:.1} (the study: {STUDY_TIME_RATIO:.1}, 39.2 min against 2.1 min for the whole experiment in interpreted MATLAB); wall clock of this run, not a benchmark",
            mn / me
        ));
        // The NMPC run is the EPSAC file with its controller kind changed: its name and
        // description are the EPSAC scenario's, so the figure says what was run.
        let mut figure = nmpc
            .built
            .figure(&format!("{}_nmpc", epsac.built.name), &nmpc.outcome);
        figure.title = format!("{}_nmpc", epsac.built.name);
        figure.subtitle = format!(
            "standard NMPC (SQP, adjoint gradients) on the problem of {} (controller {})",
            epsac.built.name,
            nmpc.built.controller.name()
        );
        result.figures.push(figure);
    }
    Ok(result)
}

/// Which local minimum a CSTR run took: the final dilution rate against the operating
/// point's 14.19 1/h (the static gain of c_B to V̇/V_R changes sign near there, SPEC B.6).
fn branch(t: &Trajectory) -> (&'static str, f64) {
    let dilution = t.steps.last().map_or(f64::NAN, |s| s.input[0]);
    let name = if dilution > 14.19 {
        "raises the feed"
    } else {
        "drops V̇/V_R towards its lower bound"
    };
    (name, dilution)
}

fn run_setpoint() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let zero = [0.0, 0.0];
    let mut costs = Vec::new();
    for (file, text, label) in [
        ("nmpc_setpoint_n20.toml", SETPOINT_N20, "n2-20-nu-20"),
        ("nmpc_setpoint_n200.toml", SETPOINT_N200, "n2-200-nu-3"),
    ] {
        let nmpc = run(text, file)?;
        let epsac = run(
            &variant(text, "\nkind = \"nmpc\"", "\nkind = \"epsac\"")?,
            file,
        )?;
        let (tn, te) = (&nmpc.outcome.trajectory, &epsac.outcome.trajectory);
        let (cn, ce) = (closed_loop_cost(tn, &zero), closed_loop_cost(te, &zero));
        let (bn, dn) = branch(tn);
        let (be, de) = branch(te);
        let name = format!("nmpc-cstr-setpoint/{label}");
        // With λ = 0 two inputs track one output: once c_B sits on its setpoint the optima
        // form a manifold, and the SQP may reach its iteration cap walking along it. Such a
        // step is acceptable only at a negligible predicted cost.
        let objective_at_cap = tn
            .steps
            .iter()
            .filter(|s| s.status != ControlStatus::Solved)
            .map(|s| {
                s.diagnostics
                    .iter()
                    .find(|(n, _)| *n == "objective")
                    .map_or(f64::NAN, |d| d.1)
            })
            .fold(0.0f64, |m, v| if v.is_nan() { f64::NAN } else { m.max(v) });
        let start = tn.steps.first().map_or(f64::NAN, |s| {
            s.diagnostics
                .iter()
                .find(|(n, _)| *n == "objective")
                .map_or(f64::NAN, |d| d.1)
        });
        result.checks.push(
            Check::at_most(&format!("{name}/nmpc-unsolved-only-at-the-optimum"), 1e-8, objective_at_cap)
                .with_detail(format!(
                    "largest predicted cost of the {} of {} NMPC steps that did not end `solved` (cap 50 SQP iterations; 0 when all did), against {start:.3e} at the first step; median step {:.0} µs",
                    unsolved(tn),
                    tn.len(),
                    median_time(tn)
                ))
                .chosen("a step may end at the iteration cap only on the (flat) optimum: predicted cost ≤ 1e-8"),
        );
        if label == "n2-20-nu-20" {
            // The second NLP solver on the same problem and gradient.
            let panoc = run(
                &variant(
                    text,
                    "[controller.nmpc]\n",
                    "[controller.nmpc]\nnlp_solver = \"panoc\"\n",
                )?,
                file,
            )?;
            let tp = &panoc.outcome.trajectory;
            let cp = closed_loop_cost(tp, &zero);
            result.checks.push(
                Check::relative(&format!("{name}/cost-sqp-vs-panoc"), cn, cp, SAME_COST)
                    .with_detail(format!(
                        "closed-loop cost: NMPC with PANOC (Optimization Engine) {cp:.9}, with the SQP {cn:.9}; PANOC median step {:.0} µs against the SQP's {:.0} µs ({:.1}×)",
                        median_time(tp),
                        median_time(tn),
                        median_time(tp) / median_time(tn)
                    ))
                    .chosen("two NLP solvers of one problem reach one cost (0.1 %)"),
            );
            // With λ = 0 two inputs track one output: the optimal inputs are not unique (a
            // manifold), the tracked c_B is. Compare c_B; the inputs are compared on the robot.
            let c_b = tn.info.output_index("c_B").unwrap_or(1);
            let outputs = tn
                .steps
                .iter()
                .zip(&tp.steps)
                .map(|(a, b)| (a.outputs[c_b] - b.outputs[c_b]).abs())
                .fold(0.0f64, |m, v| if v.is_nan() { f64::NAN } else { m.max(v) });
            let inputs = tn
                .steps
                .iter()
                .zip(&tp.steps)
                .map(|(a, b)| (a.input[0] - b.input[0]).abs() / 32.0)
                .fold(0.0f64, f64::max);
            result.checks.push(
                Check::at_most(&format!("{name}/c_B-sqp-vs-panoc"), FIRST_MOVE_TOLERANCE, outputs)
                    .with_detail(format!(
                        "largest |c_B(SQP) − c_B(PANOC)| over all samples, mol/l; the inputs differ by up to {inputs:.2} of the V̇/V_R range: with λ = 0 and two inputs for one output the optimal inputs form a manifold"
                    ))
                    .chosen("the two solvers track c_B alike (1e-4 mol/l); the inputs, not unique here, are compared on the robot"),
            );
            result.checks.push(
                Check::relative(&format!("{name}/cost-nmpc-vs-epsac"), ce, cn, SAME_COST)
                    .with_detail(format!(
                        "closed-loop cost Σ(0.8 − c_B)² over 30 samples: NMPC (SQP) {cn:.9}, EPSAC (LTV, iterated) {ce:.9}; both {bn}"
                    ))
                    .chosen("one problem solved by two methods reaches one cost (0.1 %)"),
            );
        } else {
            // The long horizon has two local minima; NMPC's line search keeps the branch of
            // the lower cost, EPSAC's full steps from the held input take the other.
            result.checks.push(
                Check::at_most(&format!("{name}/nmpc-takes-the-lower-cost-branch"), ce, cn)
                    .with_detail(format!(
                        "closed-loop cost NMPC {cn:.6} ({bn}, V̇/V_R = {dn:.2} 1/h at the end) against EPSAC {ce:.6} ({be}, V̇/V_R = {de:.2} 1/h): EPSAC from the held input takes the branch of the higher cost ({:.0}× NMPC's); no local minimum is reported as the optimum",
                        ce / cn
                    ))
                    .chosen("the default setup must take the branch with the lower cost"),
            );
        }
        costs.push(cn);
        result.notes.push(format!(
            "{name}: NMPC median step {:.0} µs, EPSAC {:.0} µs (wall clock of this run)",
            median_time(tn),
            median_time(te)
        ));
        result.figures.push(
            nmpc.built
                .figure(&format!("cstr_setpoint_{label}_nmpc"), &nmpc.outcome)
                .with_panels(&["y.c_B", "u.dilution", "u.Q_K"]),
        );
    }
    result.checks.push(
        Check::relative(
            "nmpc-cstr-setpoint/same-cost-both-horizons",
            costs[0],
            costs[1],
            SAME_COST,
        )
        .with_detail(format!(
            "NMPC closed-loop cost with N2 = 200, Nu = 3 ({:.9}) against N2 = 20, Nu = 20 ({:.9})",
            costs[1], costs[0]
        ))
        .chosen(
            "the two horizons reach the setpoint along the same branch at the same cost (0.1 %)",
        ),
    );
    result.notes.push("nmpc-cstr-setpoint: PANOC is cross-checked on N2 = 20, Nu = 20; with N2 = 200, Nu = 3 it needs hundreds of milliseconds per step and is left out of the report (see docs/nmpc.md).".into());
    Ok(result)
}

fn run_fig2() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let fig2 = run(FIG2, "nmpc_fig2.toml")?;
    let name = fig2.built.name.clone();
    let t = &fig2.outcome.trajectory;
    let mut segments = segment_checks(&fig2.built, &fig2.outcome, &name);
    // The end of the run is a choice (3600 s, SPEC B.6): the last segment, 600 s after the
    // ϑ0 step, is checked as a steady state on the run extended to 7200 s.
    let last = segments.pop();
    result.checks.extend(segments);
    let long = run(
        &variant(FIG2, "duration = 3600.0 ", "duration = 7200.0 ")?,
        "nmpc_fig2.toml",
    )?;
    let tl = &long.outcome.trajectory;
    let c_b = tl.info.output_index("c_B").unwrap_or(1);
    let end = tl
        .steps
        .last()
        .map_or(f64::NAN, |s| (s.outputs[c_b] - s.reference[c_b]).abs());
    let back = tl
        .steps
        .iter()
        .rposition(|s| s.time >= 3000.0 && (s.outputs[c_b] - s.reference[c_b]).abs() > 0.02)
        .and_then(|i| tl.steps.get(i + 1))
        .map_or(f64::NAN, |s| s.time);
    let at_3600 = last.as_ref().map_or(f64::NAN, |c| c.measured);
    result.checks.push(
        Check::at_most(&format!("{name}/c_B-steady-offset-after-theta0-115"), 0.02, end)
            .with_detail(format!(
                "|c_B − 1.09| at 7200 s on the run extended beyond the chosen 3600 s; at 3600 s it is {at_3600:.4} (the 600 s after the ϑ0 step are too short for N2 = 200: c_B overshoots and is back within 0.02 mol/l from {back:.0} s on)"
            ))
            .published("SPEC B.6: steady-state offset of c_B at most 0.02 mol/l; the 3600 s end of the scenario is a choice, so the last segment is judged at steady state"),
    );
    let summary = Summary::of(t, &fig2.built.bounds);
    let inputs: usize = summary
        .violations
        .iter()
        .filter(|v| v.bound.starts_with("u."))
        .map(|v| v.count)
        .sum();
    result.checks.push(
        Check::at_most(
            &format!("{name}/input-bound-violations"),
            0.0,
            inputs as f64,
        )
        .with_detail(format!(
            "samples with V̇/V_R outside [3, 35] 1/h or Q̇_K outside [−9000, 0] kJ/h; {}",
            summary.describe_violations("u.")
        ))
        .published("SPEC B.6 input constraints"),
    );
    result.notes.push(format!(
        "{name}: {} of {} NMPC steps ended `solved` (the others reached the cap of 50 SQP iterations and applied their last iterate); median step {:.0} µs; the estimator is the model in parallel (the EKF run is experiment ekf-cstr)",
        t.len() - unsolved(t),
        t.len(),
        median_time(t)
    ));
    result
        .figures
        .push(fig2.built.figure(&name, &fig2.outcome).with_panels(&[
            "y.c_B",
            "y.theta",
            "u.dilution",
            "u.Q_K",
        ]));
    Ok(result)
}
