//! One update of the extended Kalman filter on the CSTR (SPEC B.6): the 5-state filter of the
//! Fig. 2 scenario (c_A, c_B, ϑ, ϑ_K and c_A0 as a random walk, ϑ and ϑ_K measured), and the
//! 6-state one of the shipped scenario (k10 augmented too, c_B measured as well). Each
//! iteration is one `estimate` call: prediction with the exact state Jacobian, the central
//! differences in the augmented parameters, and the Joseph-form update.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};
use strata::control::Observation;
use strata::estimate::{EkfSettings, Estimator, ExtendedKalmanFilter};
use strata::plants::{PlantKind, PlantSpec};

fn diag(values: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_column_slice(values))
}

fn filter(measured: Vec<usize>, augmented: Vec<&str>) -> ExtendedKalmanFilter {
    let model = PlantSpec::new(PlantKind::Cstr).build().expect("cstr");
    let nz = 4 + augmented.len();
    let q: Vec<f64> = [1e-5, 1e-5, 1e-3, 1e-3, 1e-2, 1e19][..nz].to_vec();
    let p0: Vec<f64> = [1e-2, 1e-2, 1e-2, 1e-2, 1e-1, 1e21][..nz].to_vec();
    let r: Vec<f64> = measured
        .iter()
        .map(|&i| if i == 1 { 4e-6 } else { 2.5e-3 })
        .collect();
    ExtendedKalmanFilter::new(
        model,
        EkfSettings {
            measured,
            augmented: augmented.into_iter().map(String::from).collect(),
            process_noise: diag(&q),
            measurement_noise: diag(&r),
            initial_covariance: diag(&p0),
        },
        strata::catalogue::CSTR_OPERATING_STATE.to_vec(),
    )
    .expect("ekf")
}

fn bench(c: &mut Criterion) {
    let x = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let u = strata::catalogue::CSTR_OPERATING_INPUT.to_vec();
    let y = vec![x[0], x[1] + 0.001, x[2] + 0.05, x[3] - 0.05];
    let observation = Observation {
        step: 1,
        time: 20.0,
        outputs: &y,
        plant_state: strata::observation::PlantState::new(&x),
        previous_input: &u,
        reference: &[],
        measured_disturbances: &[],
    };
    for (name, measured, augmented) in [
        (
            "ekf_update/cstr_5_states_theta_thetak",
            vec![2, 3],
            vec!["c_a0"],
        ),
        (
            "ekf_update/cstr_6_states_cb_theta_thetak",
            vec![1, 2, 3],
            vec!["c_a0", "k10"],
        ),
    ] {
        let mut ekf = filter(measured, augmented);
        // Past the first call, which only starts the filter.
        ekf.estimate(&observation).expect("start");
        ekf.estimate(&observation).expect("update");
        c.bench_function(name, |b| {
            b.iter_batched_ref(
                || ekf.clone(),
                |e| black_box(e.estimate(black_box(&observation)).expect("update")),
                BatchSize::SmallInput,
            )
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
