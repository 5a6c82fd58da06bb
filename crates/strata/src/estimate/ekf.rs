//! The extended Kalman filter (SPEC B.6: Chen et al.'s NMPC runs on an EKF's estimate of
//! `(c_A, c_B, ϑ, ϑ_K, c_A0)` from measurements of `ϑ` and `ϑ_K`).
//!
//! Written here rather than taken from a crate: the Kalman crates on the registry
//! (`adskalman`, `kalman_rs`) are linear filters on fixed-size `nalgebra` types, or pull another
//! `nalgebra`; this filter needs the model layer's exact Jacobians of any
//! [`DiscreteModel`], parameters augmented as random walks and statuses instead of panics.
//!
//! Per sample `k`, with `z = (x, p)` the state and the augmented parameters:
//! - predict (from the second sample on): `x⁻ = F(x̂, u(k−1); p̂)`, `p⁻ = p̂`,
//!   `P⁻ = Φ P Φᵀ + Q`, `Φ = [[∂F/∂x, ∂F/∂p], [0, I]]`; `∂F/∂x` is the model layer's exact
//!   (dual-number) Jacobian, `∂F/∂p` a central difference of the discretised step in the
//!   parameter (model parameters are plain numbers in the model layer), step
//!   `h = 10⁻⁶·max(|p|, 1)`;
//! - update with the measured outputs `y_M = g_M(x)`: innovation `ν = y_M − g_M(x⁻)`,
//!   `S = H P⁻ Hᵀ + R`, `K = P⁻ Hᵀ S⁻¹`, `ẑ = z⁻ + K ν` and the Joseph form
//!   `P = (I − K H) P⁻ (I − K H)ᵀ + K R Kᵀ` (symmetric positive definite in floating point
//!   where the short form `(I − K H) P⁻` drifts), then `P ← (P + Pᵀ)/2`.
//!
//! A measurement that is not finite skips the update (status
//! [`Predicted`](EstimateStatus::Predicted)); a non-finite prediction or covariance, or an
//! innovation covariance that is not positive definite, resets the filter to its last finite
//! estimate and the initial covariance (status [`Reset`](EstimateStatus::Reset)).

use nalgebra::{DMatrix, DVector};

use super::estimator::{check_len, check_observation};
use super::{EstimateStatus, Estimator, MeasuredDisturbances};
use crate::error::ControlError;
use crate::model::DiscreteModel;
use crate::observation::Observation;

/// Relative step of the central difference in an augmented parameter.
const PARAMETER_STEP: f64 = 1e-6;

/// `name` as a `&'static str` for diagnostics (`estimate_c_B`, `innovation_theta`, …): each
/// distinct name is allocated once for the life of the process and then reused, so building
/// filters over and over (a sweep) does not grow memory.
fn intern(name: String) -> &'static str {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut names = NAMES
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(existing) = names.get(name.as_str()) {
        return existing;
    }
    let leaked: &'static str = Box::leak(name.into_boxed_str());
    names.insert(leaked);
    leaked
}

/// The settings of an [`ExtendedKalmanFilter`]. Every matrix is over the augmented state
/// `z = (x, p)`: the model's states in their order, then the augmented parameters in the order
/// of [`augmented`](Self::augmented).
#[derive(Debug, Clone, PartialEq)]
pub struct EkfSettings {
    /// Indices of the measured outputs among the model's outputs (`y_M`), in this order.
    pub measured: Vec<usize>,
    /// Model parameters estimated as random walks (`p(k+1) = p(k) + w`), by name.
    pub augmented: Vec<String>,
    /// Process noise covariance `Q` (symmetric positive semi-definite, `(n+a)×(n+a)`).
    pub process_noise: DMatrix<f64>,
    /// Measurement noise covariance `R` (symmetric positive definite, one row per measured
    /// output).
    pub measurement_noise: DMatrix<f64>,
    /// Initial covariance `P(0)` (symmetric positive definite, `(n+a)×(n+a)`).
    pub initial_covariance: DMatrix<f64>,
}

/// The extended Kalman filter as an [`Estimator`]: the controller predicts from `x̂`, with no
/// output offset, and writes the estimated parameters into its model.
#[derive(Debug, Clone)]
pub struct ExtendedKalmanFilter {
    model: Box<dyn DiscreteModel>,
    settings: EkfSettings,
    measured_disturbances: MeasuredDisturbances,
    /// States of the model.
    n: usize,
    started: bool,
    /// `ẑ` and the last finite `ẑ` (restored on a reset).
    z: DVector<f64>,
    last_good: DVector<f64>,
    initial: DVector<f64>,
    /// `P`.
    covariance: DMatrix<f64>,
    // Workspace.
    x_next: Vec<f64>,
    x_plus: Vec<f64>,
    x_minus: Vec<f64>,
    y_model: Vec<f64>,
    /// Identity seeds of the state directions, zero input seeds, and the tangents `∂F/∂x`
    /// (row-major).
    state_seeds: Vec<f64>,
    input_seeds: Vec<f64>,
    tangents: Vec<f64>,
    c: DMatrix<f64>,
    phi: DMatrix<f64>,
    phi_t: DMatrix<f64>,
    tmp: DMatrix<f64>,
    h: DMatrix<f64>,
    h_t: DMatrix<f64>,
    hp: DMatrix<f64>,
    s: DMatrix<f64>,
    /// The Cholesky factor of `S` (its buffer, reused every update).
    s_factor: DMatrix<f64>,
    /// `S⁻¹ ν` (its buffer).
    s_solved: DVector<f64>,
    kt: DMatrix<f64>,
    k: DMatrix<f64>,
    kr: DMatrix<f64>,
    ikh: DMatrix<f64>,
    ikh_t: DMatrix<f64>,
    innovation: DVector<f64>,
    nis: f64,
    offset: Vec<f64>,
    parameters: Vec<(String, f64)>,
    /// Diagnostic names: `estimate_NAME` per entry of `z`, then `innovation_NAME` and
    /// `innovation_variance_NAME` per measured output.
    estimate_names: Vec<&'static str>,
    innovation_names: Vec<(&'static str, &'static str)>,
    diagnostics: Vec<(&'static str, f64)>,
}

/// Checks a covariance: square of size `dim`, finite, symmetric to 1e-12 relative, and
/// positive definite (`definite`) or semi-definite.
fn check_covariance(
    field: &str,
    m: &DMatrix<f64>,
    dim: usize,
    definite: bool,
) -> Result<(), ControlError> {
    if m.nrows() != dim || m.ncols() != dim {
        return Err(ControlError::invalid(
            field,
            format!("a {}×{} matrix", m.nrows(), m.ncols()),
            format!("a {dim}×{dim} matrix"),
        ));
    }
    if let Some(v) = m.iter().find(|v| !v.is_finite()) {
        return Err(ControlError::invalid(
            field,
            v.to_string(),
            "finite numbers",
        ));
    }
    let scale = m
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for i in 0..dim {
        for j in 0..i {
            if (m[(i, j)] - m[(j, i)]).abs() > 1e-12 * scale {
                return Err(ControlError::invalid(
                    field,
                    format!(
                        "not symmetric: entry ({i}, {j}) = {} but ({j}, {i}) = {}",
                        m[(i, j)],
                        m[(j, i)]
                    ),
                    "a symmetric matrix",
                ));
            }
        }
    }
    let smallest = m.clone().symmetric_eigen().eigenvalues.min();
    let ok = if definite {
        smallest > 0.0 && m.clone().cholesky().is_some()
    } else {
        smallest >= -1e-12 * scale
    };
    if ok {
        Ok(())
    } else {
        Err(ControlError::invalid(
            field,
            format!("smallest eigenvalue {smallest:e}"),
            if definite {
                "a symmetric positive definite matrix"
            } else {
                "a symmetric positive semi-definite matrix"
            },
        ))
    }
}

impl ExtendedKalmanFilter {
    /// The filter on `model` (the controller's prediction model, copied), started at
    /// `initial_state` and the model's current values of the augmented parameters.
    pub fn new(
        model: Box<dyn DiscreteModel>,
        settings: EkfSettings,
        initial_state: Vec<f64>,
    ) -> Result<Self, ControlError> {
        let info = model.info().clone();
        let (n, m, p) = (info.state_dim(), info.input_dim(), info.output_dim());
        check_len("estimator initial state", initial_state.len(), n)?;
        if let Some(v) = initial_state.iter().find(|v| !v.is_finite()) {
            return Err(ControlError::invalid(
                "estimator.initial_state",
                v.to_string(),
                "finite numbers",
            ));
        }
        if settings.measured.is_empty() {
            return Err(ControlError::invalid(
                "estimator.measured",
                "an empty list",
                "at least one output of the model",
            ));
        }
        for (i, &index) in settings.measured.iter().enumerate() {
            if index >= p {
                return Err(ControlError::invalid(
                    "estimator.measured",
                    format!("output index {index}"),
                    format!("an output index below {p}"),
                ));
            }
            if settings.measured[..i].contains(&index) {
                return Err(ControlError::invalid(
                    "estimator.measured",
                    format!("`{}` twice", info.outputs[index].name),
                    "each output at most once",
                ));
            }
        }
        let known = model.parameters();
        let mut initial: Vec<f64> = initial_state.clone();
        let mut parameters = Vec::with_capacity(settings.augmented.len());
        for (i, name) in settings.augmented.iter().enumerate() {
            let Some(parameter) = known.iter().find(|q| &q.name == name) else {
                let names: Vec<&str> = known.iter().map(|q| q.name.as_str()).collect();
                return Err(ControlError::invalid(
                    "estimator.augment",
                    format!("`{name}`, which the model does not have"),
                    &if names.is_empty() {
                        "nothing: this model has no parameters".to_string()
                    } else {
                        format!("parameters of the model: {}", names.join(", "))
                    },
                ));
            };
            if settings.augmented[..i].contains(name) {
                return Err(ControlError::invalid(
                    "estimator.augment",
                    format!("`{name}` twice"),
                    "each parameter at most once",
                ));
            }
            initial.push(parameter.value);
            parameters.push((name.clone(), parameter.value));
        }
        let nz = n + settings.augmented.len();
        let r = settings.measured.len();
        check_covariance(
            "estimator.process_noise",
            &settings.process_noise,
            nz,
            false,
        )?;
        check_covariance(
            "estimator.measurement_noise",
            &settings.measurement_noise,
            r,
            true,
        )?;
        check_covariance(
            "estimator.initial_covariance",
            &settings.initial_covariance,
            nz,
            true,
        )?;
        let z = DVector::from_vec(initial);
        let estimate_names = info
            .states
            .iter()
            .map(|s| s.name.as_str())
            .chain(settings.augmented.iter().map(String::as_str))
            .map(|name| intern(format!("estimate_{name}")))
            .collect();
        let innovation_names = settings
            .measured
            .iter()
            .map(|&i| {
                let name = &info.outputs[i].name;
                (
                    intern(format!("innovation_{name}")),
                    intern(format!("innovation_variance_{name}")),
                )
            })
            .collect();
        Ok(Self {
            covariance: settings.initial_covariance.clone(),
            model,
            measured_disturbances: MeasuredDisturbances::default(),
            n,
            started: false,
            last_good: z.clone(),
            initial: z.clone(),
            z,
            x_next: vec![0.0; n],
            x_plus: vec![0.0; n],
            x_minus: vec![0.0; n],
            y_model: vec![0.0; p],
            state_seeds: (0..n * n)
                .map(|k| if k / n == k % n { 1.0 } else { 0.0 })
                .collect(),
            input_seeds: vec![0.0; m * n],
            tangents: vec![0.0; n * n],
            c: DMatrix::zeros(p, n),
            phi: DMatrix::identity(nz, nz),
            phi_t: DMatrix::identity(nz, nz),
            tmp: DMatrix::zeros(nz, nz),
            h: DMatrix::zeros(r, nz),
            h_t: DMatrix::zeros(nz, r),
            hp: DMatrix::zeros(r, nz),
            s: DMatrix::zeros(r, r),
            s_factor: DMatrix::zeros(r, r),
            s_solved: DVector::zeros(r),
            kt: DMatrix::zeros(r, nz),
            k: DMatrix::zeros(nz, r),
            kr: DMatrix::zeros(nz, r),
            ikh: DMatrix::zeros(nz, nz),
            ikh_t: DMatrix::zeros(nz, nz),
            innovation: DVector::zeros(r),
            nis: f64::NAN,
            offset: vec![0.0; p],
            parameters,
            estimate_names,
            innovation_names,
            diagnostics: Vec::with_capacity(1 + nz + 2 * r),
            settings,
        })
    }

    /// The covariance `P` of `(x, p)` after the last update.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.covariance
    }

    /// The augmented estimate `ẑ = (x̂, p̂)`.
    pub fn augmented_state(&self) -> &[f64] {
        self.z.as_slice()
    }

    /// The innovation `ν` of the last update (NaN when it was skipped).
    pub fn innovation(&self) -> &[f64] {
        self.innovation.as_slice()
    }

    /// The innovation covariance `S` of the last update.
    pub fn innovation_covariance(&self) -> &DMatrix<f64> {
        &self.s
    }

    /// The normalised innovation squared `νᵀ S⁻¹ ν` of the last update (NaN when skipped).
    pub fn normalised_innovation_squared(&self) -> f64 {
        self.nis
    }

    /// Writes the augmented parameters of `ẑ` into the filter's model. An invalid value (a
    /// negative rate constant) is an error.
    fn write_parameters(&mut self) -> Result<(), ()> {
        for (j, name) in self.settings.augmented.iter().enumerate() {
            self.model
                .set_parameter(name, self.z[self.n + j])
                .map_err(|_| ())?;
        }
        Ok(())
    }

    /// `z⁻` and `P⁻` from `ẑ`, `P` and `u(k−1)`; false when they are not finite or the
    /// parameters are invalid for the model.
    fn predict(&mut self, u: &[f64]) -> bool {
        let n = self.n;
        if self.write_parameters().is_err() {
            return false;
        }
        // x⁻ and ∂F/∂x in one forward pass along the n state directions (∂F/∂u is not
        // needed).
        let x = &self.z.as_slice()[..n];
        self.model.step_tangents(
            x,
            u,
            &self.state_seeds,
            &self.input_seeds,
            n,
            &mut self.x_next,
            &mut self.tangents,
        );
        for i in 0..n {
            for j in 0..n {
                self.phi[(i, j)] = self.tangents[i * n + j];
            }
        }
        for j in 0..self.settings.augmented.len() {
            let name = &self.settings.augmented[j];
            let value = self.z[n + j];
            let h = PARAMETER_STEP * value.abs().max(1.0);
            let x = &self.z.as_slice()[..n];
            let plus = self.model.set_parameter(name, value + h);
            self.model.step(x, u, &mut self.x_plus);
            let minus = self.model.set_parameter(name, value - h);
            self.model.step(x, u, &mut self.x_minus);
            let restored = self.model.set_parameter(name, value);
            if plus.is_err() || minus.is_err() || restored.is_err() {
                return false;
            }
            for i in 0..n {
                self.phi[(i, n + j)] = (self.x_plus[i] - self.x_minus[i]) / (2.0 * h);
            }
        }
        self.phi.transpose_to(&mut self.phi_t);
        product_into(&mut self.tmp, &self.phi, &self.covariance);
        product_into(&mut self.covariance, &self.tmp, &self.phi_t);
        self.covariance += &self.settings.process_noise;
        self.z.as_mut_slice()[..n].copy_from_slice(&self.x_next);
        self.z.iter().all(|v| v.is_finite()) && self.covariance.iter().all(|v| v.is_finite())
    }

    /// The measurement update; false when `S` is not positive definite or the result is not
    /// finite.
    fn update(&mut self, y: &[f64]) -> bool {
        let n = self.n;
        let x = &self.z.as_slice()[..n];
        self.model.output(x, &mut self.y_model);
        self.model.output_jacobian(x, &mut self.c);
        self.h.fill(0.0);
        for (row, &i) in self.settings.measured.iter().enumerate() {
            self.innovation[row] = y[i] - self.y_model[i];
            for col in 0..n {
                self.h[(row, col)] = self.c[(i, col)];
            }
        }
        self.h.transpose_to(&mut self.h_t);
        self.hp.gemm(1.0, &self.h, &self.covariance, 0.0);
        self.s.copy_from(&self.settings.measurement_noise);
        self.s.gemm(1.0, &self.hp, &self.h_t, 1.0);
        // The factorisation consumes its matrix: it is given the reused buffer and hands it
        // back, so that an update allocates nothing.
        let r = self.s.nrows();
        let mut factor = std::mem::take(&mut self.s_factor);
        factor.copy_from(&self.s);
        let Some(cholesky) = factor.cholesky() else {
            self.s_factor = DMatrix::zeros(r, r);
            return false;
        };
        // Kᵀ = S⁻¹ H P (P and S symmetric).
        self.kt.copy_from(&self.hp);
        cholesky.solve_mut(&mut self.kt);
        self.kt.transpose_to(&mut self.k);
        self.s_solved.copy_from(&self.innovation);
        cholesky.solve_mut(&mut self.s_solved);
        self.s_factor = cholesky.unpack_dirty();
        self.nis = self.innovation.dot(&self.s_solved);
        self.z.gemv(1.0, &self.k, &self.innovation, 1.0);
        // Joseph form.
        self.ikh.gemm(-1.0, &self.k, &self.h, 0.0);
        for i in 0..self.ikh.nrows() {
            self.ikh[(i, i)] += 1.0;
        }
        self.ikh.transpose_to(&mut self.ikh_t);
        product_into(&mut self.tmp, &self.ikh, &self.covariance);
        product_into(&mut self.covariance, &self.tmp, &self.ikh_t);
        self.kr
            .gemm(1.0, &self.k, &self.settings.measurement_noise, 0.0);
        self.covariance.gemm(1.0, &self.kr, &self.kt, 1.0);
        let dim = self.covariance.nrows();
        for i in 0..dim {
            for j in 0..i {
                let mean = 0.5 * (self.covariance[(i, j)] + self.covariance[(j, i)]);
                self.covariance[(i, j)] = mean;
                self.covariance[(j, i)] = mean;
            }
        }
        self.nis.is_finite()
            && self.z.iter().all(|v| v.is_finite())
            && self.covariance.iter().all(|v| v.is_finite())
    }

    fn reset(&mut self) {
        self.z.copy_from(&self.last_good);
        self.covariance.copy_from(&self.settings.initial_covariance);
        self.innovation.fill(f64::NAN);
        self.nis = f64::NAN;
    }

    fn publish(&mut self) {
        for (j, entry) in self.parameters.iter_mut().enumerate() {
            entry.1 = self.z[self.n + j];
        }
        self.diagnostics.clear();
        self.diagnostics.push(("nis", self.nis));
        for (name, value) in self.estimate_names.iter().zip(self.z.iter()) {
            self.diagnostics.push((name, *value));
        }
        for (i, (innovation, variance)) in self.innovation_names.iter().enumerate() {
            self.diagnostics.push((innovation, self.innovation[i]));
            self.diagnostics.push((variance, self.s[(i, i)]));
        }
    }
}

/// `out = a·b` by plain loops. The covariance products are square matrices of the augmented
/// dimension (a handful of states and parameters); nalgebra's `gemm` hands matrices of that
/// size to `matrixmultiply`, which allocates a packing buffer on every call, and a step of the
/// filter must not allocate.
fn product_into(out: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>) {
    debug_assert_eq!(a.ncols(), b.nrows());
    for j in 0..b.ncols() {
        for i in 0..a.nrows() {
            let mut v = 0.0;
            for q in 0..a.ncols() {
                v += a[(i, q)] * b[(q, j)];
            }
            out[(i, j)] = v;
        }
    }
}

impl Estimator for ExtendedKalmanFilter {
    fn name(&self) -> &'static str {
        "ekf"
    }

    fn estimate(&mut self, obs: &Observation<'_>) -> Result<EstimateStatus, ControlError> {
        check_observation(obs, self.model.info())?;
        let mut status = EstimateStatus::Updated;
        if self.started {
            if self.predict(obs.previous_input) {
                // An update that fails below falls back to this prediction.
                self.last_good.copy_from(&self.z);
            } else {
                self.reset();
                status = EstimateStatus::Reset;
            }
        } else {
            self.started = true;
            self.z.copy_from(&self.initial);
            self.covariance.copy_from(&self.settings.initial_covariance);
        }
        // The step above used the parameters of the last interval; the measured values of this
        // sample hold from now on.
        self.measured_disturbances
            .apply(self.model.as_mut(), obs.measured_disturbances);
        let finite = self
            .settings
            .measured
            .iter()
            .all(|&i| obs.outputs[i].is_finite());
        if status == EstimateStatus::Updated {
            if !finite {
                self.innovation.fill(f64::NAN);
                self.nis = f64::NAN;
                status = EstimateStatus::Predicted;
            } else if !self.update(obs.outputs) {
                self.reset();
                status = EstimateStatus::Reset;
            }
        }
        self.last_good.copy_from(&self.z);
        self.publish();
        Ok(status)
    }

    fn state(&self) -> &[f64] {
        &self.z.as_slice()[..self.n]
    }

    fn output_offset(&self) -> &[f64] {
        &self.offset
    }

    fn estimated_parameters(&self) -> &[(String, f64)] {
        &self.parameters
    }

    fn diagnostics(&self) -> &[(&'static str, f64)] {
        &self.diagnostics
    }

    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }
}
