//! The CSTR with an extended Kalman filter between plant and controller (SPEC B.6): EPSAC and
//! Chen et al.'s NMPC on the Fig. 2 scenario, the EKF's estimate of c_B, the convergence of
//! its random-walk estimate of the feed concentration c_A0 after an unmeasured step, and the
//! bias of the estimate when only the temperatures are measured.

use super::epsac_study::segment_checks;
use super::scenario_runs::{
    Run, diagnostic, median_time, nmpc_every_step_solved, planned_samples, run, variant,
};
use super::{Check, Experiment, ExperimentResult};
use crate::analysis::reduce::{max_of, max_of_complete};
use crate::sim::EventAction;
use crate::strata_error::StrataError;

/// The experiment.
pub(super) const CSTR_EKF: Experiment = Experiment {
    id: "ekf-cstr",
    title: "EPSAC and NMPC on an extended Kalman filter's estimate: the CSTR Fig. 2 scenario and an unmeasured feed step",
    run: run_ekf,
};

const EPSAC_FIG2: &str = include_str!("../../../../scenarios/cstr/epsac_ekf_fig2.toml");
const NMPC_FIG2: &str = include_str!("../../../../scenarios/cstr/nmpc_ekf_fig2.toml");
const FEED_STEP: &str = include_str!("../../../../scenarios/cstr/epsac_ekf_feed_step.toml");
const EPSAC_SWEEP: &str = include_str!("../../../../scenarios/cstr/epsac_ekf_sweep.toml");
const NMPC_SWEEP: &str = include_str!("../../../../scenarios/cstr/nmpc_ekf_sweep.toml");

/// The same campaign with Chen et al.'s NMPC (N2 = 200): about two minutes on two cores.
pub(super) const CSTR_CAMPAIGN_NMPC: Experiment = Experiment {
    id: "ekf-cstr-campaign-nmpc",
    title: "Chen et al.'s NMPC (N2 = 200, Nu = 3, blocks of 2) on the 64 extreme plants of Table 1, with state feedback and with the EKF",
    run: run_campaign_nmpc,
};

/// The campaign over the 64 extreme plants.
pub(super) const CSTR_CAMPAIGN: Experiment = Experiment {
    id: "ekf-cstr-campaign",
    title: "EPSAC on the 64 extreme plants of Table 1, with state feedback and with the EKF",
    run: run_campaign,
};

/// Fractions of the 64 plants meeting the 0.02 mol/l requirement before every event, as
/// measured when these checks were written (2026-12-15): regression floors, not published
/// numbers (the study shows one plant switch, not the campaign).
const EPSAC_EKF_FLOOR: f64 = 59.0 / 64.0;
/// State feedback has no disturbance model: the mismatch leaves offsets.
const EPSAC_STATE_FEEDBACK_FLOOR: f64 = 33.0 / 64.0;
/// EPSAC's own disturbance model (the study's setting).
const EPSAC_OUTPUT_DISTURBANCE_FLOOR: f64 = 61.0 / 64.0;
/// NMPC's floors, raised on 2026-12-24 to the fractions measured with the hybrid Hessian and
/// the proximal term (32 and 24 of 64 before, with Gauss–Newton alone).
const NMPC_EKF_FLOOR: f64 = 33.0 / 64.0;
const NMPC_STATE_FEEDBACK_FLOOR: f64 = 28.0 / 64.0;

/// The unsolved steps a campaign may have: none, except EPSAC's with the EKF, whose full-step
/// iteration (SPEC B.3: no line search) oscillates to its 10-iteration cap in 3 of the 11520
/// steps (one step of each of three plants, measured 2026-12-24): pinned, so that more or fewer
/// is a change to look at.
const EPSAC_EKF_UNSOLVED: usize = 3;

/// The EKF's c_B estimate within 0.01 mol/l of the plant's over the last 100 s before each
/// event (half the control tolerance; chosen).
const ESTIMATE_TOLERANCE: f64 = 0.01;
const ESTIMATE_WINDOW: f64 = 100.0;
/// The mean c_A0 estimate over the last 600 s of the feed-step run within 0.05 mol/l (1 %) of
/// the plant's value (chosen).
const FEED_TOLERANCE: f64 = 0.05;
const FEED_WINDOW: f64 = 600.0;

/// Ends of the segments between events, and the end of the run.
fn segment_ends(run: &Run) -> Vec<f64> {
    let mut ends: Vec<f64> = run
        .built
        .simulation
        .events()
        .iter()
        .map(|e| e.time)
        .filter(|&t| t > 0.0)
        .collect();
    let t = &run.outcome.trajectory;
    ends.push(t.len() as f64 * t.sample_time);
    ends.sort_by(f64::total_cmp);
    ends.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    ends
}

/// Largest |ĉ_B − c_B| over the last `ESTIMATE_WINDOW` seconds before each segment end, with
/// the number of samples seen and needed: NaN unless every planned sample of the window was
/// recorded and carries an estimate.
fn estimate_errors(run: &Run) -> Vec<(f64, f64, usize, usize)> {
    let t = &run.outcome.trajectory;
    let c_b = t.info.state_index("c_B").unwrap_or(1);
    segment_ends(run)
        .into_iter()
        .map(|end| {
            let from = end - ESTIMATE_WINDOW;
            let needed = planned_samples(&run.built, from, end);
            let (worst, seen) = max_of_complete(
                t.steps
                    .iter()
                    .filter(|s| s.time < end - 1e-9 && s.time >= from - 1e-9)
                    .map(|s| (diagnostic(s, "estimate_c_B") - s.state[c_b]).abs()),
                needed,
            );
            (end, worst, seen, needed)
        })
        .collect()
}

fn fig2_checks(result: &mut ExperimentResult, run: &Run, label: &str) {
    let name = run.built.name.clone();
    result
        .checks
        .extend(segment_checks(&run.built, &run.outcome, &name));
    for (end, worst, seen, needed) in estimate_errors(run) {
        result.checks.push(
            Check::at_most(
                &format!("{name}/c_B-estimate-error-before-{end:.0}s"),
                ESTIMATE_TOLERANCE,
                worst,
            )
            .with_detail(format!(
                "largest |ĉ_B − c_B| of the EKF ({label}) over the {ESTIMATE_WINDOW:.0} s before {end:.0} s ({seen} of the {needed} samples of the window{})",
                if seen == needed && needed > 0 { "" } else { ": not measured" }
            ))
            .chosen("the estimate must be well inside the 0.02 mol/l control tolerance: half of it"),
        );
    }
    let t = &run.outcome.trajectory;
    let resets = t
        .steps
        .iter()
        .filter(|s| diagnostic(s, "estimate_status") >= 4.0)
        .count();
    result.notes.push(format!(
        "{name}: {label}; median step {:.0} µs including the EKF update; {resets} steps with a skipped update or a reset; final ĉ_A0 = {:.3} mol/l, k̂10 = {:.4e} 1/h (the plant's c_A0 is 5.10 and its k10 {:.4e}: the random walks absorb the whole mismatch, so they are lumped disturbances, not the plant's parameters)",
        median_time(t),
        t.steps.last().map_or(f64::NAN, |s| diagnostic(s, "estimate_c_a0")),
        t.steps.last().map_or(f64::NAN, |s| diagnostic(s, "estimate_k10")),
        run.built
            .simulation
            .plant()
            .parameters()
            .iter()
            .find(|p| p.name == "k10")
            .map_or(f64::NAN, |p| p.nominal - p.uncertainty.unwrap_or(0.0)),
    ));
    result
        .figures
        .push(run.built.figure(&name, &run.outcome).with_panels(&[
            "y.c_B",
            "y.theta",
            "u.dilution",
            "u.Q_K",
        ]));
}

fn run_ekf() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let epsac = run(EPSAC_FIG2, "epsac_ekf_fig2.toml")?;
    fig2_checks(&mut result, &epsac, "EPSAC LTV, N2 = 3, Nu = 1");
    let nmpc = run(NMPC_FIG2, "nmpc_ekf_fig2.toml")?;
    fig2_checks(
        &mut result,
        &nmpc,
        "NMPC, N2 = 200, Nu = 3, blocks of 2 (Chen et al.)",
    );
    result.checks.push(nmpc_every_step_solved(
        &nmpc.built.name,
        &nmpc.outcome.trajectory,
    ));

    // c_A0 after an unmeasured feed step on a nominal plant.
    let feed = run(FEED_STEP, "epsac_ekf_feed_step.toml")?;
    let t = &feed.outcome.trajectory;
    let plant_value = feed
        .built
        .simulation
        .events()
        .iter()
        .find_map(|e| match &e.action {
            EventAction::SetPlantParameter { name, value, .. } if name == "c_a0" => Some(*value),
            _ => None,
        })
        .unwrap_or(f64::NAN);
    // The window of the planned run: a run that stopped early is not measured.
    let end = feed.built.simulation.steps() as f64 * t.sample_time;
    let needed = planned_samples(&feed.built, end - FEED_WINDOW, end);
    let window: Vec<f64> = t
        .steps
        .iter()
        .filter(|s| s.time >= end - FEED_WINDOW - 1e-9)
        .map(|s| diagnostic(s, "estimate_c_a0"))
        .collect();
    let mean = if window.len() == needed && needed > 0 {
        window.iter().sum::<f64>() / window.len() as f64
    } else {
        f64::NAN
    };
    result.checks.push(
        Check::absolute(
            &format!("{}/c_A0-estimate-after-step", feed.built.name),
            plant_value,
            mean,
            FEED_TOLERANCE,
        )
        .with_detail(format!(
            "mean of the EKF's ĉ_A0 over the last {FEED_WINDOW:.0} s, after the plant's c_A0 stepped 5.10 → {plant_value} mol/l unannounced at 1200 s (nominal plant and model)"
        ))
        .chosen("the random walk must converge to the plant's feed concentration (1 %)"),
    );
    result
        .checks
        .extend(segment_checks(&feed.built, &feed.outcome, &feed.built.name));
    result.figures.push(
        feed.built
            .figure(&feed.built.name, &feed.outcome)
            .with_panels(&["y.c_B", "u.dilution", "u.Q_K"])
            .with_diagnostic_panel("estimate_c_a0"),
    );

    // Chen et al.'s measurements alone: ϑ and ϑ_K, c_A0 augmented.
    let temperatures = variant(
        EPSAC_FIG2,
        "measured = [\"c_B\", \"theta\", \"theta_K\"]",
        "measured = [\"theta\", \"theta_K\"]",
    )?;
    let temperatures = variant(
        &temperatures,
        "measurement_noise = { c_B = 4e-6, theta = 0.0025, theta_K = 0.0025 }",
        "measurement_noise = { theta = 0.0025, theta_K = 0.0025 }",
    )?;
    let temperatures = run(&temperatures, "epsac_ekf_fig2.toml")?;
    let errors = estimate_errors(&temperatures);
    let worst = max_of(errors.iter().map(|e| e.1));
    let offsets: Vec<f64> = segment_checks(
        &temperatures.built,
        &temperatures.outcome,
        &temperatures.built.name,
    )
    .iter()
    .map(|c| c.measured)
    .collect();
    result.notes.push(format!(
        "ekf-cstr, ϑ and ϑ_K measured alone (Chen et al.'s measurements), same EKF otherwise (c_A0 and k10 augmented): the c_B estimate is off by up to {worst:.3} mol/l under the parameter mismatch and the c_B offsets before the events are {} mol/l, so the 0.02 mol/l requirement is not met with this EKF; the checked scenarios measure c_B as well (the option SPEC B.6 allows)",
        offsets
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(result)
}

fn campaign(
    result: &mut ExperimentResult,
    experiment: &str,
    text: &str,
    label: &str,
    floor: f64,
    allowed_unsolved: usize,
) -> Result<(), StrataError> {
    let sweep = crate::sweep::Sweep::from_toml_str(text, "cstr campaign")?;
    let indices: Vec<usize> = (0..sweep.len()).collect();
    let runs = crate::sweep::run_sweep(&sweep, &indices, 0, &|_| {})?;
    // A run counts when it passed on at least one judged offset; the fraction is of every
    // plant of the campaign, not measured when a run is missing.
    let passed = runs
        .iter()
        .filter(|r| r.passed && r.offsets.iter().any(|o| o.tolerance.is_finite()))
        .count();
    let fraction = if runs.len() == sweep.len() && !runs.is_empty() {
        passed as f64 / runs.len() as f64
    } else {
        f64::NAN
    };
    let failing: Vec<String> = runs
        .iter()
        .filter(|r| !r.passed)
        .map(|r| {
            format!(
                "[{}] worst {:.3}",
                crate::sweep::describe_values(&r.values),
                r.worst_offset("c_B")
            )
        })
        .collect();
    let worst = max_of(runs.iter().map(|r| r.worst_offset("c_B")));
    // Every step of every run converges: a step at the iteration cap (or any other unsolved
    // status) in a campaign is counted, not averaged away.
    let unsolved: Vec<(String, usize)> = runs
        .iter()
        .map(|r| {
            let n: usize = r
                .statuses
                .iter()
                .filter(|(status, _)| !matches!(*status, "solved" | "open"))
                .map(|(_, n)| n)
                .sum();
            (crate::sweep::describe_values(&r.values), n)
        })
        .filter(|(_, n)| *n > 0)
        .collect();
    let steps: usize = runs.iter().map(|r| r.trajectory.len()).sum();
    let total: usize = unsolved.iter().map(|(_, n)| n).sum();
    result.checks.push(
        Check::at_most(
            &format!("{experiment}/{label}-unsolved-steps"),
            allowed_unsolved as f64,
            if runs.len() == sweep.len() && steps > 0 {
                total as f64
            } else {
                f64::NAN
            },
        )
        .with_detail(format!(
            "steps that did not end solved or open over the {} runs ({steps} steps){}",
            runs.len(),
            if unsolved.is_empty() {
                String::new()
            } else {
                format!(
                    ": {}",
                    unsolved
                        .iter()
                        .map(|(v, n)| format!("[{v}] {n}"))
                        .collect::<Vec<_>>()
                        .join("; ")
                )
            }
        ))
        .chosen(if allowed_unsolved == 0 {
            "every step of every plant of a campaign converges (no iteration cap)"
        } else {
            "the measured count (EPSAC's full-step iteration with the EKF oscillates to its cap in one step of three plants): more is a regression"
        }),
    );
    result.checks.push(
        Check::at_least(
            &format!("{experiment}/{label}-fraction-within-tolerance"),
            floor,
            fraction,
        )
        .with_detail(format!(
            "{passed} of {} plants with c_B within 0.02 mol/l of the reference at the last sample before every event and at the end ({} of the {} runs made); largest offset {worst:.4} mol/l{}",
            sweep.len(),
            runs.len(),
            sweep.len(),
            if failing.is_empty() {
                String::new()
            } else {
                format!("; failing: {}", failing.join("; "))
            }
        ))
        .chosen("regression floor: the fraction measured when the check was written (the study shows one plant switch, not a campaign)"),
    );
    Ok(())
}

/// `text` with its `[estimator]` section replaced by `kind = "KIND"` (the `[noise]` kept: it
/// only perturbs the measurements, which state feedback does not read).
fn with_estimator(text: &str, kind: &str) -> Result<String, StrataError> {
    let (Some(start), Some(end)) = (text.find("[estimator]"), text.find("[bounds.input]")) else {
        return Err(variant(text, "[estimator]", "").unwrap_err());
    };
    Ok(format!(
        "{}[estimator]\nkind = \"{kind}\"\n\n{}",
        &text[..start],
        &text[end..]
    ))
}

fn run_campaign() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let id = CSTR_CAMPAIGN.id;
    campaign(
        &mut result,
        id,
        EPSAC_SWEEP,
        "epsac-ekf",
        EPSAC_EKF_FLOOR,
        EPSAC_EKF_UNSOLVED,
    )?;
    for (kind, label, floor) in [
        (
            "state_feedback",
            "epsac-state-feedback",
            EPSAC_STATE_FEEDBACK_FLOOR,
        ),
        (
            "output_disturbance",
            "epsac-output-disturbance",
            EPSAC_OUTPUT_DISTURBANCE_FLOOR,
        ),
    ] {
        campaign(
            &mut result,
            id,
            &with_estimator(EPSAC_SWEEP, kind)?,
            label,
            floor,
            0,
        )?;
    }
    Ok(result)
}

fn run_campaign_nmpc() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let id = CSTR_CAMPAIGN_NMPC.id;
    campaign(&mut result, id, NMPC_SWEEP, "nmpc-ekf", NMPC_EKF_FLOOR, 0)?;
    campaign(
        &mut result,
        id,
        &with_estimator(NMPC_SWEEP, "state_feedback")?,
        "nmpc-state-feedback",
        NMPC_STATE_FEEDBACK_FLOOR,
        0,
    )?;
    result.notes.push("ekf-cstr-campaign-nmpc: most NMPC failures are in the last segment, where the 600 s after the ϑ0 step to 115 °C are short for N2 = 200 (see nmpc-cstr-fig2, which judges that segment on a run extended to 7200 s), and before 400 s, while the estimate and the long horizon settle.".into());
    Ok(result)
}
