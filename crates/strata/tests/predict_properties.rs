//! The shared prediction layer: exact output sensitivities, and the adjoint and forward
//! gradients of the tracking objective, against central finite differences of the rollout
//! (relative 1e-6) for all three plants and every parametrisation; the two exact forms of `G`
//! (tangents through the integrator, products of the step Jacobians) against each other; the
//! projection onto the bounds always feasible and idempotent; the rollout taken with the step
//! Jacobians in one pass the rollout itself.

use proptest::prelude::*;
use strata::model::DiscreteModel;
use strata::parametrize::{ControlHorizon, Parametrization};
use strata::plants::{PlantKind, PlantSpec};
use strata::predict::{
    GradientBuffers, GradientMethod, MovePlan, PredictionDims, SensitivityBuffers,
    SensitivityMethod, StepJacobians, TrackingTerms, output_sensitivities,
    output_sensitivities_from_jacobians, rollout, tracking_gradient,
    tracking_gradient_from_jacobians, tracking_gradient_from_sensitivities,
};
use strata::problem::{Bounds, Horizon, Interval, Tracking};

/// Relative agreement of the exact sensitivities with central differences (SPEC: exact
/// Jacobians through the integrator; the difference quotient's own error is ~h² ≈ 1e-10
/// relative with h = 1e-5 of the input's scale).
const RELATIVE: f64 = 1e-6;

fn plans(inputs: usize) -> Vec<(&'static str, MovePlan)> {
    let horizon = Horizon::new(6, 2);
    let mut out = vec![
        (
            "control horizon",
            MovePlan::new(&Parametrization::default(), &horizon, inputs),
        ),
        (
            "move blocking b = 2",
            MovePlan::new(
                &Parametrization::ControlHorizon(ControlHorizon { block: 2 }),
                &horizon,
                inputs,
            ),
        ),
        (
            "stair-like β = 0.85",
            MovePlan::new(&Parametrization::stair_like(0.85), &horizon, inputs),
        ),
    ];
    out.push((
        "stair-like β = 1.2",
        MovePlan::new(&Parametrization::stair_like(1.2), &horizon, inputs),
    ));
    // As many moves as samples: more decisions than the n + m directions of [A | B], so the
    // exact LTV `G` is formed from the step Jacobians instead of tangents of every decision.
    out.push((
        "control horizon Nu = N2",
        MovePlan::new(&Parametrization::default(), &Horizon::new(6, 6), inputs),
    ));
    out
}

/// The dimensions, states and outputs of the rollout of `u` from `x0`.
fn base_rollout(
    model: &dyn DiscreteModel,
    plan: &MovePlan,
    x0: &[f64],
    u: &[f64],
) -> (PredictionDims, Vec<f64>, Vec<f64>) {
    let d = PredictionDims::new(model, plan);
    let mut states = vec![0.0; (d.n2 + 1) * d.n];
    let mut outputs = vec![0.0; d.n2 * d.p];
    assert!(rollout(model, x0, u, &mut states, &mut outputs));
    (d, states, outputs)
}

/// `G` from step Jacobians taken explicitly.
fn from_jacobians(
    model: &dyn DiscreteModel,
    plan: &MovePlan,
    x0: &[f64],
    base: &[f64],
) -> Vec<f64> {
    let (d, states, _) = base_rollout(model, plan, x0, base);
    let mut jacobians = StepJacobians::new(d);
    assert!(jacobians.compute(model, &states, base));
    let mut buffers = SensitivityBuffers::new(d);
    let mut g = vec![0.0; d.rows() * d.cols()];
    assert!(output_sensitivities_from_jacobians(
        plan,
        &jacobians,
        &mut buffers,
        &mut g
    ));
    g
}

/// Central differences of the rollout's outputs along each decision of the level form.
fn finite_difference(
    model: &dyn DiscreteModel,
    plan: &MovePlan,
    x0: &[f64],
    base: &[f64],
    scales: &[f64],
) -> Vec<f64> {
    let d = PredictionDims::new(model, plan);
    let cols = d.cols();
    let mut g = vec![0.0; d.rows() * cols];
    let mut states = vec![0.0; (d.n2 + 1) * d.n];
    let (mut plus, mut minus) = (vec![0.0; d.n2 * d.p], vec![0.0; d.n2 * d.p]);
    for q in 0..d.moves {
        for l in 0..d.m {
            let h = 1e-5 * scales[l];
            let mut shifted = |sign: f64, out: &mut [f64]| {
                let mut u = base.to_vec();
                for k in 0..d.n2 {
                    u[k * d.m + l] += sign * h * plan.level_weight(l, k, q);
                }
                assert!(rollout(model, x0, &u, &mut states, out));
            };
            shifted(1.0, &mut plus);
            shifted(-1.0, &mut minus);
            for k in d.n1..=d.n2 {
                for i in 0..d.p {
                    let at = (k - 1) * d.p + i;
                    g[((k - d.n1) * d.p + i) * cols + q * d.m + l] =
                        (plus[at] - minus[at]) / (2.0 * h);
                }
            }
        }
    }
    g
}

fn exact(
    model: &dyn DiscreteModel,
    plan: &MovePlan,
    method: SensitivityMethod,
    x0: &[f64],
    base: &[f64],
    scales: &[f64],
) -> Vec<f64> {
    let (d, states, outputs) = base_rollout(model, plan, x0, base);
    let mut buffers = SensitivityBuffers::new(d);
    let mut g = vec![0.0; d.rows() * d.cols()];
    let steps: Vec<f64> = scales.iter().map(|s| 1e-7 * s).collect();
    assert!(output_sensitivities(
        model,
        plan,
        method,
        &states,
        base,
        &outputs,
        &steps,
        &mut buffers,
        &mut g
    ));
    g
}

/// The largest difference per column, relative to the column's largest entry.
fn worst_relative(a: &[f64], b: &[f64], cols: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for c in 0..cols {
        let column = |m: &[f64]| m.iter().skip(c).step_by(cols).copied().collect::<Vec<_>>();
        let (ca, cb) = (column(a), column(b));
        let scale = ca.iter().fold(0.0f64, |s, v| s.max(v.abs())).max(1e-300);
        for (x, y) in ca.iter().zip(&cb) {
            let r = (x - y).abs() / scale;
            worst = if r.is_nan() {
                f64::INFINITY
            } else {
                worst.max(r)
            };
        }
    }
    worst
}

fn check(
    kind: PlantKind,
    x0: &[f64],
    base_input: &[f64],
    ramp: &[f64],
    scales: &[f64],
) -> Result<(), TestCaseError> {
    let model = PlantSpec::new(kind).build().expect("plant");
    let m = base_input.len();
    for (name, plan) in plans(m) {
        let n2 = plan.horizon().prediction;
        // A moving base plan: the base input plus a ramp.
        let base: Vec<f64> = (0..n2)
            .flat_map(|k| (0..m).map(move |l| base_input[l] + ramp[l] * k as f64))
            .collect();
        let cols = plan.decision_dim();
        let fd = finite_difference(model.as_ref(), &plan, x0, &base, scales);
        let ltv = exact(
            model.as_ref(),
            &plan,
            SensitivityMethod::Ltv,
            x0,
            &base,
            scales,
        );
        let r = worst_relative(&ltv, &fd, cols);
        prop_assert!(
            r < RELATIVE,
            "{kind:?}, {name}: exact LTV vs differences {r:e}"
        );
        // The products of the step Jacobians: what the LTV method itself does (bit for bit)
        // when the decisions outnumber the n + m directions, else the same G to rounding.
        let products = from_jacobians(model.as_ref(), &plan, x0, &base);
        let d = PredictionDims::new(model.as_ref(), &plan);
        if cols >= d.n + d.m {
            prop_assert!(
                products
                    .iter()
                    .zip(&ltv)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{kind:?}, {name}: the LTV G is not the product of the step Jacobians"
            );
        } else {
            let r = worst_relative(&products, &ltv, cols);
            prop_assert!(r < 1e-12, "{kind:?}, {name}: tangents vs products {r:e}");
        }
        // The forward-difference methods agree to their own step's accuracy.
        for method in [
            SensitivityMethod::LtvDirectional,
            SensitivityMethod::Perturbation,
        ] {
            let g = exact(model.as_ref(), &plan, method, x0, &base, scales);
            let r = worst_relative(&g, &fd, cols);
            prop_assert!(r < 1e-4, "{kind:?}, {name}, {method:?}: {r:e}");
        }
    }
    Ok(())
}

/// The tracking objective of a plan through the rollout.
fn objective(
    model: &dyn DiscreteModel,
    plan: &MovePlan,
    terms: &TrackingTerms<'_>,
    x0: &[f64],
    u: &[f64],
) -> f64 {
    let (d, _, mut outputs) = base_rollout(model, plan, x0, u);
    for y in outputs.chunks_exact_mut(d.p) {
        for (v, o) in y.iter_mut().zip(terms.offset) {
            *v += o;
        }
    }
    terms
        .tracking
        .cost(plan.horizon(), &outputs, u, terms.reference, terms.previous)
}

/// Adjoint and forward gradients of the objective against central differences.
fn check_gradient(
    kind: PlantKind,
    x0: &[f64],
    base_input: &[f64],
    ramp: &[f64],
    scales: &[f64],
    reference: &[f64],
) -> Result<(), TestCaseError> {
    let model = PlantSpec::new(kind).build().expect("plant");
    let (m, p) = (base_input.len(), reference.len());
    let tracking = Tracking {
        output_weights: (0..p).map(|i| 1.0 + i as f64).collect(),
        move_weights: scales.iter().map(|s| 0.01 / (s * s)).collect(),
        input_weights: scales.iter().map(|s| 0.001 / (s * s)).collect(),
        input_reference: base_input.to_vec(),
        terminal_weights: vec![2.0; p],
    };
    let offset: Vec<f64> = (0..p).map(|i| 0.01 * (i as f64 + 1.0)).collect();
    let previous: Vec<f64> = base_input
        .iter()
        .zip(scales)
        .map(|(u, s)| u - 0.01 * s)
        .collect();
    let terms = TrackingTerms {
        tracking: &tracking,
        reference,
        offset: &offset,
        previous: &previous,
    };
    for (name, plan) in plans(m) {
        let d = PredictionDims::new(model.as_ref(), &plan);
        let base: Vec<f64> = (0..d.n2)
            .flat_map(|k| (0..m).map(move |l| base_input[l] + ramp[l] * k as f64))
            .collect();
        let (_, states, outputs) = base_rollout(model.as_ref(), &plan, x0, &base);
        let mut buffers = GradientBuffers::new(d);
        let mut adjoint = vec![0.0; d.cols()];
        let mut forward = vec![0.0; d.cols()];
        for (method, out) in [
            (GradientMethod::Adjoint, &mut adjoint),
            (GradientMethod::Forward, &mut forward),
        ] {
            prop_assert!(tracking_gradient(
                model.as_ref(),
                &plan,
                method,
                &terms,
                &states,
                &base,
                &outputs,
                &mut buffers,
                out
            ));
        }
        // From a G computed beforehand (what the SQP does): the forward gradient bit for bit.
        let mut g = vec![0.0; d.rows() * d.cols()];
        let mut sensitivity_buffers = SensitivityBuffers::new(d);
        prop_assert!(output_sensitivities(
            model.as_ref(),
            &plan,
            SensitivityMethod::Ltv,
            &states,
            &base,
            &outputs,
            &[],
            &mut sensitivity_buffers,
            &mut g
        ));
        let mut from_g = vec![0.0; d.cols()];
        prop_assert!(tracking_gradient_from_sensitivities(
            model.as_ref(),
            &plan,
            &terms,
            &base,
            &outputs,
            &g,
            &mut buffers,
            &mut from_g
        ));
        // From the step Jacobians of that G (what the SQP does with the adjoint): the adjoint
        // gradient bit for bit.
        let mut jacobians = StepJacobians::new(d);
        prop_assert!(jacobians.compute(model.as_ref(), &states, &base));
        let mut from_jacobians = vec![0.0; d.cols()];
        prop_assert!(tracking_gradient_from_jacobians(
            &plan,
            &terms,
            &base,
            &outputs,
            &jacobians,
            &mut buffers,
            &mut from_jacobians
        ));
        for (a, b) in from_jacobians.iter().zip(&adjoint) {
            prop_assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{:?}, {}: {} vs {}",
                kind,
                name,
                a,
                b
            );
        }
        for (a, b) in from_g.iter().zip(&forward) {
            prop_assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{:?}, {}: {} vs {}",
                kind,
                name,
                a,
                b
            );
        }
        let scale = adjoint
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()))
            .max(1e-300);
        for q in 0..d.moves {
            for l in 0..m {
                let col = q * m + l;
                let h = 1e-5 * scales[l];
                let shifted = |sign: f64| {
                    let mut u = base.clone();
                    for k in 0..d.n2 {
                        u[k * m + l] += sign * h * plan.level_weight(l, k, q);
                    }
                    objective(model.as_ref(), &plan, &terms, x0, &u)
                };
                let fd = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
                let (ra, rf) = (
                    (adjoint[col] - fd).abs() / scale,
                    (forward[col] - fd).abs() / scale,
                );
                prop_assert!(
                    ra < RELATIVE,
                    "{kind:?}, {name}, decision {col}: adjoint {} vs differences {fd} ({ra:e})",
                    adjoint[col]
                );
                prop_assert!(
                    rf < RELATIVE,
                    "{kind:?}, {name}, decision {col}: forward {} vs differences {fd} ({rf:e})",
                    forward[col]
                );
                prop_assert!(
                    (adjoint[col] - forward[col]).abs() <= 1e-9 * scale,
                    "adjoint {} forward {}",
                    adjoint[col],
                    forward[col]
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn two_tank_gradients_match_differences(
        y1 in 55.0..80.0f64, y2 in 10.0..40.0f64, u in 25.0..70.0f64, ramp in -0.5..0.5f64,
    ) {
        check_gradient(PlantKind::TwoTank, &[y1, y2], &[u], &[ramp], &[60.0], &[f64::NAN, 30.0])?;
    }

    #[test]
    fn robot_gradients_match_differences(
        phi in 0.0..3.0f64, r in 0.3..0.9f64, dphi in -1.0..1.0f64, dr in -0.5..0.5f64,
        t1 in -15.0..15.0f64, t2 in -8.0..8.0f64, ramp in -1.0..1.0f64,
    ) {
        check_gradient(
            PlantKind::Robot, &[phi, r, dphi, dr], &[t1, t2], &[ramp, -ramp], &[40.0, 20.0],
            &[1.5, 0.8],
        )?;
    }

    #[test]
    fn cstr_gradients_match_differences(
        ca in 2.0..3.0f64, cb in 0.9..1.1f64, theta in 105.0..115.0f64, theta_k in 100.0..113.0f64,
        dilution in 8.0..25.0f64, q in -4000.0..-500.0f64, ramp in -0.5..0.5f64,
    ) {
        check_gradient(
            PlantKind::Cstr,
            &[ca, cb, theta, theta_k],
            &[dilution, q],
            &[ramp, 100.0 * ramp],
            &[32.0, 9000.0],
            &[f64::NAN, 0.8, 110.0, f64::NAN],
        )?;
    }

    #[test]
    fn two_tank_sensitivities_match_differences(
        y1 in 55.0..80.0f64, y2 in 10.0..40.0f64, u in 25.0..70.0f64, ramp in -0.5..0.5f64,
    ) {
        check(PlantKind::TwoTank, &[y1, y2], &[u], &[ramp], &[60.0])?;
    }

    #[test]
    fn robot_sensitivities_match_differences(
        phi in 0.0..3.0f64, r in 0.3..0.9f64, dphi in -1.0..1.0f64, dr in -0.5..0.5f64,
        t1 in -15.0..15.0f64, t2 in -8.0..8.0f64, ramp in -1.0..1.0f64,
    ) {
        check(PlantKind::Robot, &[phi, r, dphi, dr], &[t1, t2], &[ramp, -ramp], &[40.0, 20.0])?;
    }

    #[test]
    fn cstr_sensitivities_match_differences(
        ca in 2.0..3.0f64, cb in 0.9..1.1f64, theta in 105.0..115.0f64, theta_k in 100.0..113.0f64,
        dilution in 8.0..25.0f64, q in -4000.0..-500.0f64, ramp in -0.5..0.5f64,
    ) {
        check(
            PlantKind::Cstr,
            &[ca, cb, theta, theta_k],
            &[dilution, q],
            &[ramp, 100.0 * ramp],
            &[32.0, 9000.0],
        )?;
    }

    #[test]
    fn projection_is_feasible_and_idempotent(
        low in -50.0..50.0f64, width in 0.0..100.0f64,
        rate_low in -10.0..=0.0f64, rate_high in 0.0..10.0f64,
        previous in -200.0..200.0f64, candidate in -300.0..300.0f64,
    ) {
        let bounds = Bounds {
            input: vec![Interval::new(low, low + width).expect("interval")],
            input_rate: vec![Interval::new(rate_low, rate_high).expect("interval")],
            output: vec![],
        };
        let mut out = [0.0];
        bounds.project(&[previous], &[candidate], &mut out);
        let u = out[0];
        prop_assert!(bounds.input[0].contains(u, 0.0), "{u} outside the input bounds");
        let reachable = bounds.input[0].intersect(&Interval {
            low: previous + rate_low,
            high: previous + rate_high,
        });
        if reachable.is_some() {
            prop_assert!(bounds.input_rate[0].contains(u - previous, 1e-9), "move {}", u - previous);
        }
        let mut again = [0.0];
        bounds.project(&[previous], &out, &mut again);
        prop_assert_eq!(again[0].to_bits(), u.to_bits());
        // A candidate that is already feasible is kept.
        if let Some(r) = reachable {
            let inside = r.clamp(candidate);
            bounds.project(&[previous], &[inside], &mut again);
            prop_assert_eq!(again[0].to_bits(), inside.to_bits());
        }
    }
}

/// The level form's weights are the derivatives of the move form's plan (unbounded, so
/// nothing is clipped): for the stair-like plan directly; for a control horizon after the
/// change of variables `level_q = Σ_{j≤q} move_j` (a level is the input held from its move on).
#[test]
fn level_weights_are_the_derivatives_of_the_move_plan() {
    let bounds = Bounds {
        input: vec![Interval::UNBOUNDED],
        input_rate: vec![Interval::UNBOUNDED],
        output: vec![],
    };
    let n2 = 7;
    for (name, plan) in plans(1) {
        let plan = MovePlan::new(plan.parametrization(), &Horizon::new(n2, 2), 1);
        let moves = plan.moves_per_input();
        let base = vec![0.3; moves];
        let mut at = vec![0.0; n2];
        plan.plan(&base, &[1.0], &bounds, n2, &mut at);
        for q in 0..moves {
            // Raise level q by one: move q by +1 and the next move by −1.
            let mut shifted = base.clone();
            shifted[q] += 1.0;
            if q + 1 < moves {
                shifted[q + 1] -= 1.0;
            }
            let mut after = vec![0.0; n2];
            plan.plan(&shifted, &[1.0], &bounds, n2, &mut after);
            for k in 0..n2 {
                let derivative = after[k] - at[k];
                let weight = plan.level_weight(0, k, q);
                assert!(
                    (derivative - weight).abs() < 1e-12,
                    "{name}: sample {k}, decision {q}: plan {derivative} vs weight {weight}"
                );
            }
        }
    }
}

/// The rollout and step Jacobians of one pass (`StepJacobians::rollout_and_compute`) against
/// `rollout` and `compute`: the states and the Jacobians bit for bit on the CSTR and the two
/// tanks, whose equations divide by plain numbers only; on the robot, which divides by a
/// function of the state (num-dual forms that quotient as `a·(1/b)`), the states to rounding.
#[test]
fn one_pass_rollout_is_the_rollout() {
    let cases: [(PlantKind, &[f64], &[f64], bool); 3] = [
        (
            PlantKind::Cstr,
            &[2.14, 1.09, 114.2, 112.9],
            &[14.19, -1113.5],
            true,
        ),
        (PlantKind::TwoTank, &[60.0, 30.0], &[50.0], true),
        (
            PlantKind::Robot,
            &[0.3, 0.6, 0.2, -0.1],
            &[5.0, -2.0],
            false,
        ),
    ];
    for (kind, x0, u0, bitwise) in cases {
        let model = PlantSpec::new(kind).build().expect("plant");
        let m = u0.len();
        let plan = MovePlan::new(&Parametrization::default(), &Horizon::new(8, 8), m);
        let base: Vec<f64> = (0..8)
            .flat_map(|k| (0..m).map(move |l| u0[l] * (1.0 + 0.05 * k as f64)))
            .collect();
        let (d, states, outputs) = base_rollout(model.as_ref(), &plan, x0, &base);
        let mut separate = StepJacobians::new(d);
        assert!(separate.compute(model.as_ref(), &states, &base));
        let mut fused = StepJacobians::new(d);
        let mut fused_states = vec![f64::NAN; states.len()];
        let mut fused_outputs = vec![f64::NAN; outputs.len()];
        assert_eq!(
            fused.rollout_and_compute(
                model.as_ref(),
                x0,
                &base,
                &mut fused_states,
                &mut fused_outputs
            ),
            (true, true)
        );
        if bitwise {
            assert_eq!(states, fused_states, "{kind:?}");
            assert_eq!(outputs, fused_outputs, "{kind:?}");
            for k in 0..d.n2 {
                assert_eq!(
                    separate.state_and_input(k),
                    fused.state_and_input(k),
                    "{kind:?} k = {k}"
                );
            }
        } else {
            let largest = states
                .iter()
                .zip(&fused_states)
                .chain(outputs.iter().zip(&fused_outputs))
                .map(|(a, b)| (a - b).abs() / a.abs().max(1.0))
                .fold(f64::NAN, f64::max);
            assert!(largest < 1e-14, "{kind:?}: {largest}");
        }
    }
}
