//! Cost of one model step and of its exact Jacobians for each built-in plant (4 RK4 substeps
//! for the continuous plants), and of a 20-step rollout of the CSTR.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use strata::plants::{PlantKind, PlantSpec};

fn points(kind: PlantKind) -> (Vec<f64>, Vec<f64>) {
    match kind {
        PlantKind::TwoTank => (vec![50.0, 30.0], vec![60.0]),
        PlantKind::Robot => (vec![0.5, 0.6, 0.3, 0.1], vec![5.0, 1.0]),
        PlantKind::Cstr => (vec![2.14, 1.09, 114.2, 112.9], vec![14.19, -1113.5]),
        PlantKind::Chemostat => (vec![7.2, 2.0], vec![0.3]),
        PlantKind::QuadrupleTank => (vec![12.4, 12.7, 1.8, 1.4], vec![3.0, 3.0]),
        PlantKind::ExothermicCstr => (vec![0.5, 350.0], vec![300.0]),
    }
}

fn bench(c: &mut Criterion) {
    for kind in PlantKind::ALL {
        let Ok(model) = PlantSpec::new(kind).build() else {
            continue;
        };
        let (x, u) = points(kind);
        let mut next = vec![0.0; x.len()];
        c.bench_function(&format!("step/{}", kind.name()), |b| {
            b.iter(|| model.step(black_box(&x), black_box(&u), &mut next))
        });
        let (mut a, mut bm) = (
            DMatrix::zeros(x.len(), x.len()),
            DMatrix::zeros(x.len(), u.len()),
        );
        c.bench_function(&format!("jacobians/{}", kind.name()), |b| {
            b.iter(|| model.jacobians(black_box(&x), black_box(&u), &mut a, &mut bm))
        });
    }
    if let Ok(cstr) = PlantSpec::new(PlantKind::Cstr).build() {
        let (x0, u) = points(PlantKind::Cstr);
        c.bench_function("rollout20/cstr", |b| {
            b.iter(|| {
                let mut x = x0.clone();
                let mut next = x0.clone();
                for _ in 0..20 {
                    cstr.step(&x, black_box(&u), &mut next);
                    std::mem::swap(&mut x, &mut next);
                }
                black_box(x)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
