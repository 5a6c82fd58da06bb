//! The robot setpoint (SPEC B.5): NMPC and EPSAC on one problem, NMPC against EPSAC with the
//! exact LTV sensitivities iterated to convergence, and the SQP against PANOC with and without
//! move bounds.

use super::common::{FIRST_MOVE_TOLERANCE, closed_loop_cost, unsolved};
use crate::analysis::reduce::{max_of, max_of_complete};
use crate::catalogue::scenario_runs::{median_time, run, variant};
use crate::catalogue::{Check, Experiment, ExperimentResult};
use crate::control::ControlStatus;
use crate::sim::{Summary, Trajectory};
use crate::strata_error::StrataError;

/// The robot: NMPC and EPSAC on one problem.
pub(in crate::catalogue) const ROBOT: Experiment = Experiment {
    id: "nmpc-robot",
    title: "Standard NMPC (single shooting, SQP, adjoint gradients) against EPSAC on the 1R-1P robot",
    run: run_robot,
};

const ROBOT_SCENARIOS: [(&str, &str); 2] = [
    (
        "epsac_setpoint.toml",
        include_str!("../../../../../scenarios/robot/epsac_setpoint.toml"),
    ),
    (
        "epsac_setpoint_r027.toml",
        include_str!("../../../../../scenarios/robot/epsac_setpoint_r027.toml"),
    ),
];

/// The study reports the whole robot experiment as 39.2 min (NMPC) against 2.1 min (EPSAC).
const STUDY_TIME_RATIO: f64 = 39.2 / 2.1;
/// Closed-loop costs of NMPC and EPSAC on the robot within 1 % of each other (the study:
/// "almost identical responses"; the band is chosen).
const ROBOT_COST_TOLERANCE: f64 = 0.01;
/// Outputs of the two within 1e-2 at every sample (chosen for "almost identical").
const ROBOT_TRAJECTORY_TOLERANCE: f64 = 1e-2;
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
/// `both` keeps, and the number of pairs kept. NaN when a pair is NaN, when the two runs differ
/// in length or are empty, or when fewer than `needed` pairs are kept: a comparison over an
/// empty or partial set is not measured.
fn first_move_distance(
    a: &Trajectory,
    b: &Trajectory,
    needed: usize,
    both: impl Fn(&crate::sim::StepRecord, &crate::sim::StepRecord) -> bool,
) -> (f64, usize) {
    let kept: Vec<_> = a
        .steps
        .iter()
        .zip(&b.steps)
        .filter(|(x, y)| both(x, y))
        .collect();
    let largest = max_of(kept.iter().flat_map(|(x, y)| {
        (0..2).map(move |l| (x.input[l] - y.input[l]).abs() / TORQUE_RANGES[l])
    }));
    let complete = a.len() == b.len() && !kept.is_empty() && kept.len() >= needed;
    (if complete { largest } else { f64::NAN }, kept.len())
}

/// The largest output difference of two runs at every sample: NaN when they differ in length,
/// are empty or a difference is NaN.
fn output_distance(a: &Trajectory, b: &Trajectory) -> f64 {
    let (largest, _) = max_of_complete(
        a.steps
            .iter()
            .zip(&b.steps)
            .flat_map(|(x, y)| x.outputs.iter().zip(&y.outputs).map(|(p, q)| (p - q).abs())),
        a.len().max(b.len()) * a.info.output_dim(),
    );
    largest
}

/// The share of the samples at which both solvers must converge for their first moves to be
/// compared: PANOC does not converge at one of the 100 samples of three of the four robot
/// runs (measured when this was written), the fourth converges at all; fewer is a partial
/// comparison.
const BOTH_CONVERGED_SHARE: f64 = 0.99;

/// The check that two NLP solvers of one robot problem reach the same first move where both
/// converge: the largest |u_SQP − u_PANOC| relative to the torque ranges over the samples
/// where both ended `solved`, at most `FIRST_MOVE_TOLERANCE`. At least
/// `BOTH_CONVERGED_SHARE` of the samples must be such pairs: runs of different length,
/// empty runs or fewer converged pairs leave the comparison partial, and a partial comparison
/// is not measured (NaN, failing).
pub fn first_move_check(name: &str, sqp: &Trajectory, panoc: &Trajectory) -> Check {
    let samples = sqp.len().max(panoc.len());
    let needed = (BOTH_CONVERGED_SHARE * samples as f64).ceil() as usize;
    let (moves, both) = first_move_distance(sqp, panoc, needed, both_solved);
    Check::at_most(name, FIRST_MOVE_TOLERANCE, moves)
        .with_detail(format!(
            "largest |u_SQP − u_PANOC| relative to the torque ranges (40 and 20 N m) over the samples where both converged ({both} of {}, at least {needed} needed{})",
            sqp.len(),
            if moves.is_nan() { ": not measured" } else { "" }
        ))
        .chosen("two NLP solvers of one problem reach the same first move where both converge (1e-4 of the range), compared on at least 99 % of the samples")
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
        let distance = output_distance;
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
        let (first_moves, _) = first_move_distance(tn, tx, tn.len(), |_, _| true);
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
        let mut check = first_move_check(&format!("{name}/first-move-sqp-vs-panoc"), tn, tp);
        check.detail = format!(
            "{}, with the soft output bounds (PANOC inside Optimization Engine's augmented Lagrangian, tolerance {PANOC_TOLERANCE:e}); PANOC median step {:.0} µs against the SQP's {:.0} µs",
            check.detail,
            median_time(tp),
            median_time(tn)
        );
        result.checks.push(check);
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
        let largest_move = ts
            .steps
            .iter()
            .scan(ts.initial_input.clone(), |previous, s| {
                let moved = (s.input[0] - previous[0]).abs() / ROBOT_RATE_BOUNDS[0];
                previous.clone_from(&s.input);
                Some(moved)
            })
            .fold(0.0f64, |m, v| if v.is_nan() { f64::NAN } else { m.max(v) });
        let mut check = first_move_check(
            &format!("{name}/first-move-sqp-vs-panoc-rate-bounds"),
            ts,
            tr,
        );
        check.detail = format!(
            "as first-move-sqp-vs-panoc with |ΔT1| ≤ {} and |ΔT2| ≤ {} N m per sample: {} (the SQP's largest |ΔT1| is {largest_move:.3} of its bound); PANOC median step {:.0} µs against the SQP's {:.0} µs",
            ROBOT_RATE_BOUNDS[0],
            ROBOT_RATE_BOUNDS[1],
            check.detail,
            median_time(tr),
            median_time(ts)
        );
        result
            .checks
            .push(check.chosen("two NLP solvers of one problem reach the same first move where both converge (1e-4 of the range); the move bounds are a choice that binds in the first samples; compared on at least 99 % of the samples"));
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
