//! The GA measured against the exact answer: the chapter's figures with priority levels, each
//! run three ways over the same problem (the stair-like plan, the same predictions: the GA's
//! one-step compensation) — by the GA as shipped, by lexicographic EPSAC and by lexicographic
//! NMPC — and their steady states compared. The exact controllers solve each step's levels by
//! the lexicographic QP (EPSAC: iterated linearisation; NMPC: hierarchical Gauss–Newton steps
//! with a lexicographic line search), so two independent exact solvers must agree with each
//! other, and the GA's steady state is its distance to the lexicographic optimum.

use super::common::{STEADY_TOLERANCE, WINDOW, f3, mean, run_scenario};
use crate::catalogue::{Check, ExperimentResult};
use crate::control::ControlStatus;
use crate::sim::{Summary, Trajectory};
use crate::strata_error::StrataError;

const FIG05: &str = include_str!("../../../../../scenarios/two_tank/fig05.toml");
const FIG06: &str = include_str!("../../../../../scenarios/two_tank/fig06.toml");
const FIG08: &str = include_str!("../../../../../scenarios/two_tank/fig08.toml");
const FIG09: &str = include_str!("../../../../../scenarios/two_tank/fig09.toml");
const FIG15: &str = include_str!("../../../../../scenarios/two_tank/fig15.toml");

/// Largest difference between the two exact controllers' steady states, % of full scale
/// (chosen here: both solve one problem to the priority tolerance, 1e-6).
const EXACT_AGREEMENT: f64 = 0.01;

/// `text` with its `[controller]` (the last tables but for none) replaced by the exact `kind`
/// and the GA's estimator.
fn exact(text: &str, kind: &str) -> String {
    let head = text.split("[controller]").next().unwrap_or(text);
    format!(
        "{head}[controller]\nkind = \"{kind}\"\n\n[estimator]\nkind = \"one_step_compensation\"\n"
    )
}

/// Steps that did not end `solved`.
fn unsolved(t: &Trajectory) -> usize {
    t.steps
        .iter()
        .filter(|s| s.status != ControlStatus::Solved)
        .count()
}

/// `y1 / y2 / u` over the steady-state window.
fn steady(t: &Trajectory) -> [f64; 3] {
    let u = t
        .input("u")
        .map(|u| {
            let chosen: Vec<f64> = t
                .steps
                .iter()
                .zip(&u)
                .filter(|(s, _)| s.time >= WINDOW.0 && s.time < WINDOW.1)
                .map(|(_, v)| *v)
                .collect();
            chosen.iter().sum::<f64>() / chosen.len().max(1) as f64
        })
        .unwrap_or(f64::NAN);
    [mean(t, "y1", WINDOW), mean(t, "y2", WINDOW), u]
}

fn triple(v: [f64; 3]) -> String {
    format!("{} / {} / {}", f3(v[0]), f3(v[1]), f3(v[2]))
}

pub(super) fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    // (figure, text, whether the problem determines the plan: at p = 1 it does not, the open
    // point of SPEC A.7, and the GA need not be near the exact solver's choice).
    for (fig, text, determined) in [
        ("fig05", FIG05, false),
        ("fig06", FIG06, true),
        ("fig08", FIG08, true),
        ("fig09", FIG09, true),
        ("fig15", FIG15, true),
    ] {
        let file = format!("scenarios/two_tank/{fig}.toml");
        let ga = run_scenario(text, &file, fig)?;
        let epsac = run_scenario(
            &exact(text, "epsac"),
            &format!("{file}, kind = \"epsac\""),
            &format!("{fig}_epsac"),
        )?;
        let nmpc = run_scenario(
            &exact(text, "nmpc"),
            &format!("{file}, kind = \"nmpc\""),
            &format!("{fig}_nmpc"),
        )?;
        let (s_ga, s_epsac, s_nmpc) = (
            steady(&ga.trajectory),
            steady(&epsac.trajectory),
            steady(&nmpc.trajectory),
        );
        let unsolved_exact = unsolved(&epsac.trajectory) + unsolved(&nmpc.trajectory);
        result.checks.push(
            Check::at_most(
                &format!("exact-levels/{fig}/unsolved-steps"),
                0.0,
                unsolved_exact as f64,
            )
            .with_detail(format!(
                "steps of lexicographic EPSAC and NMPC that did not end solved, of {} each",
                epsac.trajectory.len()
            ))
            .chosen("an exact solver of a convex level sequence must solve every step"),
        );
        let agreement = s_epsac
            .iter()
            .zip(&s_nmpc)
            .take(2)
            .fold(0.0f64, |a, (e, n)| a.max((e - n).abs()));
        result.checks.push(
            Check::at_most(
                &format!("exact-levels/{fig}/epsac-nmpc-agree"),
                EXACT_AGREEMENT,
                agreement,
            )
            .with_detail(format!(
                "largest |EPSAC − NMPC| of the y1, y2 means over 100-150 s, %: EPSAC {}, NMPC {}",
                triple(s_epsac),
                triple(s_nmpc)
            ))
            .chosen("two independent exact solvers of one problem agree to 0.01 % of full scale"),
        );
        let gap = s_ga
            .iter()
            .zip(&s_epsac)
            .take(2)
            .fold(0.0f64, |a, (g, e)| a.max((g - e).abs()));
        if determined {
            result.checks.push(
                Check::at_most(
                    &format!("exact-levels/{fig}/ga-steady-state-gap"),
                    STEADY_TOLERANCE,
                    gap,
                )
                .with_detail(format!(
                    "largest |GA − exact| of the y1, y2 means over 100-150 s, %: GA {}, exact {}",
                    triple(s_ga),
                    triple(s_epsac)
                ))
                .chosen(
                    "the GA's steady state within the figures' steady-state tolerance (0.1 %) \
                     of the lexicographic optimum",
                ),
            );
        }
        let met_of = |t: &Trajectory| {
            Summary::levels_of(t)
                .iter()
                .map(|a| format!("{}/{}", a.met, a.samples))
                .collect::<Vec<_>>()
                .join(", ")
        };
        result.notes.push(format!(
            "{fig}: y1 / y2 / u over 100-150 s — GA {}, exact EPSAC {}, exact NMPC {}; \
             largest GA − exact gap {gap:.3} %{}; samples met / with an account, level 1 \
             first: exact NMPC {}, GA {}.",
            triple(s_ga),
            triple(s_epsac),
            triple(s_nmpc),
            if determined {
                ""
            } else {
                " (p = 1: ŷ2(k+1|k) does not depend on u(k), levels 2 and 3 do not determine \
                 the plan, and the GA and the exact solver pick different points of one \
                 optimal set)"
            },
            met_of(&nmpc.trajectory),
            met_of(&ga.trajectory)
        ));
        result.figures.push(nmpc.figure);
    }
    result.notes.push(
        "Fig. 15/16 (PSMGA, 30·g3 + 1·g4 in one level): the chapter's printed 50.70 / 29.27 % \
         is not the exact optimum of the level as written; both exact solvers put it at the \
         GA's steady state (fig15 above). The printed pair needs an effective weight ratio of \
         about 7.7 : 1 (docs/goals-and-priorities.md, weight_exponent = 0.6)."
            .into(),
    );
    Ok(result)
}
