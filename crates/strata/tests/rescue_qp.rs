//! The QP rescue on small problems: a semidefinite Hessian that the dense solver rejects is
//! solved after regularisation, an infeasible QP is an answer and is not retried, an
//! indefinite Hessian ends in a failed rescue rather than a wrong optimum.

use strata::solve::qp::{QpBackend, QpProblem, QpRescue, QpSettings, QpSolver, QpStatus};

/// `min ½(u1 + u2)² − (u1 + u2)` on the box `[−10, 10]²`, with `H` as given.
fn problem(hessian: [f64; 4], lower: f64, upper: f64) -> QpProblem {
    let mut qp = QpProblem::new(2, 2);
    qp.hessian.copy_from_slice(&hessian);
    qp.linear.copy_from_slice(&[-1.0, -1.0]);
    qp.constraints.copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
    qp.lower.fill(lower);
    qp.upper.fill(upper);
    qp
}

fn solver() -> QpSolver {
    QpSolver::new(QpSettings::default(), QpBackend::ActiveSet).expect("settings")
}

#[test]
fn a_semidefinite_hessian_is_solved_after_regularisation() {
    let qp = problem([1.0, 1.0, 1.0, 1.0], -10.0, 10.0);
    let mut plain = solver();
    assert_eq!(plain.solve(&qp).expect("valid").status, QpStatus::NotConvex);
    let mut rescued = solver();
    let (solution, rescue) = rescued.solve_with_rescue(&qp, None).expect("valid");
    assert_eq!(rescue, QpRescue::Regularised(0));
    assert_eq!(rescue.code(), 1);
    assert_eq!(solution.status, QpStatus::Solved);
    // Every point with u1 + u2 = 1 is optimal; the regularised one is the shortest, (½, ½),
    // up to the shift 1e-8 of the diagonal.
    let p = &solution.point;
    assert!((p[0] + p[1] - 1.0).abs() < 1e-6, "{p:?}");
    assert!((p[0] - p[1]).abs() < 1e-6, "{p:?}");
}

#[test]
fn an_infeasible_qp_is_not_retried() {
    let qp = problem([2.0, 0.0, 0.0, 2.0], 1.0, 1.0);
    let mut infeasible = qp.clone();
    infeasible.rows = 3;
    infeasible.constraints.extend_from_slice(&[1.0, 1.0]);
    infeasible.lower.push(5.0);
    infeasible.upper.push(6.0);
    let mut first = solver();
    let (solution, rescue) = first.solve_with_rescue(&infeasible, None).expect("valid");
    assert_eq!(solution.status, QpStatus::Infeasible);
    assert_eq!(rescue, QpRescue::None);
    let mut second = solver();
    let (solution, rescue) = second.solve_with_rescue(&qp, None).expect("valid");
    assert_eq!(
        (solution.status, rescue),
        (QpStatus::Solved, QpRescue::None)
    );
}

#[test]
fn an_indefinite_hessian_is_a_failed_rescue() {
    let qp = problem([1.0, 0.0, 0.0, -1.0], -10.0, 10.0);
    let mut qp_solver = solver();
    let (solution, rescue) = qp_solver.solve_with_rescue(&qp, None).expect("valid");
    // No shift up to 1e-4 makes H positive definite: the QP is not convex, and Clarabel is
    // not asked (it would return the stationary point (1, −10), not the minimum at (1, 10)).
    assert_eq!(rescue, QpRescue::Failed);
    assert_eq!(rescue.code(), 5);
    assert_eq!(solution.status, QpStatus::NotConvex);
}
