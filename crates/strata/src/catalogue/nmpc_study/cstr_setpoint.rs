//! CSTR setpoint change 1.09 → 0.8 (SPEC B.6) with N2 = 20, Nu = 20 and N2 = 200, Nu = 3:
//! NMPC against EPSAC, the SQP against PANOC, and the two local minima of the long horizon.

use super::common::{FIRST_MOVE_TOLERANCE, closed_loop_cost};
use crate::analysis::reduce::{max_of, max_of_complete};
use crate::catalogue::scenario_runs::nmpc_every_step_solved;
use crate::catalogue::scenario_runs::{median_time, run, variant};
use crate::catalogue::{Check, Experiment, ExperimentResult};
use crate::sim::Trajectory;
use crate::strata_error::StrataError;

/// CSTR setpoint change 1.09 → 0.8 with N2 = 20, Nu = 20 and N2 = 200, Nu = 3.
pub(in crate::catalogue) const CSTR_SETPOINT: Experiment = Experiment {
    id: "nmpc-cstr-setpoint",
    title: "NMPC against EPSAC on the CSTR: c_B 1.09 → 0.8 with N2 = 20, Nu = 20 and N2 = 200, Nu = 3",
    run: run_setpoint,
};

const SETPOINT_N20: &str = include_str!("../../../../../scenarios/cstr/nmpc_setpoint_n20.toml");
const SETPOINT_N200: &str = include_str!("../../../../../scenarios/cstr/nmpc_setpoint_n200.toml");

/// Closed-loop costs of solvers of one problem within 0.1 %.
const SAME_COST: f64 = 1e-3;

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
        // form a valley; the proximal term keeps the plan nearest the previous one there, so
        // every step converges.
        result.checks.push(nmpc_every_step_solved(&name, tn));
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
            // Every sample of both runs: NaN when they differ in length or are empty.
            let (outputs, _) = max_of_complete(
                tn.steps
                    .iter()
                    .zip(&tp.steps)
                    .map(|(a, b)| (a.outputs[c_b] - b.outputs[c_b]).abs()),
                tn.len().max(tp.len()),
            );
            let inputs = max_of(
                tn.steps
                    .iter()
                    .zip(&tp.steps)
                    .map(|(a, b)| (a.input[0] - b.input[0]).abs() / 32.0),
            );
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
