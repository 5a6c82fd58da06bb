//! Two inputs on the CSTR (SPEC A.5): goals ϑ ∈ [100, 112] °C ≻ c_B ∈ [0.95, 1.05] ≻ c_B = 1.0,
//! solved with one vector individual (equal priority) and input by input (dilution first).

use super::common::{always_inside, f3, mean, run_scenario};
use crate::catalogue::{Check, ExperimentResult};
use crate::strata_error::StrataError;

const EQUAL: &str = include_str!("../../../../../scenarios/cstr/lmga_two_inputs.toml");
const ORDERED: &str =
    include_str!("../../../../../scenarios/cstr/lmga_two_inputs_prioritised.toml");

/// The study's steady-state requirement on c_B, mol/l (SPEC B.6).
const C_B_TOLERANCE: f64 = 0.02;
/// Steady-state window: the last 10 minutes of the 30-minute run, seconds.
const WINDOW: (f64, f64) = (1200.0, 1800.0);

pub(super) fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    for (label, text, file) in [
        ("equal", EQUAL, "lmga_two_inputs"),
        ("prioritised", ORDERED, "lmga_two_inputs_prioritised"),
    ] {
        let r = run_scenario(
            text,
            &format!("scenarios/cstr/{file}.toml"),
            &format!("cstr_{file}"),
        )?;
        let c_b = mean(&r.trajectory, "c_B", WINDOW);
        let whole = (0.0, f64::INFINITY);
        let safe = always_inside(&r.trajectory, "theta", 100.0, 112.0, whole);
        let band = always_inside(&r.trajectory, "c_B", 0.95, 1.05, WINDOW);
        result.checks.push(
            Check::holds(&format!("two-inputs/{label}/theta-in-g1-throughout"), safe)
                .with_detail("g1: ϑ in [100, 112] °C at every sample")
                .chosen("the demonstration's top goal g1 (SPEC A.5 gives no numbers for the CSTR); met at every sample because it has the highest priority"),
        );
        result.checks.push(
            Check::absolute(
                &format!("two-inputs/{label}/c_B-setpoint"),
                1.0,
                c_b,
                C_B_TOLERANCE,
            )
            .with_detail(format!("mean over {}-{} s; g3: c_B = 1.0", WINDOW.0, WINDOW.1))
            .chosen("the demonstration's setpoint goal g3 with the study's 0.02 mol/l steady-state requirement (SPEC B.6)"),
        );
        result.checks.push(
            Check::holds(&format!("two-inputs/{label}/c_B-in-g2-at-steady-state"), band)
                .with_detail(format!(
                    "g2: c_B in [0.95, 1.05] mol/l at every sample of {}-{} s",
                    WINDOW.0, WINDOW.1
                ))
                .chosen("the demonstration's range goal g2 (above the setpoint g3), required at every sample of the steady-state window"),
        );
        let dilution = r
            .trajectory
            .input_mean("dilution", WINDOW.0, WINDOW.1)
            .unwrap_or(f64::NAN);
        let q = r
            .trajectory
            .input_mean("Q_K", WINDOW.0, WINDOW.1)
            .unwrap_or(f64::NAN);
        result.notes.push(format!(
            "CSTR, {label} inputs: c_B = {} mol/l, ϑ = {} °C, inputs dilution = {} 1/h, Q_K = {} kJ/h over {}-{} s.",
            f3(c_b),
            f3(mean(&r.trajectory, "theta", WINDOW)),
            f3(dilution),
            f3(q),
            WINDOW.0,
            WINDOW.1
        ));
        result.figures.push(r.figure);
    }
    Ok(result)
}
