//! Figs 13-16: two setpoint goals. Lexicographically only the higher one is met (13: g3, 14:
//! g4); the PSMGA puts both in one weighted level and settles in between (15, 16). The
//! chapter's in-level rule is missing (SPEC A.6): this experiment also runs the other rules and
//! the weight scaling that reproduces the published pair.

use super::common::{LATE_WINDOW, STEADY_TOLERANCE, f3, mean, run_scenario};
use crate::catalogue::{Check, ExperimentResult};
use crate::strata_error::StrataError;

const FIG13: &str = include_str!("../../../../../scenarios/two_tank/fig13.toml");
const FIG14: &str = include_str!("../../../../../scenarios/two_tank/fig14.toml");
const FIG15: &str = include_str!("../../../../../scenarios/two_tank/fig15.toml");
const FIG16: &str = include_str!("../../../../../scenarios/two_tank/fig16.toml");
const FIG16_EXPONENT: &str =
    include_str!("../../../../../scenarios/two_tank/fig16_weight_exponent.toml");

/// Published PSMGA steady state (Fig. 16).
const PUBLISHED_Y1: f64 = 50.70;
/// Published PSMGA steady state (Fig. 16).
const PUBLISHED_Y2: f64 = 29.27;
/// The chapter's claim: both outputs within 0.8 % of their setpoints.
const CLAIMED_NEIGHBOURHOOD: f64 = 0.8;
/// SPEC A.6: with the weighted-objective rule the steady state comes out near y1 = 51.35,
/// y2 = 29.63 (an independent simulation of the reconstructed rule; compared with the usual
/// steady-state tolerance, [`STEADY_TOLERANCE`]).
const SPEC_RULE_Y1: f64 = 51.35;
/// See [`SPEC_RULE_Y1`].
const SPEC_RULE_Y2: f64 = 29.63;
/// Published Fig. 14 value of y2 (the model's equilibrium at y1 = 50 is 28.85).
const FIG14_Y2_MODEL: f64 = 28.85;
/// Tolerance on the weight-exponent reproduction of y1 (the published value has 2 decimals;
/// this is the GA's steady-state spread between seeds, about ±0.01, plus rounding).
const REPRODUCTION_Y1_TOLERANCE: f64 = 0.05;

fn steady(run: &super::common::Run) -> (f64, f64) {
    (
        mean(&run.trajectory, "y1", LATE_WINDOW),
        mean(&run.trajectory, "y2", LATE_WINDOW),
    )
}

fn variant(text: &str, from: &str, to: &str) -> Result<String, StrataError> {
    if text.contains(from) {
        Ok(text.replacen(from, to, 1))
    } else {
        super::common::with_section_line(text, "[problem]", to)
    }
}

pub(super) fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let window = format!("mean over {}-{} s", LATE_WINDOW.0, LATE_WINDOW.1);
    let fig13 = run_scenario(FIG13, "scenarios/two_tank/fig13.toml", "fig13")?;
    let fig14 = run_scenario(FIG14, "scenarios/two_tank/fig14.toml", "fig14")?;
    let (y1_13, y2_13) = steady(&fig13);
    let (y1_14, y2_14) = steady(&fig14);
    result.checks.push(
        Check::absolute("fig14/y1-when-g4-met", 50.0, y1_14, STEADY_TOLERANCE)
            .with_detail(format!("{window}; g4: y1 = 50 % above g3"))
            .published("SPEC A.7, Fig. 14: y1 = 50 % when g4 is met; ±0.1 % of full scale chosen"),
    );
    result.checks.push(
        Check::absolute("fig14/y2-when-g4-met", FIG14_Y2_MODEL, y2_14, STEADY_TOLERANCE)
            .with_detail(format!(
                "{window}; 28.85 is the model's equilibrium at y1 = 50 (a = 0.1911); the chapter prints 28.92, {} away",
                f3((y2_14 - 28.92).abs())
            ))
            .derived("SPEC A.1, A.7: the a = 0.1911 equilibrium at y1 = 50 is y2 = 28.85 (the chapter prints 28.92); ±0.1 % chosen"),
    );
    let fig15 = run_scenario(FIG15, "scenarios/two_tank/fig15.toml", "fig15")?;
    let fig16 = run_scenario(FIG16, "scenarios/two_tank/fig16.toml", "fig16")?;
    let (y1, y2) = steady(&fig16);
    let between = y1 > y1_14 && y1 < y1_13 && y2 > y2_14 && y2 < y2_13;
    result.checks.push(
        Check::holds("fig16/between-g3-only-and-g4-only", between).with_detail(format!(
            "{window}: PSMGA (30·g3 + 1·g4, weighted objective) y1 = {}, y2 = {}; g3 only (Fig. 13) {} / {}; g4 only (Fig. 14) {} / {}",
            f3(y1), f3(y2), f3(y1_13), f3(y2_13), f3(y1_14), f3(y2_14)
        ))
        .published("SPEC A.7, Figs 13-16: the PSMGA steady state (50.70 / 29.27) lies between g3 only (51.99 / 30) and g4 only (50 / 28.92)"),
    );
    result.checks.push(
        Check::absolute("fig16/y1-vs-spec-simulation", SPEC_RULE_Y1, y1, STEADY_TOLERANCE)
            .with_detail(format!("{window}, weighted objective 30·J3 + J4"))
            .derived("SPEC A.6: an independent simulation of the same reconstructed rule gives y1 near 51.35 (not printed in the chapter); ±0.1 % of full scale chosen"),
    );
    result.checks.push(
        Check::absolute("fig16/y2-vs-spec-simulation", SPEC_RULE_Y2, y2, STEADY_TOLERANCE)
            .with_detail(format!("{window}, weighted objective 30·J3 + J4"))
            .derived("SPEC A.6: an independent simulation of the same reconstructed rule gives y2 near 29.63 (not printed in the chapter); ±0.1 % of full scale chosen"),
    );
    let within = |a: f64, b: f64| {
        (a - 50.0).abs() <= CLAIMED_NEIGHBOURHOOD && (b - 30.0).abs() <= CLAIMED_NEIGHBOURHOOD
    };
    result.notes.push(format!(
        "Fig. 16, weights as written (J_G = 30·J3 + J4): y1 = {}, y2 = {} ({window}), {:+.3} / {:+.3} from the published 50.70 / 29.27; distances to the setpoints {} / {} — the chapter's claim that both are within 0.8 % {}.",
        f3(y1), f3(y2), y1 - PUBLISHED_Y1, y2 - PUBLISHED_Y2, f3((y1 - 50.0).abs()), f3((y2 - 30.0).abs()),
        if within(y1, y2) { "holds" } else { "does not hold for this rule" }
    ));
    // In-level rule investigation.
    let fitness_rule = variant(
        FIG16,
        "in_level_rule = \"weighted_objective\"",
        "in_level_rule = \"weighted_fitness\"",
    )?;
    let mean_rule = run_scenario(
        &fitness_rule,
        "scenarios/two_tank/fig16.toml (weighted_fitness)",
        "fig16_weighted_fitness",
    )?;
    let (y1_f, y2_f) = steady(&mean_rule);
    result.notes.push(format!(
        "In-level rule F_G = (30·F3 + F4)/31 (weighted_fitness): y1 = {}, y2 = {} — F saturates for the larger error, so the level behaves almost like g3 alone; it moves away from the published pair.",
        f3(y1_f), f3(y2_f)
    ));
    let mut sweep = Vec::new();
    for gamma in [0.8, 0.7, 0.5] {
        let text = variant(
            FIG16,
            "weight_exponent = 1.0",
            &format!("weight_exponent = {gamma}"),
        )?;
        let r = run_scenario(
            &text,
            "scenarios/two_tank/fig16.toml (weight exponent)",
            "fig16_sweep",
        )?;
        let (a, b) = steady(&r);
        sweep.push(format!("γ = {gamma}: {} / {}", f3(a), f3(b)));
    }
    let exponent = run_scenario(
        FIG16_EXPONENT,
        "scenarios/two_tank/fig16_weight_exponent.toml",
        "fig16_weight_exponent",
    )?;
    let (y1_e, y2_e) = steady(&exponent);
    sweep.push(format!("γ = 0.6: {} / {}", f3(y1_e), f3(y2_e)));
    result.checks.push(
        Check::absolute(
            "fig16-weight-exponent/y1-published",
            PUBLISHED_Y1,
            y1_e,
            REPRODUCTION_Y1_TOLERANCE,
        )
        .with_detail(format!(
            "weighted objective with weights ω^0.6 (30^0.6 = 7.7 : 1), {window}; γ = 0.6 was chosen to fit the published pair, so this confirms the fit, not a recovered rule"
        ))
        .fitted("SPEC A.7, Fig. 16: y1 = 50.70 %, the value the exponent γ = 0.6 of weight_exponent was fitted to (circular: it confirms the fit); ±0.05 chosen (GA spread between seeds about ±0.01 plus rounding)"),
    );
    result.checks.push(
        Check::absolute(
            "fig16-weight-exponent/y2-published",
            PUBLISHED_Y2,
            y2_e,
            STEADY_TOLERANCE,
        )
        .with_detail(format!("weights ω^0.6 (fitted, see above), {window}"))
        .fitted("SPEC A.7, Fig. 16: y2 = 29.27 %, one of the published pair the exponent γ = 0.6 was fitted to (circular: it confirms the fit); ±0.1 % of full scale chosen"),
    );
    result.checks.push(
        Check::holds(
            "fig16-weight-exponent/within-0.8-of-both-setpoints",
            within(y1_e, y2_e),
        )
        .with_detail(format!(
            "|y1 − 50| = {}, |y2 − 30| = {} (the chapter's claim)",
            f3((y1_e - 50.0).abs()),
            f3((y2_e - 30.0).abs())
        ))
        .published("SPEC A.7, Fig. 16: both outputs within 0.8 % of their setpoints"),
    );
    result.notes.push(format!(
        "Weight scaling: under the weighted-objective rule the steady state moves towards g4 as the effective weight of g3 falls (y1 / y2, {window}): {}. The published 50.70 / 29.27 needs an effective ratio of about 7.7 : 1, i.e. weights entering as ω^0.6 (`weight_exponent = 0.6`); no simpler rule tried (weighted objective, weighted mean of fitnesses) gives it with the weights as written.",
        sweep.join("; ")
    ));
    result.figures = vec![fig14.figure, fig15.figure, fig16.figure, exponent.figure];
    Ok(result)
}
