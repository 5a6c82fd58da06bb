//! Forward sensitivities of one step along several directions at once, with vector dual numbers
//! (`num_dual::DualSVec64<K>`): the state and every tangent are propagated through the
//! integrator in one pass for up to [`SINGLE_PASS`] directions, else in chunks of [`CHUNK`],
//! which is what LTV linearisation along a trajectory needs (`S_{k+1} = A_k·S_k + B_k·E_k`)
//! without forming `A_k` and `B_k`.

use nalgebra::SVector;
use num_dual::{Derivative, DualSVec64, DualStruct};

use super::generic::GenericModel;

/// Directions per dual-number pass when there are more than [`SINGLE_PASS`].
pub(crate) const CHUNK: usize = 4;

/// Most directions carried by one pass when that covers them all.
pub(crate) const SINGLE_PASS: usize = 8;

/// Most states and inputs handled with stack buffers.
const STACK: usize = 16;

/// The point and the tangent directions of one step.
#[derive(Clone, Copy)]
struct Seeds<'a> {
    x: &'a [f64],
    u: &'a [f64],
    state_tangents: &'a [f64],
    input_tangents: &'a [f64],
    directions: usize,
}

/// One pass of `K` directions from `first`; returns `K`.
fn chunk<G: GenericModel, const K: usize>(
    model: &G,
    seeds: Seeds<'_>,
    first: usize,
    x_next: &mut [f64],
    next_tangents: &mut [f64],
) -> usize {
    let Seeds {
        x,
        u,
        state_tangents,
        input_tangents,
        directions,
    } = seeds;
    let (n, m) = (x.len(), u.len());
    let count = K.min(directions - first);
    let seed = |value: f64, row: &[f64]| {
        let mut eps = SVector::<f64, K>::zeros();
        eps.as_mut_slice()[..count].copy_from_slice(&row[first..first + count]);
        if eps.iter().all(|v| v.to_bits() == 0) {
            DualSVec64::<K>::from(value)
        } else {
            DualSVec64::<K>::new(value, Derivative::some(eps))
        }
    };
    let zero = DualSVec64::<K>::from(0.0);
    let mut buffer = [zero; 3 * STACK];
    let mut heap = Vec::new();
    let work: &mut [DualSVec64<K>] = if n <= STACK && m <= STACK {
        &mut buffer
    } else {
        heap.resize(2 * n + m, zero);
        &mut heap
    };
    let (xd, rest) = work.split_at_mut(n);
    let (ud, rest) = rest.split_at_mut(m);
    let out = &mut rest[..n];
    for i in 0..n {
        xd[i] = seed(x[i], &state_tangents[i * directions..(i + 1) * directions]);
    }
    for l in 0..m {
        ud[l] = seed(u[l], &input_tangents[l * directions..(l + 1) * directions]);
    }
    model.generic_step(xd, ud, out);
    for i in 0..n {
        x_next[i] = out[i].re();
        let eps = out[i].eps.0.unwrap_or_else(SVector::zeros);
        next_tangents[i * directions + first..i * directions + first + count]
            .copy_from_slice(&eps.as_slice()[..count]);
    }
    K
}

/// `x_next = F(x, u)` and `next_tangents = ∂F/∂x·state_tangents + ∂F/∂u·input_tangents`
/// for `directions` directions (row-major: entry `(i, c)` at `i·directions + c`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn step_tangents<G: GenericModel>(
    model: &G,
    x: &[f64],
    u: &[f64],
    state_tangents: &[f64],
    input_tangents: &[f64],
    directions: usize,
    x_next: &mut [f64],
    next_tangents: &mut [f64],
) {
    if directions == 0 {
        model.generic_step(x, u, x_next);
        return;
    }
    let seeds = Seeds {
        x,
        u,
        state_tangents,
        input_tangents,
        directions,
    };
    let mut first = 0;
    while first < directions {
        // Up to `SINGLE_PASS` directions in one pass (a Jacobian of a CSTR or a robot step:
        // n + m = 6); longer lists in chunks of `CHUNK` (measured: chunks of 8 make the
        // 40-direction sensitivities of NMPC with Nu = 20 slower than chunks of 4).
        let width = match directions - first {
            1 => chunk::<G, 1>(model, seeds, first, x_next, next_tangents),
            2 => chunk::<G, 2>(model, seeds, first, x_next, next_tangents),
            3 | 4 => chunk::<G, 4>(model, seeds, first, x_next, next_tangents),
            5 | 6 if directions <= SINGLE_PASS => {
                chunk::<G, 6>(model, seeds, first, x_next, next_tangents)
            }
            7 | 8 if directions <= SINGLE_PASS => {
                chunk::<G, 8>(model, seeds, first, x_next, next_tangents)
            }
            _ => chunk::<G, CHUNK>(model, seeds, first, x_next, next_tangents),
        };
        first += width.min(directions - first);
    }
}
