//! Plants written as equations against the built-in plants: the van de Vusse CSTR as
//! expressions must give the built-in CSTR's steady states, linearisation and step responses
//! (SPEC B.6), and the study's EPSAC Fig. 2 loop and the chapter's LMGA Fig. 6 loop run from
//! the equation scenarios must reproduce the built-in runs.

use nalgebra::DMatrix;

use super::model_checks::{CSTR_ROUNDED_OPERATING_POINT, CSTR_STEADY_STATES};
use super::{Check, Experiment, ExperimentResult, SourceKind};
use crate::analysis::{NewtonSettings, discrete_step_response, steady_state, zoh_step_response};
use crate::equations::ContinuousEquations;
use crate::error::ModelError;
use crate::model::{ContinuousDynamics, continuous_jacobians};
use crate::plants::Cstr;
use crate::scenario::Scenario;
use crate::sim::Trajectory;
use crate::strata_error::StrataError;

/// The equivalence experiment.
pub(super) const EQUIVALENCE: Experiment = Experiment {
    id: "equations-equivalence",
    title: "Plants written as equations against the built-in plants: CSTR model, EPSAC Fig. 2 and LMGA Fig. 6 closed loops",
    run,
};

const CSTR_EQUATIONS: &str = include_str!("../../../../scenarios/equations/cstr_epsac_fig2.toml");
const CSTR_BUILTIN: &str = include_str!("../../../../scenarios/cstr/epsac_fig2.toml");
const TWO_TANK_EQUATIONS: &str =
    include_str!("../../../../scenarios/equations/two_tank_fig06.toml");
const TWO_TANK_BUILTIN: &str = include_str!("../../../../scenarios/two_tank/fig06.toml");

/// Model quantities (steady states, Jacobians, step responses) must agree to this relative
/// deviation: the two models evaluate the same formulas, so only the rounding of differently
/// ordered operations may differ.
const MODEL_TOLERANCE: f64 = 1e-12;
/// Closed loops must agree to this relative deviation at every sample.
const CLOSED_LOOP_TOLERANCE: f64 = 1e-9;

/// Largest relative deviation of `measured` from `reference` (absolute where the reference
/// is 0; infinite where one is NaN and the other not).
fn deviation(measured: &[f64], reference: &[f64]) -> f64 {
    // Two runs of different length, or nothing to compare, are not the same run.
    if measured.len() != reference.len() || measured.is_empty() {
        return f64::INFINITY;
    }
    measured
        .iter()
        .zip(reference)
        .map(|(m, r)| {
            if m.to_bits() == r.to_bits() {
                0.0
            } else if r.abs() > 0.0 {
                (m - r).abs() / r.abs()
            } else {
                m.abs()
            }
        })
        .map(|d| if d.is_nan() { f64::INFINITY } else { d })
        .fold(0.0, f64::max)
}

fn flatten(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// Every recorded number of a run: states, outputs and inputs of each sample, the final state.
fn recorded(trajectory: &Trajectory) -> Vec<f64> {
    let mut out = Vec::new();
    for s in &trajectory.steps {
        out.extend_from_slice(&s.state);
        out.extend_from_slice(&s.outputs);
        out.extend_from_slice(&s.input);
    }
    out.extend_from_slice(&trajectory.final_state);
    out
}

fn equation_cstr(text: &str) -> Result<ContinuousEquations, StrataError> {
    let scenario = Scenario::from_toml_str(text, "cstr_epsac_fig2.toml")?;
    let model = scenario
        .equations()?
        .ok_or_else(|| ModelError::InvalidSetting {
            field: "plant.kind".into(),
            value: "a built-in plant".into(),
            accepted: "the CSTR written as equations".into(),
        })?;
    Ok(ContinuousEquations::new(model)?)
}

/// Compares the CSTR written as `equations_text` with the built-in CSTR.
fn model_checks(result: &mut ExperimentResult, equations_text: &str) -> Result<(), StrataError> {
    let builtin = Cstr::default();
    let equations = equation_cstr(equations_text)?;
    for (i, (u, _)) in CSTR_STEADY_STATES.iter().enumerate() {
        let settings = NewtonSettings::default();
        let a = steady_state(&builtin, u, &CSTR_ROUNDED_OPERATING_POINT, settings);
        let b = steady_state(&equations, u, &CSTR_ROUNDED_OPERATING_POINT, settings);
        result.checks.push(
            Check::at_most(
                &format!("cstr-equations/steady-state-{}", i + 1),
                MODEL_TOLERANCE,
                deviation(&b.state, &a.state),
            )
            .with_detail(format!(
                "u = ({}, {}): Newton from (2.14, 1.09, 114.2, 112.9) on both models ({} and {} iterations); max relative deviation of the equation model's steady state from the built-in one",
                u[0], u[1], b.iterations, a.iterations
            )),
        );
    }
    let (u0, x0) = CSTR_STEADY_STATES[0];
    let (a_builtin, b_builtin) = continuous_jacobians(&builtin, &x0, &u0);
    let (a_equations, b_equations) = continuous_jacobians(&equations, &x0, &u0);
    for (label, measured, reference) in [
        ("A", &a_equations, &a_builtin),
        ("B", &b_equations, &b_builtin),
    ] {
        result.checks.push(
            Check::at_most(
                &format!("cstr-equations/linearisation/{label}"),
                MODEL_TOLERANCE,
                deviation(&flatten(measured), &flatten(reference)),
            )
            .with_detail(format!(
                "exact (dual-number) {label} of ẋ = f(x, u) at the operating point: max relative deviation over the entries (absolute for zero entries)"
            )),
        );
    }
    let hours = 20.0 / builtin.info().seconds_per_time_unit;
    let c_b = [0.0, 1.0, 0.0, 0.0];
    let equation_plant = Scenario::from_toml_str(equations_text, "cstr_epsac_fig2.toml")?
        .plant()?
        .model;
    let builtin_plant = Scenario::from_toml_str(CSTR_BUILTIN, "epsac_fig2.toml")?
        .plant()?
        .model;
    for (input, name, size) in [(0, "dilution", 1.0), (1, "Q_K", 100.0)] {
        let linear = deviation(
            &zoh_step_response(&a_equations, &b_equations, &c_b, input, hours, 5),
            &zoh_step_response(&a_builtin, &b_builtin, &c_b, input, hours, 5),
        );
        result.checks.push(
            Check::at_most(
                &format!("cstr-equations/step-response-c_B/{name}/linear"),
                MODEL_TOLERANCE,
                linear,
            )
            .with_detail("k = 1..5 at Ts = 20 s, zero-order hold of each model's linearisation; max relative deviation"),
        );
        let nonlinear = deviation(
            &discrete_step_response(equation_plant.as_ref(), &x0, &u0, input, 1, size, 20),
            &discrete_step_response(builtin_plant.as_ref(), &x0, &u0, input, 1, size, 20),
        );
        result.checks.push(
            Check::at_most(
                &format!("cstr-equations/step-response-c_B/{name}/nonlinear"),
                MODEL_TOLERANCE,
                nonlinear,
            )
            .with_detail(format!(
                "c_B response of the controllers' models (RK4, 4 substeps, Ts = 20 s) to a step of {size} in {name}, 20 samples; max relative deviation"
            )),
        );
    }
    Ok(())
}

fn closed_loop(
    result: &mut ExperimentResult,
    name: &str,
    equations: (&str, &str),
    builtin: (&str, &str),
    why: &str,
) -> Result<(), StrataError> {
    let mut runs = Vec::new();
    for (text, file) in [equations, builtin] {
        let mut built = Scenario::from_toml_str(text, file)?.build()?;
        let outcome = built.run(&mut |_, _| {});
        if let Some(error) = &outcome.error {
            result.checks.push(
                Check::holds(&format!("{name}/runs"), false)
                    .with_detail(format!("{file}: {error}"))
                    .chosen("both scenarios must run to their end"),
            );
            return Ok(());
        }
        if runs.is_empty() {
            result.figures.push(built.figure(name, &outcome));
        }
        runs.push(outcome.trajectory);
    }
    let (a, b) = (recorded(&runs[0]), recorded(&runs[1]));
    let differing = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count();
    let identical = a.len() == b.len() && differing == 0;
    result.checks.push(
        Check::at_most(
            &format!("{name}/max-relative-deviation"),
            CLOSED_LOOP_TOLERANCE,
            deviation(&a, &b),
        )
        .with_detail(format!(
            "{} samples; states, outputs and inputs of every sample and the final state, equation scenario against the built-in one: {}. {why}",
            runs[0].len(),
            if identical {
                format!("bit-identical (all {} numbers)", a.len())
            } else {
                format!("{differing} of {} numbers differ in their bits", a.len())
            }
        )),
    );
    Ok(())
}

fn run() -> Result<ExperimentResult, StrataError> {
    let mut result = ExperimentResult::default();
    model_checks(&mut result, CSTR_EQUATIONS)?;
    closed_loop(
        &mut result,
        "cstr-equations-epsac-fig2",
        (CSTR_EQUATIONS, "equations/cstr_epsac_fig2.toml"),
        (CSTR_BUILTIN, "cstr/epsac_fig2.toml"),
        "The expressions repeat the built-in right-hand side operation for operation (1/(ϑ + 273.15) as a reciprocal, constants folded as the built-in code folds them, the shared exp(E1/T) = exp(E2/T) found as a common subexpression), so every rounding is the same; the plant's \"+\" start is an event at t = 0, applied before the first sample.",
    )?;
    closed_loop(
        &mut result,
        "two-tank-equations-lmga-fig6",
        (TWO_TANK_EQUATIONS, "equations/two_tank_fig06.toml"),
        (TWO_TANK_BUILTIN, "two_tank/fig06.toml"),
        "The difference equations repeat the built-in update term by term (if() picks the same branch of the signed square root), so the GA, seeded alike, sees the same fitness values and makes the same choices.",
    )?;
    // The expected value of every comparison here is the built-in plant's own number; a check
    // that states its own source (a run that failed) keeps it.
    result.checks = std::mem::take(&mut result.checks)
        .into_iter()
        .map(|check| {
            if check.source.kind != SourceKind::Unstated {
                return check;
            }
            check.derived(
                "the built-in plant's number (crates/strata/src/plants): the same equations \
                 written in a scenario must reproduce it (the bound is chosen: 1e-12 relative \
                 for the model, 1e-9 for the closed loops)",
            )
        })
        .collect();
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_constant_fails_the_model_checks() {
        let mut result = ExperimentResult::default();
        let changed = CSTR_EQUATIONS.replace("theta + 273.15", "theta + 273.16");
        model_checks(&mut result, &changed).unwrap();
        // B = ∂f/∂u does not involve the Kelvin offset; every other check sees it.
        for check in &result.checks {
            let expected = check.name.ends_with("linearisation/B");
            assert_eq!(check.pass, expected, "{check:?}");
        }
    }

    #[test]
    fn a_changed_parameter_fails_the_closed_loop_check() {
        let mut result = ExperimentResult::default();
        let changed = TWO_TANK_EQUATIONS.replace("b = 0.2232", "b = 0.22320001");
        closed_loop(
            &mut result,
            "changed",
            (&changed, "changed.toml"),
            (TWO_TANK_BUILTIN, "fig06.toml"),
            "",
        )
        .unwrap();
        assert_eq!(result.checks.len(), 1);
        assert!(!result.checks[0].pass, "{:?}", result.checks[0]);
    }

    #[test]
    fn deviation_is_relative_absolute_at_zero_and_infinite_for_nan() {
        assert_eq!(
            deviation(&[1.0, 0.0], &[1.0, 0.0]).to_bits(),
            0.0f64.to_bits()
        );
        assert!((deviation(&[2.0], &[1.0]) - 1.0).abs() < 1e-15);
        assert!((deviation(&[1e-3], &[0.0]) - 1e-3).abs() < 1e-15);
        assert!(deviation(&[f64::NAN], &[1.0]).is_infinite());
        assert!(deviation(&[1.0], &[1.0, 2.0]).is_infinite());
    }
}
