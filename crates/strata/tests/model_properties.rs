//! Exact (dual-number) Jacobians equal finite differences at random points for every plant, and
//! RK4 is fourth order.

use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use strata::model::DiscreteModel;
use strata::plants::{PlantKind, PlantSpec};

/// Central differences with a relative step of 6e-6 leave an error of order h² ≈ 4e-11 times the
/// third derivative plus rounding ε/h ≈ 4e-11 relative; 1e-6 relative (plus an absolute floor of
/// 1e-7 times the column scale) leaves a wide margin while still catching any wrong derivative.
const JACOBIAN_RELATIVE_TOLERANCE: f64 = 1e-6;

/// `scale`: typical magnitudes of the states then the inputs, for the finite-difference steps.
fn compare(
    model: &dyn DiscreteModel,
    x: &[f64],
    u: &[f64],
    scale: &[f64],
) -> Result<(), TestCaseError> {
    let n = x.len();
    let m = u.len();
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
    let (mut a_fd, mut b_fd) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
    model.jacobians(x, u, &mut a, &mut b);
    let (x_scale, u_scale) = scale.split_at(n);
    strata::model::finite_difference_jacobians_scaled(
        model, x, u, x_scale, u_scale, &mut a_fd, &mut b_fd,
    );
    for (exact, fd) in [(&a, &a_fd), (&b, &b_fd)] {
        for j in 0..exact.ncols() {
            let scale = exact.column(j).amax().max(1e-300);
            for i in 0..exact.nrows() {
                let (e, f) = (exact[(i, j)], fd[(i, j)]);
                prop_assert!(e.is_finite());
                prop_assert!(
                    (e - f).abs() <= JACOBIAN_RELATIVE_TOLERANCE * e.abs() + 1e-7 * scale,
                    "entry ({}, {}) exact {} vs finite differences {}",
                    i,
                    j,
                    e,
                    f
                );
            }
        }
    }
    let p = model.info().output_dim();
    let (mut c, mut c_fd) = (DMatrix::zeros(p, n), DMatrix::zeros(p, n));
    model.output_jacobian(x, &mut c);
    strata::model::finite_difference_output_jacobian(model, x, &mut c_fd);
    prop_assert!((c - c_fd).amax() <= 1e-8);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: RngSeed::Fixed(20021),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn two_tank_jacobians(y1 in 5.0..95.0f64, gap in 1.0..40.0f64, below in any::<bool>(), u in 20.0..80.0f64) {
        let y2 = if below { (y1 - gap).max(0.5) } else { (y1 + gap).min(99.0) };
        prop_assume!((y1 - y2).abs() > 0.5);
        let model = PlantSpec::new(PlantKind::TwoTank).build().unwrap();
        compare(model.as_ref(), &[y1, y2], &[u], &[100.0, 100.0, 100.0])?;
        let sequential = PlantSpec::new(PlantKind::TwoTank).with_parameter("sequential_update", 1.0).build().unwrap();
        let mut next = [0.0; 2];
        sequential.step(&[y1, y2], &[u], &mut next);
        prop_assume!((next[0] - y2).abs() > 0.5);
        compare(sequential.as_ref(), &[y1, y2], &[u], &[100.0, 100.0, 100.0])?;
    }

    #[test]
    fn robot_jacobians(phi in 0.0..4.7f64, r in 0.27..1.0f64, dphi in -2.0..2.0f64, dr in -1.0..1.0f64,
                       t1 in -20.0..20.0f64, t2 in -10.0..10.0f64) {
        let model = PlantSpec::new(PlantKind::Robot).build().unwrap();
        compare(model.as_ref(), &[phi, r, dphi, dr], &[t1, t2], &[1.0, 1.0, 1.0, 1.0, 20.0, 10.0])?;
    }

    #[test]
    fn cstr_jacobians(ca in 1.0..4.0f64, cb in 0.5..1.2f64, theta in 95.0..120.0f64, theta_k in 90.0..115.0f64,
                      dilution in 3.0..35.0f64, q in -9000.0..0.0f64) {
        let model = PlantSpec::new(PlantKind::Cstr).build().unwrap();
        compare(model.as_ref(), &[ca, cb, theta, theta_k], &[dilution, q], &[4.0, 1.2, 120.0, 115.0, 35.0, 9000.0])?;
    }
}

fn one_sample_error(kind: PlantKind, x: &[f64], u: &[f64], substeps: usize) -> f64 {
    let reference = PlantSpec::new(kind).with_substeps(1024).build().unwrap();
    let model = PlantSpec::new(kind)
        .with_substeps(substeps)
        .build()
        .unwrap();
    let exact = reference.next_state(x, u);
    let approx = model.next_state(x, u);
    exact
        .iter()
        .zip(&approx)
        .map(|(e, a)| (e - a).abs())
        .fold(0.0, f64::max)
}

/// Halving the RK4 step divides the one-sample error by 2⁴ = 16 in the asymptotic range; 12 to
/// 20 allows for the next term of the error expansion.
fn assert_fourth_order(kind: PlantKind, x: &[f64], u: &[f64]) {
    let errors: Vec<f64> = [1, 2, 4, 8]
        .iter()
        .map(|&s| one_sample_error(kind, x, u, s))
        .collect();
    for w in errors.windows(2).skip(1) {
        let ratio = w[0] / w[1];
        assert!(
            (12.0..20.0).contains(&ratio),
            "{kind:?}: error ratio {ratio} for halved step (errors {errors:?})"
        );
    }
}

#[test]
fn rk4_is_fourth_order_on_the_robot() {
    assert_fourth_order(PlantKind::Robot, &[0.3, 0.6, 1.5, -0.4], &[15.0, -5.0]);
}

#[test]
fn rk4_is_fourth_order_on_the_cstr() {
    assert_fourth_order(PlantKind::Cstr, &[2.5, 0.9, 110.0, 105.0], &[20.0, -3000.0]);
}

/// The vector-dual tangent propagation equals `A·S + B·E` formed from the exact Jacobians, for
/// every number of directions (chunks of 1, 2 and 4, with padding) and every plant.
#[test]
fn step_tangents_equal_jacobian_products() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let cases: [(PlantKind, Vec<f64>, Vec<f64>); 3] = [
        (PlantKind::TwoTank, vec![50.0, 30.0], vec![60.0]),
        (PlantKind::Robot, vec![0.4, 0.6, 0.3, -0.2], vec![5.0, -1.0]),
        (
            PlantKind::Cstr,
            vec![2.3, 1.0, 110.0, 105.0],
            vec![18.0, -2500.0],
        ),
    ];
    for (kind, x, u) in cases {
        let model = PlantSpec::new(kind).build().unwrap();
        let (n, m) = (x.len(), u.len());
        let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
        model.jacobians(&x, &u, &mut a, &mut b);
        let base = model.next_state(&x, &u);
        for directions in 0..=9 {
            let s: Vec<f64> = (0..n * directions)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let e: Vec<f64> = (0..m * directions)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let mut x_next = vec![0.0; n];
            let mut t = vec![0.0; n * directions];
            model.step_tangents(&x, &u, &s, &e, directions, &mut x_next, &mut t);
            for i in 0..n {
                assert!((x_next[i] - base[i]).abs() <= 1e-12 * base[i].abs().max(1.0));
                for c in 0..directions {
                    let mut expected = 0.0;
                    for q in 0..n {
                        expected += a[(i, q)] * s[q * directions + c];
                    }
                    for l in 0..m {
                        expected += b[(i, l)] * e[l * directions + c];
                    }
                    let got = t[i * directions + c];
                    assert!(
                        (got - expected).abs() <= 1e-10 * expected.abs().max(1.0),
                        "{kind:?}, {directions} directions, ({i}, {c}): {got} vs {expected}"
                    );
                }
            }
        }
    }
}

/// A model that declares `g(x) = x` must compute exactly that.
#[test]
fn declared_identity_outputs_are_identity() {
    for kind in PlantKind::ALL {
        let model = PlantSpec::new(kind).build().unwrap();
        let n = model.info().state_dim();
        let x: Vec<f64> = (0..n).map(|i| 1.5 + i as f64).collect();
        let y = model.output_vec(&x);
        if model.outputs_are_states() {
            assert_eq!(y.len(), n);
            assert!(
                x.iter().zip(&y).all(|(a, b)| a.to_bits() == b.to_bits()),
                "{kind:?}"
            );
        }
    }
    assert!(
        PlantSpec::new(PlantKind::TwoTank)
            .build()
            .unwrap()
            .outputs_are_states()
    );
    assert!(
        !PlantSpec::new(PlantKind::Robot)
            .build()
            .unwrap()
            .outputs_are_states()
    );
}
