//! The rollout of a model over the horizon: one prediction, and many advanced in lockstep.
//! It needs the discrete model only, so it sits on the model's floor, where the model analysis
//! uses it too; the prediction layer re-exports it (`strata::predict::rollout`).

use super::{DiscreteModel, all_finite};

/// Simulates the model from `x0` with the planned inputs `plan[k·m..]`, `k = 0..N−1`, writing
/// the states `states[k·n..]`, `k = 0..N`, and the outputs `outputs[(k−1)·p..]` of
/// `x(k)`, `k = 1..N`. Returns whether every state and output is finite.
pub fn rollout<M: DiscreteModel + ?Sized>(
    model: &M,
    x0: &[f64],
    plan: &[f64],
    states: &mut [f64],
    outputs: &mut [f64],
) -> bool {
    let info = model.info();
    let (n, m, p) = (info.state_dim(), info.input_dim(), info.output_dim());
    let samples = plan.len() / m.max(1);
    states[..n].copy_from_slice(x0);
    for k in 0..samples {
        let (done, rest) = states.split_at_mut((k + 1) * n);
        model.step(&done[k * n..], &plan[k * m..(k + 1) * m], &mut rest[..n]);
        model.output(&rest[..n], &mut outputs[k * p..(k + 1) * p]);
    }
    all_finite(&states[..(samples + 1) * n]) && all_finite(&outputs[..samples * p])
}

/// Advances `count` independent predictions of `samples` samples in lockstep: state `j+1` of
/// every one, then `j+2`, … The processor overlaps the independent rollouts instead of waiting
/// on each one's chain of operations; the arithmetic per prediction is that of [`rollout`], so
/// the states are bit-identical. `states[a·(samples+1)·n..]` holds prediction `a`'s states
/// (the first one set by the caller), `plans[a·samples·m..]` its inputs.
pub fn rollout_lockstep<M: DiscreteModel + ?Sized>(
    model: &M,
    count: usize,
    samples: usize,
    plans: &[f64],
    states: &mut [f64],
) {
    let info = model.info();
    let (n, m) = (info.state_dim(), info.input_dim());
    let span = (samples + 1) * n;
    for j in 0..samples {
        let trajectories = states[..count * span].chunks_exact_mut(span);
        let inputs = plans[..count * samples * m].chunks_exact(samples * m);
        for (trajectory, plan) in trajectories.zip(inputs) {
            let (done, next) = trajectory.split_at_mut((j + 1) * n);
            model.step(&done[j * n..], &plan[j * m..(j + 1) * m], &mut next[..n]);
        }
    }
}
