//! Unit tests of the dense active-set solver on problems with known solutions.

use super::active_set::ActiveSetSolver;
use super::problem::{QpProblem, QpSettings, QpSolution, QpStatus};

fn solve(problem: &QpProblem) -> QpSolution {
    let mut solver = ActiveSetSolver::default();
    let mut solution = QpSolution::new(problem.variables, problem.rows);
    solver.solve(problem, &QpSettings::default(), None, &mut solution);
    solution
}

#[test]
fn unconstrained_minimum() {
    let mut p = QpProblem::new(2, 0);
    p.hessian = vec![2.0, 0.0, 0.0, 4.0];
    p.linear = vec![-2.0, -4.0];
    let s = solve(&p);
    assert_eq!(s.status, QpStatus::Solved);
    assert!((s.point[0] - 1.0).abs() < 1e-12 && (s.point[1] - 1.0).abs() < 1e-12);
}

#[test]
fn box_constraint_active() {
    // min (x−3)² s.t. x ≤ 1 → x = 1, multiplier 4 on the upper side.
    let mut p = QpProblem::new(1, 1);
    p.hessian = vec![2.0];
    p.linear = vec![-6.0];
    p.constraints = vec![1.0];
    p.upper = vec![1.0];
    let s = solve(&p);
    assert_eq!(s.status, QpStatus::Solved);
    assert!((s.point[0] - 1.0).abs() < 1e-12);
    assert!((s.multipliers[0] - 4.0).abs() < 1e-12);
}

#[test]
fn equality_row() {
    // min x² + y² s.t. x + y = 2 → (1, 1).
    let mut p = QpProblem::new(2, 1);
    p.hessian = vec![2.0, 0.0, 0.0, 2.0];
    p.constraints = vec![1.0, 1.0];
    p.lower = vec![2.0];
    p.upper = vec![2.0];
    let s = solve(&p);
    assert_eq!(s.status, QpStatus::Solved);
    assert!((s.point[0] - 1.0).abs() < 1e-12 && (s.point[1] - 1.0).abs() < 1e-12);
}

#[test]
fn contradictory_rows_are_infeasible() {
    let mut p = QpProblem::new(1, 2);
    p.hessian = vec![1.0];
    p.constraints = vec![1.0, 1.0];
    p.lower = vec![1.0, f64::NEG_INFINITY];
    p.upper = vec![f64::INFINITY, 0.0];
    assert_eq!(solve(&p).status, QpStatus::Infeasible);
}

#[test]
fn violated_zero_row_is_infeasible_and_satisfied_zero_row_is_ignored() {
    let mut p = QpProblem::new(1, 1);
    p.hessian = vec![1.0];
    p.linear = vec![-1.0];
    p.lower = vec![1.0];
    assert_eq!(solve(&p).status, QpStatus::Infeasible);
    p.lower = vec![-1.0];
    let s = solve(&p);
    assert_eq!(s.status, QpStatus::Solved);
    assert!((s.point[0] - 1.0).abs() < 1e-12);
}

#[test]
fn semidefinite_hessian_is_not_convex_for_the_dense_solver() {
    let mut p = QpProblem::new(2, 0);
    p.hessian = vec![1.0, 1.0, 1.0, 1.0];
    assert_eq!(solve(&p).status, QpStatus::NotConvex);
}
