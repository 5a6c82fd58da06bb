//! Unit-step responses: of the zero-order-hold discretisation of a linearisation, and of a
//! discrete model by simulation.

use nalgebra::DMatrix;

use crate::model::DiscreteModel;
use crate::model::rollout::rollout;

/// Unit-step response coefficients `g_1..g_K` of output row `c` for input `input` of the
/// continuous linear model `ẋ = A x + B u`, sampled with a zero-order hold over `sample_time`
/// (in the model's time unit): `g_k = c·Σ_{j<k} A_d^j B_d`, with `[A_d B_d; 0 I]` the matrix
/// exponential of `[A B; 0 0]·Ts`.
pub fn zoh_step_response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &[f64],
    input: usize,
    sample_time: f64,
    samples: usize,
) -> Vec<f64> {
    let n = a.nrows();
    let m = b.ncols();
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * sample_time));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * sample_time));
    let phi = aug.exp();
    let ad = phi.view((0, 0), (n, n)).into_owned();
    let bd = phi.view((0, n + input), (n, 1)).into_owned();
    let mut x = nalgebra::DVector::<f64>::zeros(n);
    let mut out = Vec::with_capacity(samples);
    for _ in 0..samples {
        x = &ad * x + &bd;
        out.push(c.iter().zip(x.iter()).map(|(ci, xi)| ci * xi).sum());
    }
    out
}

/// Response of output `output` of a discrete model to a step of size `size` in input `input`
/// from `(x0, u0)`: `y_k − y_0` for `k = 1..samples`, divided by `size`.
pub fn discrete_step_response(
    model: &dyn DiscreteModel,
    x0: &[f64],
    u0: &[f64],
    input: usize,
    output: usize,
    size: f64,
    samples: usize,
) -> Vec<f64> {
    let mut u = u0.to_vec();
    u[input] += size;
    let y0 = model.output_vec(x0)[output];
    let plan: Vec<f64> = (0..samples).flat_map(|_| u.iter().copied()).collect();
    let info = model.info();
    let mut states = vec![0.0; (samples + 1) * info.state_dim()];
    let mut outputs = vec![0.0; samples * info.output_dim()];
    rollout(model, x0, &plan, &mut states, &mut outputs);
    outputs
        .chunks_exact(info.output_dim())
        .map(|y| (y[output] - y0) / size)
        .collect()
}
