//! The extended Kalman filter: on a linear model it is the Kalman filter, its covariance stays
//! symmetric positive definite over long runs of the CSTR, non-finite measurements skip the
//! update, and bad settings are refused with the field named.

use nalgebra::{DMatrix, DVector};
use strata::control::Observation;
use strata::estimate::{EkfSettings, EstimateStatus, Estimator, ExtendedKalmanFilter};
use strata::model::{DiscreteModel, ModelInfo, Parameter, Signal};
use strata::plants::{PlantKind, PlantSpec};
use strata::scenario::Scenario;

/// `x(k+1) = A x + B u + E d`, `y = C x`, with the parameter `d` and exact Jacobians.
#[derive(Debug, Clone)]
struct Linear {
    info: ModelInfo,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    e: DVector<f64>,
    d: f64,
}

impl Linear {
    fn new() -> Self {
        let s = |n: &str| Signal::new(n, "-", n);
        Self {
            info: ModelInfo {
                name: "linear".into(),
                states: vec![s("x1"), s("x2"), s("x3")],
                inputs: vec![s("u1")],
                outputs: vec![s("y1"), s("y2")],
                seconds_per_time_unit: 1.0,
            },
            a: DMatrix::from_row_slice(3, 3, &[0.9, 0.1, 0.0, -0.05, 0.95, 0.02, 0.0, 0.03, 0.8]),
            b: DMatrix::from_row_slice(3, 1, &[0.1, 0.0, 0.2]),
            c: DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 0.5, 1.0]),
            e: DVector::from_vec(vec![0.05, 0.1, 0.0]),
            d: 0.3,
        }
    }
}

impl DiscreteModel for Linear {
    fn info(&self) -> &ModelInfo {
        &self.info
    }
    fn sample_time(&self) -> f64 {
        1.0
    }
    fn step(&self, x: &[f64], u: &[f64], x_next: &mut [f64]) {
        let next = &self.a * DVector::from_column_slice(x)
            + &self.b * DVector::from_column_slice(u)
            + &self.e * self.d;
        x_next.copy_from_slice(next.as_slice());
    }
    fn output(&self, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice((&self.c * DVector::from_column_slice(x)).as_slice());
    }
    fn jacobians(&self, _x: &[f64], _u: &[f64], a: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
        a.copy_from(&self.a);
        b.copy_from(&self.b);
    }
    fn output_jacobian(&self, _x: &[f64], c: &mut DMatrix<f64>) {
        c.copy_from(&self.c);
    }
    fn parameters(&self) -> Vec<Parameter> {
        vec![Parameter::new("d", self.d, "-", "disturbance")]
    }
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), strata::ModelError> {
        assert_eq!(name, "d");
        self.d = value;
        Ok(())
    }
    fn clone_box(&self) -> Box<dyn DiscreteModel> {
        Box::new(self.clone())
    }
}

fn observation<'a>(y: &'a [f64], u: &'a [f64]) -> Observation<'a> {
    Observation {
        step: 0,
        time: 0.0,
        outputs: y,
        plant_state: strata::observation::PlantState::new(&[]),
        previous_input: u,
        reference: &[],
        measured_disturbances: &[],
    }
}

fn diag(values: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_column_slice(values))
}

/// A deterministic pseudo-measurement sequence.
fn measurement(k: usize) -> ([f64; 2], [f64; 1]) {
    let t = k as f64;
    (
        [(0.3 * t).sin() + 0.1, (0.17 * t).cos() - 0.2],
        [(0.05 * t).sin()],
    )
}

/// The textbook Kalman filter over `z` (with `E` as the column of an augmented constant).
struct Kalman {
    z: DVector<f64>,
    p: DMatrix<f64>,
}

impl Kalman {
    #[allow(clippy::too_many_arguments)]
    fn run(
        phi: &DMatrix<f64>,
        gamma: &DMatrix<f64>,
        h: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        z0: DVector<f64>,
        p0: DMatrix<f64>,
        steps: usize,
    ) -> Vec<(DVector<f64>, DMatrix<f64>)> {
        let mut kf = Kalman { z: z0, p: p0 };
        let mut out = Vec::new();
        let mut u_prev = [0.0];
        for k in 0..steps {
            let (y, u) = measurement(k);
            if k > 0 {
                kf.z = phi * &kf.z + gamma * DVector::from_column_slice(&u_prev);
                kf.p = phi * &kf.p * phi.transpose() + q;
            }
            let s = h * &kf.p * h.transpose() + r;
            let gain = &kf.p * h.transpose() * s.clone().try_inverse().expect("S invertible");
            let nu = DVector::from_column_slice(&y) - h * &kf.z;
            kf.z += &gain * nu;
            let n = kf.p.nrows();
            kf.p = (DMatrix::identity(n, n) - &gain * h) * &kf.p;
            out.push((kf.z.clone(), kf.p.clone()));
            u_prev = u;
        }
        out
    }
}

#[test]
fn on_a_linear_model_the_ekf_is_the_kalman_filter() {
    let model = Linear::new();
    let q = diag(&[1e-3, 2e-3, 5e-4]);
    let r = diag(&[1e-2, 4e-2]);
    let p0 = diag(&[1.0, 0.5, 0.2]);
    let x0 = vec![0.2, -0.1, 0.4];
    let settings = EkfSettings {
        measured: vec![0, 1],
        augmented: vec![],
        process_noise: q.clone(),
        measurement_noise: r.clone(),
        initial_covariance: p0.clone(),
    };
    let mut ekf =
        ExtendedKalmanFilter::new(Box::new(model.clone()), settings, x0.clone()).expect("ekf");
    // The constant E·d enters as a known input of the textbook filter: Γ = [B, E·d].
    let phi = model.a.clone();
    let mut gamma = DMatrix::zeros(3, 2);
    gamma.view_mut((0, 0), (3, 1)).copy_from(&model.b);
    gamma
        .view_mut((0, 1), (3, 1))
        .copy_from(&(&model.e * model.d));
    // Feed u = (u, 1) to the textbook filter.
    let reference = {
        let mut kf = Kalman {
            z: DVector::from_vec(x0),
            p: p0,
        };
        let mut out = Vec::new();
        let mut u_prev = [0.0, 1.0];
        for k in 0..200 {
            let (y, u) = measurement(k);
            if k > 0 {
                kf.z = &phi * &kf.z + &gamma * DVector::from_column_slice(&u_prev);
                kf.p = &phi * &kf.p * phi.transpose() + &q;
            }
            let s = &model.c * &kf.p * model.c.transpose() + &r;
            let gain = &kf.p * model.c.transpose() * s.try_inverse().expect("S invertible");
            let nu = DVector::from_column_slice(&y) - &model.c * &kf.z;
            kf.z += &gain * nu;
            kf.p = (DMatrix::identity(3, 3) - &gain * &model.c) * &kf.p;
            out.push((kf.z.clone(), kf.p.clone()));
            u_prev = [u[0], 1.0];
        }
        out
    };
    let mut u_prev = [0.0];
    for (k, (z, p)) in reference.iter().enumerate() {
        let (y, u) = measurement(k);
        let status = ekf.estimate(&observation(&y, &u_prev)).expect("estimate");
        assert_eq!(status, EstimateStatus::Updated);
        for (a, b) in ekf.state().iter().zip(z.iter()) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "k = {k}: {a} vs {b}"
            );
        }
        for (a, b) in ekf.covariance().iter().zip(p.iter()) {
            assert!((a - b).abs() <= 1e-12, "k = {k}: P {a} vs {b}");
        }
        u_prev = u;
    }
}

#[test]
fn an_augmented_parameter_is_estimated_as_the_augmented_kalman_filter_does() {
    let model = Linear::new();
    let q = diag(&[1e-3, 2e-3, 5e-4, 1e-3]);
    let r = diag(&[1e-2, 4e-2]);
    let p0 = diag(&[1.0, 0.5, 0.2, 0.3]);
    let x0 = vec![0.2, -0.1, 0.4];
    let settings = EkfSettings {
        measured: vec![0, 1],
        augmented: vec!["d".into()],
        process_noise: q.clone(),
        measurement_noise: r.clone(),
        initial_covariance: p0.clone(),
    };
    let mut ekf =
        ExtendedKalmanFilter::new(Box::new(model.clone()), settings, x0.clone()).expect("ekf");
    let mut phi = DMatrix::identity(4, 4);
    phi.view_mut((0, 0), (3, 3)).copy_from(&model.a);
    phi.view_mut((0, 3), (3, 1)).copy_from(&model.e);
    let mut gamma = DMatrix::zeros(4, 1);
    gamma.view_mut((0, 0), (3, 1)).copy_from(&model.b);
    let mut h = DMatrix::zeros(2, 4);
    h.view_mut((0, 0), (2, 3)).copy_from(&model.c);
    let mut z0 = x0.clone();
    z0.push(model.d);
    let reference = Kalman::run(&phi, &gamma, &h, &q, &r, DVector::from_vec(z0), p0, 200);
    let mut u_prev = [0.0];
    for (k, (z, p)) in reference.iter().enumerate() {
        let (y, u) = measurement(k);
        ekf.estimate(&observation(&y, &u_prev)).expect("estimate");
        // ∂F/∂d is a central difference (exact up to rounding for a linear map).
        for (a, b) in ekf.augmented_state().iter().zip(z.iter()) {
            assert!(
                (a - b).abs() <= 1e-8 * b.abs().max(1.0),
                "k = {k}: {a} vs {b}"
            );
        }
        for (a, b) in ekf.covariance().iter().zip(p.iter()) {
            assert!((a - b).abs() <= 1e-8, "k = {k}: P {a} vs {b}");
        }
        assert_eq!(ekf.estimated_parameters()[0].0, "d");
        assert_eq!(
            ekf.estimated_parameters()[0].1.to_bits(),
            ekf.augmented_state()[3].to_bits()
        );
        u_prev = u;
    }
}

fn cstr_filter() -> ExtendedKalmanFilter {
    let model = PlantSpec::new(PlantKind::Cstr).build().expect("cstr");
    let x0 = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    ExtendedKalmanFilter::new(
        model,
        EkfSettings {
            measured: vec![1, 2, 3],
            augmented: vec!["c_a0".into()],
            process_noise: diag(&[1e-5, 1e-5, 1e-3, 1e-3, 1e-2]),
            measurement_noise: diag(&[4e-6, 2.5e-3, 2.5e-3]),
            initial_covariance: diag(&[1e-2, 1e-2, 1e-2, 1e-2, 1e-1]),
        },
        x0,
    )
    .expect("ekf")
}

#[test]
fn the_covariance_stays_symmetric_positive_definite_over_ten_thousand_cstr_steps() {
    let plant = PlantSpec::new(PlantKind::Cstr).build().expect("cstr");
    let mut ekf = cstr_filter();
    let mut x = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let mut y = vec![0.0; 4];
    let mut u_prev = strata::catalogue::CSTR_OPERATING_INPUT.to_vec();
    for k in 0..10_000 {
        plant.output(&x, &mut y);
        // A deterministic excitation and measurement error.
        let t = k as f64;
        y[2] += 0.05 * (1.3 * t).sin();
        y[3] += 0.05 * (0.7 * t).cos();
        let status = ekf.estimate(&observation(&y, &u_prev)).expect("estimate");
        assert_eq!(status, EstimateStatus::Updated, "k = {k}");
        let p = ekf.covariance();
        for i in 0..p.nrows() {
            for j in 0..p.ncols() {
                assert_eq!(
                    p[(i, j)].to_bits(),
                    p[(j, i)].to_bits(),
                    "symmetric at k = {k}"
                );
            }
        }
        assert!(
            p.clone().cholesky().is_some(),
            "positive definite at k = {k}"
        );
        let u = [
            14.19 + 2.0 * (0.01 * t).sin(),
            -1113.5 + 500.0 * (0.013 * t).cos(),
        ];
        x = plant.next_state(&x, &u);
        u_prev = u.to_vec();
    }
    // The filter tracks the plant it runs on.
    assert!(
        (ekf.state()[1] - x[1]).abs() < 0.05,
        "c_B estimate {} vs {}",
        ekf.state()[1],
        x[1]
    );
}

#[test]
fn a_non_finite_measurement_skips_the_update_and_keeps_predicting() {
    let model = PlantSpec::new(PlantKind::Cstr).build().expect("cstr");
    let mut ekf = cstr_filter();
    let x0 = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let u = strata::catalogue::CSTR_OPERATING_INPUT.to_vec();
    let y = model.output_vec(&x0);
    ekf.estimate(&observation(&y, &u)).expect("estimate");
    let before = ekf.covariance().clone();
    let predicted = model.next_state(ekf.state(), &u);
    let mut bad = y.clone();
    bad[2] = f64::NAN;
    let status = ekf.estimate(&observation(&bad, &u)).expect("estimate");
    assert_eq!(status, EstimateStatus::Predicted);
    assert!(status.is_usable() && status.is_degraded());
    for (a, b) in ekf.state().iter().zip(&predicted) {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{a} vs predicted {b}"
        );
    }
    // No update: the covariance grew by the prediction.
    assert!(ekf.covariance()[(2, 2)] > before[(2, 2)]);
    assert!(ekf.normalised_innovation_squared().is_nan());
    // An unmeasured output may be anything.
    let mut unmeasured = y.clone();
    unmeasured[0] = f64::NAN;
    assert_eq!(
        ekf.estimate(&observation(&unmeasured, &u)),
        Ok(EstimateStatus::Updated)
    );
    // The diagnostics name what they are.
    let names: Vec<&str> = ekf.diagnostics().iter().map(|(n, _)| *n).collect();
    for expected in [
        "nis",
        "estimate_c_B",
        "estimate_c_a0",
        "innovation_theta",
        "innovation_variance_theta_K",
    ] {
        assert!(names.contains(&expected), "{expected} in {names:?}");
    }
}

#[test]
fn a_diverging_filter_is_reset_with_a_status() {
    let mut ekf = cstr_filter();
    let x0 = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let u = strata::catalogue::CSTR_OPERATING_INPUT.to_vec();
    ekf.estimate(&observation(&x0, &u)).expect("estimate");
    // An input that overflows the prediction.
    let status = ekf
        .estimate(&observation(&x0, &[f64::MAX, f64::MAX]))
        .expect("estimate");
    assert_eq!(status, EstimateStatus::Reset);
    assert!(ekf.state().iter().all(|v| v.is_finite()));
    assert!(ekf.covariance().iter().all(|v| v.is_finite()));
    // And it goes on.
    assert_eq!(
        ekf.estimate(&observation(&x0, &u)),
        Ok(EstimateStatus::Updated)
    );
}

#[test]
fn bad_settings_are_refused_naming_the_field() {
    let model = || PlantSpec::new(PlantKind::Cstr).build().expect("cstr");
    let x0 = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let good = EkfSettings {
        measured: vec![2, 3],
        augmented: vec!["c_a0".into()],
        process_noise: diag(&[1e-5, 1e-5, 1e-3, 1e-3, 1e-2]),
        measurement_noise: diag(&[2.5e-3, 2.5e-3]),
        initial_covariance: diag(&[1e-2, 1e-2, 1e-2, 1e-2, 1e-1]),
    };
    let field_of =
        |settings: EkfSettings| match ExtendedKalmanFilter::new(model(), settings, x0.clone()) {
            Err(strata::ControlError::InvalidSetting { field, .. }) => field,
            other => panic!("expected an invalid setting, got {other:?}"),
        };
    let mut s = good.clone();
    s.augmented = vec!["c_a00".into()];
    assert_eq!(field_of(s), "estimator.augment");
    let mut s = good.clone();
    s.measured = vec![7];
    assert_eq!(field_of(s), "estimator.measured");
    let mut s = good.clone();
    s.measurement_noise[(0, 1)] = 1e-3;
    assert_eq!(field_of(s), "estimator.measurement_noise");
    let mut s = good.clone();
    s.initial_covariance[(4, 4)] = -1.0;
    assert_eq!(field_of(s), "estimator.initial_covariance");
    let mut s = good.clone();
    s.process_noise = diag(&[1e-5, 1e-5, 1e-3, 1e-3]);
    assert_eq!(field_of(s), "estimator.process_noise");
    assert!(ExtendedKalmanFilter::new(model(), good, x0.clone()).is_ok());
}

fn scenario_error(text: &str) -> String {
    match Scenario::from_toml_str(text, "ekf.toml").and_then(|s| s.build()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

#[test]
fn the_scenario_file_names_the_bad_estimator_key() {
    let base = include_str!("../../../scenarios/cstr/epsac_ekf_fig2.toml");
    assert!(
        Scenario::from_toml_str(base, "ekf.toml")
            .and_then(|s| s.build())
            .is_ok()
    );
    let cases = [
        (
            "measured = [\"c_B\", \"theta\", \"theta_K\"]",
            "measured = [\"c_B\", \"temperature\"]",
            "estimator.measured.temperature",
        ),
        (
            "augment = [\"c_a0\", \"k10\"]",
            "augment = [\"c_a0\", \"c_b0\"]",
            "estimator.augment",
        ),
        (
            "c_A = 1e-5, c_B = 1e-5,",
            "c_A = 1e-5,",
            "estimator.process_noise.c_B",
        ),
        (
            "measurement_noise = { c_B = 4e-6,",
            "measurement_noise = { c_B = -4e-6,",
            "estimator.measurement_noise",
        ),
        (
            "kind = \"ekf\"",
            "kind = \"ekf\"\nfilter = 0.5",
            "estimator.filter",
        ),
        (
            "measurement_noise = { c_B = 4e-6, theta = 0.0025, theta_K = 0.0025 }",
            "measurement_noise = [[4e-6, 0, 0], [0, 0.0025], [0, 0, 0.0025]]",
            "estimator.measurement_noise[1]",
        ),
    ];
    for (from, to, field) in cases {
        assert!(base.contains(from), "{from}");
        let message = scenario_error(&base.replacen(from, to, 1));
        assert!(message.contains(field), "{field} in: {message}");
    }
    // The output-disturbance estimator has no covariances.
    let other = base.replacen("kind = \"ekf\"", "kind = \"output_disturbance\"", 1);
    assert!(scenario_error(&other).contains("estimator.measured"));
}
