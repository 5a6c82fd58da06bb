//! Figs 5, 7 (p = 1): the model as printed cannot act on y2 within one step; the alternative
//! update order (y2(k+1) from the updated y1(k+1)) reproduces the published behaviour.

use super::common::{WINDOW, f3, mean, run_scenario};
use super::orders::{full_rate_check, lower_limit_check, steady_checks};
use crate::catalogue::{Check, ExperimentResult};
use crate::model::DiscreteDynamics;
use crate::plants::TwoTank;
use crate::strata_error::StrataError;

const FIG05: &str = include_str!("../../../../../scenarios/two_tank/fig05.toml");
const FIG05_SEQUENTIAL: &str =
    include_str!("../../../../../scenarios/two_tank/fig05_sequential.toml");
const FIG07: &str = include_str!("../../../../../scenarios/two_tank/fig07.toml");
const FIG07_SEQUENTIAL: &str =
    include_str!("../../../../../scenarios/two_tank/fig07_sequential.toml");

/// Whether y2(k+1) of the one-step model is independent of u(k) (bit for bit), at a few
/// states inside the operating range.
fn y2_ignores_input(model: &TwoTank) -> bool {
    let states = [[80.0, 0.0], [50.0, 25.0], [52.0, 30.0], [30.0, 45.0]];
    states.iter().all(|x| {
        let (mut low, mut high) = ([0.0f64; 2], [0.0f64; 2]);
        model.step(x, &[20.0], &mut low);
        model.step(x, &[80.0], &mut high);
        low[1].to_bits() == high[1].to_bits()
    })
}

pub(super) fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let printed = TwoTank::default();
    let mut sequential = TwoTank::default();
    sequential.sequential_update = true;
    result.checks.push(
        Check::holds("p1/printed-model-y2-ignores-u", y2_ignores_input(&printed)).with_detail(
            "eq. (5-2) as printed: y2(k+1) depends on y1(k), y2(k) only, so a one-step prediction of y2 cannot see u(k)",
        )
        .derived("SPEC A.7 open point: with eq. (5-2) as printed ŷ2(k+1|k) does not depend on u(k)"),
    );
    result.checks.push(
        Check::holds(
            "p1/sequential-model-y2-sees-u",
            !y2_ignores_input(&sequential),
        )
        .with_detail(
            "sequential_update = 1: y2(k+1) uses the updated y1(k+1), which contains u(k)",
        )
        .derived("SPEC A.7 open point: updating y2 with the updated y1(k+1) makes ŷ2(k+1|k) depend on u(k)"),
    );
    for (fig, printed_text, sequential_text) in [
        ("fig05", FIG05, FIG05_SEQUENTIAL),
        ("fig07", FIG07, FIG07_SEQUENTIAL),
    ] {
        let as_printed =
            run_scenario(printed_text, &format!("scenarios/two_tank/{fig}.toml"), fig)?;
        let y1 = mean(&as_printed.trajectory, "y1", WINDOW);
        let y2 = mean(&as_printed.trajectory, "y2", WINDOW);
        // With p = 1 every individual has the same g2/g3 fitness once g1 is met, so the GA's
        // choice is arbitrary and y2 does not settle on 30 %.
        result.checks.push(
            Check::holds(
                &format!("{fig}/printed-model-misses-g3"),
                (y2 - 30.0).abs() > 1.0,
            )
            .with_detail(format!(
                "model as printed, p = 1, mean over {}-{} s: y1 = {}, y2 = {} (the chapter reports the Fig. 6 steady state; SPEC A.7 open point)",
                WINDOW.0, WINDOW.1, f3(y1), f3(y2)
            ))
            .derived("SPEC A.7 open point: at p = 1 with the printed model the controller cannot act on y2 and stalls (y1 = 40, y2 ≈ 23); more than 1 % from 30 % chosen as 'missed'"),
        );
        result.notes.push(format!(
            "{fig} (p = 1, model as printed): y1 = {}, y2 = {} over {}-{} s; g3 is out of reach of a one-step prediction, so the published steady state (y2 = 30 %) is not reproduced with the printed update order. The alternative update order (`sequential_update = 1`, {fig}_sequential) reproduces it.",
            f3(y1), f3(y2), WINDOW.0, WINDOW.1
        ));
        let stem = format!("{fig}_sequential");
        let alternative = run_scenario(
            sequential_text,
            &format!("scenarios/two_tank/{stem}.toml"),
            &stem,
        )?;
        steady_checks(&mut result, &stem, &alternative.trajectory);
        if fig == "fig05" {
            lower_limit_check(&mut result, &stem, &alternative.trajectory);
        } else {
            full_rate_check(&mut result, &stem, &alternative.trajectory);
        }
        result.figures.push(as_printed.figure);
        result.figures.push(alternative.figure);
    }
    Ok(result)
}
