//! The GA measured against the exact answer: the chapter's figures with priority levels, each
//! run three ways over the same problem (the stair-like plan, the same predictions: the GA's
//! one-step compensation) — by the GA as shipped, by lexicographic EPSAC and by lexicographic
//! NMPC — and their steady states compared. The exact controllers solve each step's levels by
//! the lexicographic QP (EPSAC: iterated linearisation; NMPC: hierarchical Gauss–Newton steps
//! with a lexicographic line search), so two independent exact solvers must agree with each
//! other, and the GA's steady state is its distance to the lexicographic optimum.

use super::common::{STEADY_TOLERANCE, WINDOW, f3, mean, run_scenario};
use crate::catalogue::{Check, ExperimentResult};
use crate::control::{ControlStatus, LEVEL_COLUMNS};
use crate::online::OnlineController;
use crate::scenario::Scenario;
use crate::sim::{Summary, Trajectory};
use crate::solve::PriorityTolerance;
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

/// The GA's lexicographic vector against the exact one at the GA's own states, step by step.
#[derive(Debug, Default)]
struct LevelGap {
    /// Steps with an account on both sides.
    compared: usize,
    /// Steps where the GA's vector is the exact one within the priority tolerance.
    optimal: usize,
    /// Per level: the steps where the GA gave way first at this level, and the largest
    /// `J_GA − J_exact` there with its time.
    gave_way: Vec<(usize, f64, f64)>,
    /// Per level: every `J_GA − J_exact` where the GA gave way first there.
    gaps: Vec<Vec<f64>>,
    /// Steps where the GA's stair-like plan leaves the input bounds within the horizon and is
    /// clipped ([`StairReach`]).
    clipped: usize,
    /// Steps where the GA's vector is lexicographically better than the exact one beyond the
    /// tolerance with a plan the exact solvers also consider (not clipped), and the first such
    /// `(time, level)`.
    beaten: usize,
    first_beaten: Option<(f64, usize)>,
    /// The same with a clipped plan of the GA.
    beaten_clipped: usize,
}

/// The GA's stair-like plan `u(t+k) = u(t−1) + (Σ_{j≤k} β^j)·Δ` (eq. (9)) is clipped to the
/// input bounds sample by sample; the exact solvers hold every sample of the same plan inside
/// the bounds (a bound row per sample), so where the GA's plan crosses a bound within the
/// horizon it lies outside their decision space.
struct StairReach {
    /// `Σ_{j<p} β^j`, the weight of `Δ` on the plan's last sample.
    sum: f64,
    low: f64,
    high: f64,
}

impl StairReach {
    /// From a single-input scenario with a stair-like plan (`None` otherwise).
    fn of(text: &str) -> Option<Self> {
        let value: toml::Table = toml::from_str(text).ok()?;
        let problem = value.get("problem")?;
        let beta = problem.get("stair_constant")?.as_float()?;
        let horizon = problem.get("prediction_horizon")?.as_integer()?;
        let inputs = value.get("bounds")?.get("input")?.as_table()?;
        let [(_, range)] = inputs.iter().collect::<Vec<_>>()[..] else {
            return None;
        };
        let range = range.as_array()?;
        let sum = (0..horizon).map(|j| beta.powi(j as i32)).sum();
        Some(Self {
            sum,
            low: range.first()?.as_float()?,
            high: range.get(1)?.as_float()?,
        })
    }

    /// Whether the plan from `previous` with first input `input` is clipped.
    fn clipped(&self, previous: f64, input: f64) -> bool {
        let end = previous + (input - previous) * self.sum;
        end > self.high + 1e-9 || end < self.low - 1e-9
    }
}

/// The level costs `J` of a step's account (`diag.level.N.violation`, 0 where the level is
/// met), as far as it goes: the GA's fitness looks no deeper than its first unmet level, so
/// its account ends there (NaN below).
fn level_costs(diagnostics: &[(&'static str, f64)], levels: usize, costs: &mut Vec<f64>) {
    let value = |name: &str| {
        diagnostics
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(f64::NAN, |(_, v)| *v)
    };
    costs.clear();
    for &(violation, met) in LEVEL_COLUMNS.iter().take(levels) {
        let v = if value(met) > 0.5 {
            0.0
        } else {
            value(violation)
        };
        if !v.is_finite() {
            break;
        }
        costs.push(v);
    }
}

/// Runs the exact controller of `exact_text` as a shadow beside the GA's closed loop: at every
/// step it gets the GA's measurements, references and applied inputs (its own answers are not
/// applied), so both solve one problem from one state; their level accounts are compared
/// lexicographically, as the GA's fitness ranks plans (met levels first, then the first unmet
/// level's cost), with the priority tolerance's allowance on the costs.
fn gap_at_the_ga_states(
    ga: &Trajectory,
    exact_text: &str,
    file: &str,
    levels: usize,
    reach: Option<&StairReach>,
) -> Result<LevelGap, StrataError> {
    let mut shadow = OnlineController::from_scenario(Scenario::from_toml_str(exact_text, file)?)?;
    let tolerance = PriorityTolerance::default();
    let mut gap = LevelGap {
        gave_way: vec![(0, 0.0, f64::NAN); levels],
        gaps: vec![Vec::new(); levels],
        ..LevelGap::default()
    };
    let mut applied = ga.initial_input.clone();
    let (mut of_ga, mut of_exact) = (Vec::new(), Vec::new());
    for record in &ga.steps {
        shadow.set_applied_input(&applied)?;
        shadow.set_reference(&record.reference)?;
        let answer = shadow.step(&record.outputs, Some(&record.state))?;
        level_costs(&answer.diagnostics, levels, &mut of_exact);
        level_costs(&record.diagnostics, levels, &mut of_ga);
        let clipped = reach.is_some_and(|r| r.clipped(applied[0], record.input[0]));
        applied.clone_from(&record.input);
        if of_ga.is_empty() || of_exact.len() < of_ga.len() {
            continue;
        }
        gap.compared += 1;
        gap.clipped += usize::from(clipped);
        // Level by level down to the GA's first unmet one: the first level whose costs
        // differ beyond the allowance decides.
        let decided = of_ga
            .iter()
            .zip(&of_exact)
            .enumerate()
            .find_map(|(l, (a, b))| {
                ((a - b).abs() > tolerance.cost_allowance(*b)).then_some((l, a - b))
            });
        match decided {
            None => gap.optimal += 1,
            Some((level, by)) if by > 0.0 => {
                gap.gaps[level].push(by);
                let entry = &mut gap.gave_way[level];
                entry.0 += 1;
                if by > entry.1 {
                    entry.1 = by;
                    entry.2 = record.time;
                }
            }
            Some(_) if clipped => gap.beaten_clipped += 1,
            Some((level, _)) => {
                gap.beaten += 1;
                gap.first_beaten.get_or_insert((record.time, level));
            }
        }
    }
    Ok(gap)
}

impl LevelGap {
    /// One line: how often the GA reached the exact vector and where it gave way.
    fn describe(&self) -> String {
        let gave_way: Vec<String> = self
            .gave_way
            .iter()
            .enumerate()
            .filter(|(_, g)| g.0 > 0)
            .map(|(l, g)| {
                let mut gaps = self.gaps[l].clone();
                gaps.sort_by(f64::total_cmp);
                format!(
                    "first at level {} in {} (J_GA − J_exact median {:.2e}, largest {:.2e} at {} s)",
                    l + 1,
                    g.0,
                    gaps[gaps.len() / 2],
                    g.1,
                    g.2
                )
            })
            .collect();
        format!(
            "at the GA's own states (the exact EPSAC as a shadow, fed the GA's measurements and \
             inputs), the GA's lexicographic vector equals the exact one, to the priority \
             tolerance, at {} of {} steps; it gives way {}; it beats the exact one at {} steps \
             with a plan the exact solvers consider, and at {} of the {} steps where its \
             stair-like plan crosses an input bound within the horizon and is clipped (outside \
             the exact solvers' decision space: they hold every sample inside the bounds)",
            self.optimal,
            self.compared,
            if gave_way.is_empty() {
                "nowhere".to_string()
            } else {
                gave_way.join(", ")
            },
            self.beaten,
            self.beaten_clipped,
            self.clipped
        )
    }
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
        let levels = Summary::levels_of(&ga.trajectory).len();
        let level_gap = gap_at_the_ga_states(
            &ga.trajectory,
            &exact(text, "epsac"),
            &format!("{file}, kind = \"epsac\""),
            levels,
            StairReach::of(text).as_ref(),
        )?;
        result.checks.push(
            Check::at_most(
                &format!("exact-levels/{fig}/exact-never-beaten-at-the-ga-states"),
                0.0,
                level_gap.beaten as f64,
            )
            .with_detail(format!(
                "{}{}",
                level_gap.describe(),
                level_gap
                    .first_beaten
                    .map_or(String::new(), |(t, l)| format!(
                        "; first beaten at {t} s, level {}",
                        l + 1
                    ))
            ))
            .chosen(
                "from the same state, the exact solver's lexicographic vector is never worse \
                 than the GA's beyond the priority tolerance where the GA's plan is one the \
                 exact solver considers (not clipped at an input bound)",
            ),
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
