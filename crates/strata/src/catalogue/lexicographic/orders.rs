//! Figs 6, 8, 11, 12, 13: priority orders [A] and [B] at p = 20.

use super::common::{
    LATE_WINDOW, STEADY_TOLERANCE, WINDOW, always_inside, f3, first_inputs, first_moves, mean,
    run_scenario,
};
use crate::analysis::reduce::{max_of, min_of};
use crate::catalogue::{Check, ExperimentResult};
use crate::strata_error::StrataError;

const FIG06: &str = include_str!("../../../../../scenarios/two_tank/fig06.toml");
const FIG08: &str = include_str!("../../../../../scenarios/two_tank/fig08.toml");
const FIG11: &str = include_str!("../../../../../scenarios/two_tank/fig11.toml");
const FIG12: &str = include_str!("../../../../../scenarios/two_tank/fig12.toml");
const FIG13: &str = include_str!("../../../../../scenarios/two_tank/fig13.toml");

/// Published steady state when g3 is met (Figs 6, 8, 13).
const Y1_WITH_G3: f64 = 51.99;
/// The setpoint of g3.
const Y2_SETPOINT: f64 = 30.0;
/// Samples in which order [A] must keep u at its lower limit and order [B] raise it at the
/// full rate: the first 10 s (y1 needs about 14 s to fall into g1 with u at 20 %).
const OPENING_SAMPLES: usize = 10;
/// "At its lower limit": within 0.25 % of 20 % (the GA's best Δu is within a few hundredths).
const AT_LIMIT_TOLERANCE: f64 = 0.25;
/// "As fast as allowed": every move at least 90 % of the 5 %/s rate bound.
const FULL_RATE_FRACTION: f64 = 0.9;

/// Steady-state and goal checks shared by Figs 6 and 8.
pub(super) fn steady_checks(
    result: &mut ExperimentResult,
    fig: &str,
    trajectory: &crate::sim::Trajectory,
) {
    let y1 = mean(trajectory, "y1", WINDOW);
    let y2 = mean(trajectory, "y2", WINDOW);
    let window = format!("mean over {}-{} s", WINDOW.0, WINDOW.1);
    result.checks.push(
        Check::absolute(
            &format!("{fig}/y2-steady-state"),
            Y2_SETPOINT,
            y2,
            STEADY_TOLERANCE,
        )
        .with_detail(format!("{window}; g3: y2 = 30 %"))
        .published("SPEC A.7, Figs 6, 8, 13: y2 = 30 % (g3 met); ±0.1 % of full scale chosen for a GA steady state"),
    );
    result.checks.push(
        Check::absolute(
            &format!("{fig}/y1-steady-state"),
            Y1_WITH_G3,
            y1,
            STEADY_TOLERANCE,
        )
        .with_detail(format!("{window}; published 51.99 %"))
        .published("SPEC A.7, Fig. 13: y1 = 51.99 % when g3 is met; ±0.1 % of full scale chosen"),
    );
    let g1 = always_inside(trajectory, "y1", 40.0, 60.0, WINDOW);
    let g2 = always_inside(trajectory, "y2", 20.0, 40.0, WINDOW);
    let g3 = (y2 - Y2_SETPOINT).abs() <= STEADY_TOLERANCE;
    result.checks.push(
        Check::holds(&format!("{fig}/all-goals-met-at-steady-state"), g1 && g2 && g3).with_detail(
            format!(
                "{}-{} s: g1 (y1 in [40, 60]) at every sample: {g1}; g2 (y2 in [20, 40]) at every sample: {g2}; g3 mean within {STEADY_TOLERANCE}: {g3}",
                WINDOW.0, WINDOW.1
            ),
        )
        .published("SPEC A.7, Figs 6, 8: every goal g1, g2, g3 met at the steady state; window and 0.1 % tolerance chosen"),
    );
}

/// Order [A]: u stays at its lower limit during the opening samples.
pub(super) fn lower_limit_check(
    result: &mut ExperimentResult,
    fig: &str,
    trajectory: &crate::sim::Trajectory,
) {
    let inputs = first_inputs(trajectory, OPENING_SAMPLES);
    let above = max_of(inputs.iter().map(|u| u - 20.0));
    result.checks.push(
        Check::at_most(
            &format!("{fig}/u-at-lower-limit-first-10s"),
            AT_LIMIT_TOLERANCE,
            above,
        )
        .with_detail(format!(
            "max over t = 0..9 s of u(k) − 20 % (order [A] must meet g1 first); u = {}",
            inputs.iter().map(|u| f3(*u)).collect::<Vec<_>>().join(", ")
        ))
        .chosen("limit 0.25 % above the lower bound 20 %: SPEC A.7, Fig. 5 says u stays at its lower limit at first; the GA's best Δu is within a few hundredths"),
    );
}

/// Order [B]: u rises at the full rate during the opening samples.
pub(super) fn full_rate_check(
    result: &mut ExperimentResult,
    fig: &str,
    trajectory: &crate::sim::Trajectory,
) {
    let moves = first_moves(trajectory, OPENING_SAMPLES);
    let slowest = min_of(moves.iter().copied());
    result.checks.push(
        Check::at_least(&format!("{fig}/u-full-rate-first-10s"), FULL_RATE_FRACTION * 5.0, slowest)
            .with_detail(format!(
                "min over t = 0..9 s of Δu(k) in %/s (order [B] must meet g2 first; bound 5 %/s); Δu = {}",
                moves.iter().map(|d| f3(*d)).collect::<Vec<_>>().join(", ")
            ))
            .chosen("at least 90 % of the 5 %/s rate bound: SPEC A.7, Fig. 7 says u rises as fast as allowed"),
    );
}

pub(super) fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let fig06 = run_scenario(FIG06, "scenarios/two_tank/fig06.toml", "fig06")?;
    let fig08 = run_scenario(FIG08, "scenarios/two_tank/fig08.toml", "fig08")?;
    steady_checks(&mut result, "fig06", &fig06.trajectory);
    lower_limit_check(&mut result, "fig06", &fig06.trajectory);
    steady_checks(&mut result, "fig08", &fig08.trajectory);
    full_rate_check(&mut result, "fig08", &fig08.trajectory);
    let fig11 = run_scenario(FIG11, "scenarios/two_tank/fig11.toml", "fig11")?;
    let fig12 = run_scenario(FIG12, "scenarios/two_tank/fig12.toml", "fig12")?;
    result.checks.push(
        Check::holds(
            "fig11/bit-identical-to-fig06",
            fig11.trajectory.same_signals(&fig06.trajectory),
        )
        .with_detail("g4 (y1 = 50 %) below the setpoint g3, which is never met exactly: every state, output, input and status equal bit for bit")
        .published("SPEC A.7, Fig. 11: identical to Fig. 6"),
    );
    result.checks.push(
        Check::holds(
            "fig12/bit-identical-to-fig08",
            fig12.trajectory.same_signals(&fig08.trajectory),
        )
        .with_detail("order [B] with g4 below g3, compared bit for bit with Fig. 8")
        .published("SPEC A.7, Fig. 12: identical to Fig. 8"),
    );
    let fig13 = run_scenario(FIG13, "scenarios/two_tank/fig13.toml", "fig13")?;
    let y1 = mean(&fig13.trajectory, "y1", LATE_WINDOW);
    let y2 = mean(&fig13.trajectory, "y2", LATE_WINDOW);
    result.checks.push(
        Check::absolute("fig13/y1-when-g3-met", Y1_WITH_G3, y1, STEADY_TOLERANCE)
            .with_detail(format!(
                "mean over {}-{} s (y2 = {}); published 51.99 %",
                LATE_WINDOW.0,
                LATE_WINDOW.1,
                f3(y2)
            ))
            .published(
                "SPEC A.7, Fig. 13: y1 = 51.99 % when g3 is met; ±0.1 % of full scale chosen",
            ),
    );
    result.notes.push(format!(
        "Fig. 6 steady state (100-150 s): y1 = {}, y2 = {}; Fig. 8: y1 = {}, y2 = {}. y2 approaches 30 % from below with the slow second tank (Fig. 13, 140-150 s: y2 = {}).",
        f3(mean(&fig06.trajectory, "y1", WINDOW)),
        f3(mean(&fig06.trajectory, "y2", WINDOW)),
        f3(mean(&fig08.trajectory, "y1", WINDOW)),
        f3(mean(&fig08.trajectory, "y2", WINDOW)),
        f3(y2)
    ));
    result.figures = vec![
        fig06.figure,
        fig08.figure,
        fig11.figure,
        fig12.figure,
        fig13.figure,
    ];
    Ok(result)
}
