//! QP backends on small dense problems of MPC size: the Goldfarb–Idnani active-set solver
//! against Clarabel (built once, data updated in place), 1, 4 and 10 variables with 4n
//! two-sided rows of which some are active at the optimum.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use strata::solve::qp::{QpBackend, QpProblem, QpSettings, QpSolver, QpStatus};

fn problem(n: usize, seed: u64) -> QpProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rows = 4 * n;
    let mut p = QpProblem::new(n, rows);
    let l: Vec<f64> = (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    for i in 0..n {
        for j in 0..n {
            let mut v: f64 = (0..n).map(|k| l[i * n + k] * l[j * n + k]).sum();
            if i == j {
                v += 1.0;
            }
            p.hessian[i * n + j] = v;
        }
    }
    for f in p.linear.iter_mut() {
        *f = rng.random_range(-10.0..10.0);
    }
    for r in 0..rows {
        for j in 0..n {
            p.constraints[r * n + j] = rng.random_range(-1.0..1.0);
        }
        p.lower[r] = -rng.random_range(0.5..1.5);
        p.upper[r] = rng.random_range(0.5..1.5);
    }
    p
}

fn bench(c: &mut Criterion) {
    for n in [1usize, 4, 10] {
        let p = problem(n, 42 + n as u64);
        for backend in [QpBackend::ActiveSet, QpBackend::Clarabel] {
            let mut solver = QpSolver::new(QpSettings::default(), backend).expect("valid");
            let first = solver.solve(&p).expect("valid").clone();
            assert_eq!(first.status, QpStatus::Solved);
            let active = first.multipliers.iter().filter(|y| y.abs() > 1e-9).count();
            let warm = solver.solve(&p).expect("valid").iterations;
            let name = format!(
                "qp/{}/n{}_rows{}_active{}_iterations{}_warm{}",
                backend.as_str(),
                n,
                4 * n,
                active,
                first.iterations,
                warm
            );
            c.bench_function(&name, |b| {
                b.iter(|| black_box(solver.solve(black_box(&p)).map(|s| s.point[0]).ok()))
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
