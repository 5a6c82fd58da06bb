//! The matrix `G` of `Y = Ȳ + G·U` (SPEC B.3) along an arbitrary base plan, computed here from
//! the model's `step`, `jacobians` and `output_jacobian` only, so that LTI, LTV and perturbation
//! can be compared on a moving trajectory with an input plan that is not held.
//!
//! Layout as in the controller: row `(k − 1)·p + i` for output `i` at `t+k`, `k = 1..N2`
//! (N1 = 1); column `j·m + l` for the move `δu_l(t+j)`, `j = 0..Nu−1`; moves `j < Nu−1` act at
//! `t+j` only, the last one is held from `t+Nu−1` on.

use nalgebra::{DMatrix, DVector};

use crate::model::DiscreteModel;

/// How `G` is obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum PlanSensitivity {
    /// One linearisation at `(x(t), u_base(t))`, used for the whole horizon.
    Lti,
    /// Linearisations `A_k, B_k, C_k` along the base trajectory.
    Ltv,
    /// Central differences of the nonlinear model, step `relative·max(|u_l(t)|, 1)` per input.
    Central {
        /// Relative perturbation step.
        relative: f64,
    },
}

/// Horizons of a plan comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Horizons {
    /// Prediction horizon N2 (samples).
    pub prediction: usize,
    /// Control horizon Nu (move blocks).
    pub control: usize,
}

impl Horizons {
    fn block(self, k: usize) -> usize {
        k.min(self.control - 1)
    }
}

/// Simulates `plan` (`m` values per sample, `N2` samples) from `x0`: states `x_0..x_N2`.
fn states_along(model: &dyn DiscreteModel, x0: &[f64], plan: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut states = vec![x0.to_vec()];
    for u in plan {
        let next = model.next_state(states.last().map_or(x0, |x| x.as_slice()), u);
        states.push(next);
    }
    states
}

/// `G` for `plan` from `x0` (see the module documentation for the layout); entries are NaN
/// where the model leaves the finite range, so a comparison built on them fails.
pub(super) fn plan_matrix(
    model: &dyn DiscreteModel,
    x0: &[f64],
    plan: &[Vec<f64>],
    horizons: Horizons,
    method: PlanSensitivity,
) -> DMatrix<f64> {
    let info = model.info();
    let (n, m, p) = (info.state_dim(), info.input_dim(), info.output_dim());
    let cols = horizons.control * m;
    let rows = horizons.prediction * p;
    let mut g = DMatrix::from_element(rows, cols, f64::NAN);
    if plan.len() != horizons.prediction || horizons.control == 0 {
        return g;
    }
    let states = states_along(model, x0, plan);
    match method {
        PlanSensitivity::Lti | PlanSensitivity::Ltv => {
            let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
            let mut c = DMatrix::zeros(p, n);
            let mut s = DMatrix::<f64>::zeros(n, cols);
            if method == PlanSensitivity::Lti {
                model.jacobians(x0, &plan[0], &mut a, &mut b);
                model.output_jacobian(x0, &mut c);
            }
            for k in 0..horizons.prediction {
                if method == PlanSensitivity::Ltv {
                    model.jacobians(&states[k], &plan[k], &mut a, &mut b);
                    model.output_jacobian(&states[k + 1], &mut c);
                }
                let mut e = DMatrix::<f64>::zeros(m, cols);
                for l in 0..m {
                    e[(l, horizons.block(k) * m + l)] = 1.0;
                }
                s = &a * &s + &b * e;
                g.view_mut((k * p, 0), (p, cols)).copy_from(&(&c * &s));
            }
        }
        PlanSensitivity::Central { relative } => {
            for j in 0..horizons.control {
                for l in 0..m {
                    let h = relative * plan[0][l].abs().max(1.0);
                    let shifted = |sign: f64| -> Vec<Vec<f64>> {
                        plan.iter()
                            .enumerate()
                            .map(|(k, u)| {
                                let mut u = u.clone();
                                if horizons.block(k) == j {
                                    u[l] += sign * h;
                                }
                                u
                            })
                            .collect()
                    };
                    let up = states_along(model, x0, &shifted(1.0));
                    let down = states_along(model, x0, &shifted(-1.0));
                    for k in 0..horizons.prediction {
                        let yu = DVector::from_vec(model.output_vec(&up[k + 1]));
                        let yd = DVector::from_vec(model.output_vec(&down[k + 1]));
                        let column = (yu - yd) / (2.0 * h);
                        g.view_mut((k * p, j * m + l), (p, 1)).copy_from(&column);
                    }
                }
            }
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::reduce::max_abs;
    use crate::control::SensitivityMethod;
    use crate::control::epsac::prediction_matrix;
    use crate::plants::{PlantKind, PlantSpec};
    use crate::problem::Horizon;

    /// With a held plan the construction here must agree with the controller's.
    #[test]
    fn held_plan_agrees_with_the_controller_construction() {
        let model = PlantSpec::new(PlantKind::Robot).build().unwrap();
        let x0 = [0.5, 0.6, 2.0, 0.5];
        let u0 = [5.0, 2.0];
        let horizons = Horizons {
            prediction: 6,
            control: 2,
        };
        let cost = Horizon::new(6, 2);
        let plan = vec![u0.to_vec(); 6];
        for (own, theirs) in [
            (PlanSensitivity::Lti, SensitivityMethod::Lti),
            (PlanSensitivity::Ltv, SensitivityMethod::Ltv),
        ] {
            let a = plan_matrix(model.as_ref(), &x0, &plan, horizons, own);
            let b = prediction_matrix(model.as_ref(), &x0, &u0, &cost, theirs, 1e-6).unwrap();
            let worst = max_abs(a.iter().zip(b.iter()).map(|(x, y)| x - y));
            assert!(worst < 1e-12, "{own:?}: {worst:e}");
        }
    }

    #[test]
    fn a_wrong_plan_length_gives_nan() {
        let model = PlantSpec::new(PlantKind::Robot).build().unwrap();
        let g = plan_matrix(
            model.as_ref(),
            &[0.0; 4],
            &[vec![0.0; 2]],
            Horizons {
                prediction: 3,
                control: 1,
            },
            PlanSensitivity::Ltv,
        );
        assert!(g.iter().all(|v| v.is_nan()));
    }
}
