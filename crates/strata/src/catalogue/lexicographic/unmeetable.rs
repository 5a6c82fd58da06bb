//! Fig. 9 (g3 unmeetable: y1 stays at the edge of g1) and Fig. 10 (model mismatch).

use super::common::{STEADY_TOLERANCE, WINDOW, always_inside, f3, mean, run_scenario};
use crate::catalogue::{Check, ExperimentResult};
use crate::strata_error::StrataError;

const FIG09: &str = include_str!("../../../../../scenarios/two_tank/fig09.toml");
const FIG10: &str = include_str!("../../../../../scenarios/two_tank/fig10.toml");

pub(super) fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    let fig09 = run_scenario(FIG09, "scenarios/two_tank/fig09.toml", "fig09")?;
    let y1 = mean(&fig09.trajectory, "y1", WINDOW);
    let y2 = mean(&fig09.trajectory, "y2", WINDOW);
    result.checks.push(
        Check::absolute("fig09/y1-at-edge-of-g1", 60.0, y1, STEADY_TOLERANCE)
            .with_detail(format!(
                "mean over {}-{} s; g1: y1 in [60, 80] %",
                WINDOW.0, WINDOW.1
            ))
            .published("SPEC A.7, Fig. 9: y1 stays at 60 %; ±0.1 % of full scale chosen"),
    );
    result.checks.push(
        Check::holds("fig09/g3-unmet", (y2 - 30.0).abs() > STEADY_TOLERANCE).with_detail(format!(
            "y2 = {} (g3: y2 = 30 % cannot be met with y1 ≥ 60 %: the equilibrium at y1 = 60 is y2 = 34.6)",
            f3(y2)
        ))
        .published("SPEC A.7, Fig. 9: g3 cannot be met (the equilibrium at y1 = 60 is y2 = 34.6, SPEC A.1)"),
    );
    let fig10 = run_scenario(FIG10, "scenarios/two_tank/fig10.toml", "fig10")?;
    let whole = (0.0, f64::INFINITY);
    let bounded = always_inside(&fig10.trajectory, "y1", 0.0, 100.0, whole)
        && always_inside(&fig10.trajectory, "y2", 0.0, 100.0, whole);
    let y1 = mean(&fig10.trajectory, "y1", WINDOW);
    let y2 = mean(&fig10.trajectory, "y2", WINDOW);
    result.checks.push(
        Check::holds("fig10/outputs-bounded", bounded)
            .with_detail("plant b = 0.25, model b = 0.2232: y1, y2 in [0, 100] % at every sample")
            .published(
                "SPEC A.7, Fig. 10: the loop stays bounded thanks to the error compensation",
            ),
    );
    let g1 = always_inside(&fig10.trajectory, "y1", 40.0, 60.0, WINDOW);
    let g2 = always_inside(&fig10.trajectory, "y2", 20.0, 40.0, WINDOW);
    result.checks.push(
        Check::holds("fig10/g1-g2-met-at-steady-state", g1 && g2).with_detail(format!(
            "every sample of {}-{} s: g1 {g1}, g2 {g2}; y1 = {}, y2 = {}",
            WINDOW.0,
            WINDOW.1,
            f3(y1),
            f3(y2)
        ))
        .chosen("the range goals g1, g2 at every sample of the steady-state window: the chapter's Fig. 10 shows them met but prints no numbers (SPEC A.7)"),
    );
    result.notes.push(format!(
        "Fig. 10 (plant b = 0.25, model 0.2232): y2 settles at {} over {}-{} s, an offset of {:+.3} % from g3's 30 %; y1 = {}. The compensation e(k) = y(k) − ŷ(k|k−1) is the one-step model error, added as a constant over the horizon: it keeps the loop stable and the range goals met but does not remove the setpoint offset.",
        f3(y2), WINDOW.0, WINDOW.1, y2 - 30.0, f3(y1)
    ));
    result.figures = vec![fig09.figure, fig10.figure];
    Ok(result)
}
