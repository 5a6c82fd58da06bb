//! Property tests of the QP layer: on random strictly convex QPs the dense active-set solver
//! and Clarabel agree and satisfy the KKT conditions; infeasible QPs are reported infeasible;
//! duplicated and zero rows do not change the answer.

#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use strata::solve::qp::{QpBackend, QpProblem, QpSettings, QpSolver, QpStatus};

/// Agreement of the two backends on the optimal point (the brief's requirement).
const AGREEMENT: f64 = 1e-7;
/// KKT residuals of the dense solver: its arithmetic is direct (no iterative tolerance), so
/// residuals are rounding-level for the well-conditioned problems generated here.
const KKT_TOLERANCE: f64 = 1e-8;

/// A random strictly convex QP with `rows` rows that is feasible by construction (the bounds
/// are placed around `M·x0` for a random `x0`); some sides infinite, some rows equalities.
fn random_qp(seed: u64, n: usize, rows: usize) -> QpProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p = QpProblem::new(n, rows);
    let l: Vec<f64> = (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    for i in 0..n {
        for j in 0..n {
            let mut v: f64 = (0..n).map(|k| l[i * n + k] * l[j * n + k]).sum();
            if i == j {
                v += 0.5;
            }
            p.hessian[i * n + j] = v;
        }
    }
    for f in p.linear.iter_mut() {
        *f = rng.random_range(-5.0..5.0);
    }
    let x0: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    for i in 0..rows {
        for j in 0..n {
            p.constraints[i * n + j] = rng.random_range(-1.0..1.0);
        }
        let v: f64 = (0..n).map(|j| p.constraints[i * n + j] * x0[j]).sum();
        let kind = rng.random_range(0..10);
        let (lo, hi) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
        match kind {
            0 => {
                p.lower[i] = v;
                p.upper[i] = v;
            }
            1 | 2 => p.lower[i] = v - lo,
            3 | 4 => p.upper[i] = v + hi,
            _ => {
                p.lower[i] = v - lo;
                p.upper[i] = v + hi;
            }
        }
    }
    // At most n equality rows, so that they stay independent with probability one.
    let mut equalities = 0;
    for i in 0..rows {
        if p.lower[i].is_finite() && p.upper[i].is_finite() && p.upper[i] - p.lower[i] < 1e-15 {
            equalities += 1;
            if equalities >= n {
                p.upper[i] += 0.5;
            }
        }
    }
    p
}

fn solver(backend: QpBackend) -> QpSolver {
    QpSolver::new(QpSettings::default(), backend).expect("default settings are valid")
}

fn kkt_residuals(p: &QpProblem, x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = p.variables;
    let mut stationarity: f64 = 0.0;
    for i in 0..n {
        let mut g = p.linear[i];
        for j in 0..n {
            g += p.hessian[i * n + j] * x[j];
        }
        for r in 0..p.rows {
            g += p.constraints[r * n + i] * y[r];
        }
        stationarity = stationarity.max(g.abs());
    }
    let primal = p.max_violation(x);
    let mut complementarity: f64 = 0.0;
    for r in 0..p.rows {
        let v: f64 = p.row(r).iter().zip(x).map(|(a, b)| a * b).sum();
        let gap = if y[r] > 0.0 {
            y[r] * (p.upper[r] - v)
        } else {
            -y[r] * (v - p.lower[r])
        };
        complementarity = complementarity.max(gap.abs());
    }
    (stationarity, primal, complementarity)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        rng_seed: RngSeed::Fixed(0x5eed_2026),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn backends_agree_and_satisfy_kkt(seed in 0u64..1_000_000, n in 1usize..9, rows in 0usize..16) {
        let p = random_qp(seed, n, rows);
        let mut dense = solver(QpBackend::ActiveSet);
        let mut ipm = solver(QpBackend::Clarabel);
        let a = dense.solve(&p).expect("valid data").clone();
        let b = ipm.solve(&p).expect("valid data").clone();
        prop_assert_eq!(a.status, QpStatus::Solved);
        prop_assert_eq!(b.status, QpStatus::Solved);
        for (u, v) in a.point.iter().zip(&b.point) {
            prop_assert!((u - v).abs() <= AGREEMENT, "dense {:?} vs clarabel {:?}", a.point, b.point);
        }
        let (s, f, c) = kkt_residuals(&p, &a.point, &a.multipliers);
        prop_assert!(s <= KKT_TOLERANCE && f <= KKT_TOLERANCE && c <= KKT_TOLERANCE,
            "KKT residuals stationarity {s:e}, feasibility {f:e}, complementarity {c:e}");
        // Multiplier signs: lower side active → y ≤ 0, upper side active → y ≥ 0.
        for r in 0..p.rows {
            let equality = p.lower[r].is_finite() && (p.upper[r] - p.lower[r]).abs() < 1e-12;
            if !equality {
                if !p.upper[r].is_finite() { prop_assert!(a.multipliers[r] <= KKT_TOLERANCE); }
                if !p.lower[r].is_finite() { prop_assert!(a.multipliers[r] >= -KKT_TOLERANCE); }
            }
        }
    }

    #[test]
    fn infeasible_is_reported_as_infeasible(seed in 0u64..1_000_000, n in 1usize..7, rows in 0usize..8) {
        // Two rows with the same normal and disjoint intervals, among random feasible rows.
        let mut p = random_qp(seed, n, rows + 2);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        let normal: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let scale = normal.iter().map(|v| v.abs()).fold(0.0, f64::max).max(0.1);
        let gap = rng.random_range(0.01..1.0) * scale;
        let level = rng.random_range(-2.0..2.0);
        for (r, (lo, hi)) in [(rows, (level + gap, f64::INFINITY)), (rows + 1, (f64::NEG_INFINITY, level))] {
            p.constraints[r * n..(r + 1) * n].copy_from_slice(&normal);
            p.lower[r] = lo;
            p.upper[r] = hi;
        }
        for backend in [QpBackend::ActiveSet, QpBackend::Clarabel] {
            let status = solver(backend).solve(&p).expect("valid data").status;
            prop_assert_eq!(status, QpStatus::Infeasible, "backend {:?}", backend);
        }
    }

    #[test]
    fn duplicated_and_zero_rows_do_not_change_the_solution(seed in 0u64..1_000_000, n in 1usize..7, rows in 1usize..10) {
        let p = random_qp(seed, n, rows);
        let mut q = QpProblem::new(n, 3 * rows + 2);
        q.hessian.clone_from(&p.hessian);
        q.linear.clone_from(&p.linear);
        for r in 0..rows {
            for copy in 0..3 {
                let t = 3 * r + copy;
                q.constraints[t * n..(t + 1) * n].copy_from_slice(p.row(r));
                q.lower[t] = p.lower[r];
                q.upper[t] = p.upper[r];
            }
        }
        // Zero rows: 0 ≤ 0·U ≤ 1 and −1 ≤ 0·U ≤ 0.
        q.lower[3 * rows] = 0.0;
        q.upper[3 * rows] = 1.0;
        q.lower[3 * rows + 1] = -1.0;
        q.upper[3 * rows + 1] = 0.0;
        let reference = solver(QpBackend::ActiveSet).solve(&p).expect("valid").clone();
        let mut dense = solver(QpBackend::ActiveSet);
        let degenerate = dense.solve(&q).expect("valid").clone();
        prop_assert_eq!(reference.status, QpStatus::Solved);
        prop_assert_eq!(degenerate.status, QpStatus::Solved);
        for (u, v) in reference.point.iter().zip(&degenerate.point) {
            prop_assert!((u - v).abs() <= AGREEMENT);
        }
        // The same again from the warm start.
        let again = dense.solve(&q).expect("valid").clone();
        prop_assert_eq!(again.status, QpStatus::Solved);
        for (u, v) in reference.point.iter().zip(&again.point) {
            prop_assert!((u - v).abs() <= AGREEMENT);
        }
    }
}

#[test]
fn warm_start_gives_the_same_solution_with_fewer_or_equal_changes() {
    let p = random_qp(7, 6, 14);
    let mut s = solver(QpBackend::ActiveSet);
    let cold = s.solve(&p).expect("valid").clone();
    let warm = s.solve(&p).expect("valid").clone();
    assert_eq!(cold.status, QpStatus::Solved);
    assert_eq!(warm.status, QpStatus::Solved);
    assert!(warm.iterations <= cold.iterations);
    for (u, v) in cold.point.iter().zip(&warm.point) {
        assert!((u - v).abs() <= 1e-12);
    }
}

#[test]
fn invalid_data_is_an_error_not_a_status() {
    let mut p = QpProblem::new(2, 1);
    p.hessian = vec![1.0, 0.0, 0.0, 1.0];
    p.lower = vec![1.0];
    p.upper = vec![0.0];
    assert!(solver(QpBackend::ActiveSet).solve(&p).is_err());
    p.lower = vec![0.0];
    p.linear[0] = f64::NAN;
    assert!(solver(QpBackend::Clarabel).solve(&p).is_err());
}

#[test]
fn clarabel_updates_in_place_give_the_same_answers_as_fresh_solvers() {
    // Same structure (size, finite sides) with new data: the cached solver is updated with
    // update_P/q/A/b; a structure change rebuilds it.
    let mut cached = solver(QpBackend::Clarabel);
    let base = random_qp(11, 5, 10);
    for seed in 0..6u64 {
        let mut p = random_qp(100 + seed, 5, 10);
        for r in 0..p.rows {
            // keep the pattern of finite sides of `base`, widened around the new data
            let v = 0.5 * (p.lower[r].max(-3.0) + p.upper[r].min(3.0));
            p.lower[r] = if base.lower[r].is_finite() {
                v - 1.0
            } else {
                f64::NEG_INFINITY
            };
            p.upper[r] = if base.upper[r].is_finite() {
                v + 1.0
            } else {
                f64::INFINITY
            };
        }
        let fresh = solver(QpBackend::Clarabel)
            .solve(&p)
            .expect("valid")
            .clone();
        let updated = cached.solve(&p).expect("valid").clone();
        let dense = solver(QpBackend::ActiveSet)
            .solve(&p)
            .expect("valid")
            .clone();
        assert_eq!(fresh.status, updated.status);
        assert_eq!(dense.status, updated.status);
        if dense.status == QpStatus::Solved {
            for (a, b) in updated.point.iter().zip(&dense.point) {
                assert!((a - b).abs() <= AGREEMENT, "seed {seed}: {a} vs {b}");
            }
        }
    }
    // A different structure: rebuilt, still right.
    let q = random_qp(5, 3, 4);
    let a = cached.solve(&q).expect("valid").clone();
    let b = solver(QpBackend::ActiveSet)
        .solve(&q)
        .expect("valid")
        .clone();
    assert_eq!(a.status, QpStatus::Solved);
    for (x, y) in a.point.iter().zip(&b.point) {
        assert!((x - y).abs() <= AGREEMENT);
    }
}
