//! The GA against an exact answer on the same problem: at every step of the GA's closed loop,
//! a fine grid over the single decision Δu(k) (2001 points over the feasible interval, then two
//! refinements of 101 points) gives the best combined fitness; the GA's must be within 1e-2 of
//! it in every step and within 1e-3 in at least 90 % of the steps.

use super::common::{diagnostic, f3, run_scenario, with_controller_line};
use crate::analysis::reduce::max_of;
use crate::catalogue::{Check, ExperimentResult};
use crate::strata_error::StrataError;

const FIG06: &str = include_str!("../../../../../scenarios/two_tank/fig06.toml");
const FIG08: &str = include_str!("../../../../../scenarios/two_tank/fig08.toml");
const FIG06_GRID: &str = include_str!("../../../../../scenarios/two_tank/fig06_grid.toml");
const FIG08_GRID: &str = include_str!("../../../../../scenarios/two_tank/fig08_grid.toml");

/// Grid points of the comparison.
const GRID_POINTS: usize = 2001;
/// Largest accepted shortfall of the GA's combined fitness in any step (chosen here).
const EVERY_STEP: f64 = 1e-2;
/// Shortfall accepted in most steps (chosen here).
const MOST_STEPS: f64 = 1e-3;
/// Fraction of steps that must be within [`MOST_STEPS`] (chosen here).
const MOST_FRACTION: f64 = 0.9;

pub(super) fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    for (order, fig, text, grid_text) in [
        ("order-a", "fig06", FIG06, FIG06_GRID),
        ("order-b", "fig08", FIG08, FIG08_GRID),
    ] {
        let compared =
            with_controller_line(text, &format!("grid_comparison_points = {GRID_POINTS}"))?;
        let ga = run_scenario(
            &compared,
            &format!("scenarios/two_tank/{fig}.toml (with grid comparison)"),
            fig,
        )?;
        let plain = run_scenario(text, &format!("scenarios/two_tank/{fig}.toml"), fig)?;
        result.checks.push(
            Check::holds(
                &format!("ga-vs-grid/{order}/comparison-leaves-the-run-unchanged"),
                ga.trajectory.same_signals(&plain.trajectory),
            )
            .with_detail(
                "the grid is solved beside the GA without touching its random stream or state",
            )
            .chosen("a diagnostic must not change the run it observes"),
        );
        let ga_fitness = diagnostic(&ga.trajectory, "fitness");
        let grid_fitness = diagnostic(&ga.trajectory, "grid_fitness");
        let shortfall: Vec<f64> = grid_fitness
            .iter()
            .zip(&ga_fitness)
            .map(|(g, a)| g - a)
            .collect();
        let worst = max_of(shortfall.iter().copied());
        let close = shortfall.iter().filter(|d| **d <= MOST_STEPS).count();
        let fraction = close as f64 / shortfall.len().max(1) as f64;
        let worst_step = shortfall
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(k, _)| k);
        result.checks.push(
            Check::at_most(&format!("ga-vs-grid/{order}/max-shortfall"), EVERY_STEP, worst)
                .with_detail(format!(
                    "max over {} steps of (grid optimum − GA best) combined fitness; worst at t = {worst_step} s; M = 10, 20 generations",
                    shortfall.len()
                ))
                .chosen("limit 1e-2 on the combined-fitness shortfall in any step: the GA must be close to the exact optimum of the same problem (SPEC A.9)"),
        );
        result.checks.push(
            Check::at_least(&format!("ga-vs-grid/{order}/fraction-within-1e-3"), MOST_FRACTION, fraction)
                .with_detail(format!(
                    "{close} of {} steps within 1e-3 of the grid optimum (a reference simulation of the chapter's settings gave 92 % for [A], 99 % for [B])",
                    shortfall.len()
                ))
                .chosen("at least 90 % of steps within 1e-3 of the grid optimum (SPEC A.9: an exact reference for what the GA finds)"),
        );
        result.notes.push(format!(
            "GA vs grid, {order}: {:.1} % of steps within 1e-3, worst shortfall {worst:.2e}.",
            100.0 * fraction
        ));
        let stem = format!("{fig}_grid");
        let exact = run_scenario(grid_text, &format!("scenarios/two_tank/{stem}.toml"), &stem)?;
        let y2_ga = super::common::mean(&plain.trajectory, "y2", super::common::WINDOW);
        let y2_grid = super::common::mean(&exact.trajectory, "y2", super::common::WINDOW);
        result.notes.push(format!(
            "{fig} solved by the grid at every step instead of the GA: y2 = {} over 100-150 s (GA: {}).",
            f3(y2_grid),
            f3(y2_ga)
        ));
        result.figures.push(exact.figure);
    }
    Ok(result)
}
