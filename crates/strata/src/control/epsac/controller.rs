//! The nonlinear EPSAC controller (De Keyser 1998; SPEC B.3).

// Dense linear algebra with index arithmetic across several arrays reads clearer as loops.
#![allow(clippy::needless_range_loop)]

use super::response::{
    Dims, base_response, directional_matrix, linearised_matrix, perturbation_matrix,
};
use super::settings::{EpsacSettings, SensitivityMethod};
use super::workspace::EpsacWorkspace;
use crate::control::{ControlOutput, ControlStatus, Controller, Observation};
use crate::error::ControlError;
use crate::estimate::ParallelModelDisturbance;
use crate::model::DiscreteModel;
use crate::problem::Bounds;
use crate::solve::qp::{QpSolver, QpStatus};

/// Nonlinear EPSAC: per sample, starting from the previous optimal plan shifted by one
/// sample, repeat
/// 1. base response `y_base` of the nonlinear model driven by `u_base`, plus the disturbance
///    prediction `n(t+k|t)` of the model in parallel with the plant;
/// 2. `G` of `Y = Ȳ + G·U` (LTI, LTV or by perturbation, see [`SensitivityMethod`]);
/// 3. the QP in `U = [δu(t|t) … δu(t+Nu−1|t)]` of the tracking cost with the `u`, `Δu` and
///    softened `y` bounds; `u_base ← u_base + δu*`;
///
/// until `Σ(δu/s)² < ε` or the iteration cap.
///
/// Statuses: `Solved` (converged), `MaxIterations` (cap reached, the last iterate is applied),
/// `Infeasible` / `NumericalFailure` when a QP fails or the model gives non-finite values
/// during the base response: the shifted previous plan clipped to the bounds is applied.
/// A non-finite measurement gives `NumericalFailure` with the previous input held (clipped
/// to the input bounds) and leaves the disturbance estimate unchanged. Wrong dimensions and a
/// non-finite previous input are errors.
///
/// The model in parallel starts from the plant state of the first observation (or from
/// [`EpsacController::with_model_state`]) and is then driven by the applied inputs only.
/// Measured disturbances of the observation (for example `theta0`) are written into the
/// controller's model when it has a parameter of that name.
#[derive(Debug, Clone)]
pub struct EpsacController {
    model: Box<dyn DiscreteModel>,
    bounds: Bounds,
    settings: EpsacSettings,
    workspace: EpsacWorkspace,
    disturbance: ParallelModelDisturbance,
    qp: QpSolver,
    initial_state: Option<Vec<f64>>,
    applied_disturbances: Vec<(String, f64)>,
    name: String,
}

/// Result of one EPSAC step before it is turned into a [`ControlOutput`].
struct StepResult {
    status: ControlStatus,
    iterations: usize,
    converged: bool,
    final_du2: f64,
    qp_iterations: usize,
    slack: f64,
}

impl EpsacController {
    /// An EPSAC controller on the prediction model `model` with bounds `bounds`.
    pub fn new(
        model: Box<dyn DiscreteModel>,
        bounds: Bounds,
        settings: EpsacSettings,
    ) -> Result<Self, ControlError> {
        let info = model.info();
        settings.validate(info)?;
        bounds.validate(info)?;
        let dims = Dims::new(model.as_ref(), &settings.cost);
        let workspace =
            EpsacWorkspace::new(dims, &settings.cost, &bounds, settings.perturbation_step);
        let qp = QpSolver::new(settings.qp, settings.qp_backend).map_err(|e| {
            ControlError::InvalidSetting {
                field: "qp".into(),
                value: e.to_string(),
                accepted: "valid QP settings".into(),
            }
        })?;
        let name = format!("epsac_{}", settings.sensitivity.as_str());
        Ok(Self {
            disturbance: ParallelModelDisturbance::new(settings.disturbance, dims.n, dims.p),
            model,
            bounds,
            settings,
            workspace,
            qp,
            initial_state: None,
            applied_disturbances: Vec::new(),
            name,
        })
    }

    /// Starts the model in parallel from `state` instead of the first observed plant state.
    pub fn with_model_state(mut self, state: Vec<f64>) -> Result<Self, ControlError> {
        let n = self.workspace.dims.n;
        if state.len() != n {
            return Err(ControlError::DimensionMismatch {
                what: "model state".into(),
                expected: n,
                found: state.len(),
            });
        }
        self.initial_state = Some(state);
        Ok(self)
    }

    /// Settings in use.
    pub fn settings(&self) -> &EpsacSettings {
        &self.settings
    }

    /// The workspace (current base plan).
    pub fn workspace(&self) -> &EpsacWorkspace {
        &self.workspace
    }

    fn check_dimensions(&self, obs: &Observation<'_>) -> Result<(), ControlError> {
        let d = self.workspace.dims;
        let checks = [
            ("outputs", obs.outputs.len(), d.p),
            ("previous_input", obs.previous_input.len(), d.m),
            ("reference", obs.reference.len(), d.p),
            ("state", obs.state.len(), d.n),
        ];
        for (what, found, expected) in checks {
            if found != expected {
                return Err(ControlError::DimensionMismatch {
                    what: what.into(),
                    expected,
                    found,
                });
            }
        }
        if let Some(v) = obs.previous_input.iter().find(|v| !v.is_finite()) {
            return Err(ControlError::InvalidSetting {
                field: "previous_input".into(),
                value: v.to_string(),
                accepted: "finite inputs u(k−1) (the input applied at the previous sample)".into(),
            });
        }
        Ok(())
    }

    fn apply_measured_disturbances(&mut self, measured: &[(String, f64)]) {
        for (name, value) in measured {
            let known = self
                .applied_disturbances
                .iter_mut()
                .find(|(n, _)| n == name);
            match known {
                Some(entry) if entry.1.to_bits() == value.to_bits() => {}
                Some(entry) => {
                    entry.1 = *value;
                    let _ignored_if_unknown = self.model.set_parameter(name, *value);
                }
                None => {
                    self.applied_disturbances.push((name.clone(), *value));
                    let _ignored_if_unknown = self.model.set_parameter(name, *value);
                }
            }
        }
    }

    /// Shifts the previous plan by one sample, holds it after `Nu`, clips it to the input
    /// bounds and keeps a copy as the fallback.
    fn shift_plan(&mut self, previous_input: &[f64], first: bool) {
        let d = self.workspace.dims;
        let m = d.m;
        let ws = &mut self.workspace;
        if first {
            for k in 0..d.n2 {
                ws.plan[k * m..(k + 1) * m].copy_from_slice(previous_input);
            }
        } else {
            ws.plan.copy_within(m.., 0);
        }
        for k in d.nu..d.n2 {
            ws.plan.copy_within((d.nu - 1) * m..d.nu * m, k * m);
        }
        for k in 0..d.n2 {
            for l in 0..m {
                let v = &mut ws.plan[k * m + l];
                *v = self.bounds.input[l].clamp(*v);
            }
        }
        ws.fallback.copy_from_slice(&ws.plan);
    }

    fn fallback_input(&mut self, previous_input: &[f64]) -> Vec<f64> {
        let m = self.workspace.dims.m;
        let ws = &mut self.workspace;
        ws.plan.copy_from_slice(&ws.fallback);
        for l in 0..m {
            let feasible = self.bounds.feasible_input(l, previous_input[l]);
            ws.plan[l] = feasible.clamp(ws.plan[l]);
        }
        ws.plan[..m].to_vec()
    }

    fn iterate(&mut self, obs: &Observation<'_>) -> StepResult {
        let d = self.workspace.dims;
        let cols = d.cols();
        let mut result = StepResult {
            status: ControlStatus::MaxIterations,
            iterations: 0,
            converged: false,
            final_du2: f64::NAN,
            qp_iterations: 0,
            slack: 0.0,
        };
        let model = self.model.as_ref();
        for iteration in 1..=self.settings.max_iterations {
            result.iterations = iteration;
            let ws = &mut self.workspace;
            let x0 = self.disturbance.state();
            if !base_response(model, d, x0, &ws.plan, &mut ws.states, &mut ws.outputs) {
                result.status = ControlStatus::NumericalFailure;
                return result;
            }
            let ok = match self.settings.sensitivity {
                // LTI: linearised once per sample, at the first iteration.
                SensitivityMethod::Lti if iteration > 1 => true,
                SensitivityMethod::Lti => linearised_matrix(
                    model,
                    d,
                    false,
                    &ws.states,
                    &ws.plan,
                    &mut ws.buffers,
                    &mut ws.g,
                ),
                SensitivityMethod::Ltv => linearised_matrix(
                    model,
                    d,
                    true,
                    &ws.states,
                    &ws.plan,
                    &mut ws.buffers,
                    &mut ws.g,
                ),
                SensitivityMethod::LtvDirectional => directional_matrix(
                    model,
                    d,
                    &ws.states,
                    &ws.plan,
                    &ws.steps,
                    &mut ws.buffers,
                    &mut ws.g,
                ),
                SensitivityMethod::Perturbation => perturbation_matrix(
                    model,
                    d,
                    x0,
                    &ws.plan,
                    &ws.outputs,
                    &ws.steps,
                    &mut ws.buffers,
                    &mut ws.g,
                ),
            };
            if !ok {
                result.status = ControlStatus::NumericalFailure;
                return result;
            }
            ws.assemble(
                &self.settings.cost,
                &self.bounds,
                obs.reference,
                self.disturbance.prediction(),
                obs.previous_input,
                self.settings.slack_weight,
                self.settings.slack_linear_weight,
                self.settings.hessian_regularisation,
            );
            let solution = match self.qp.solve(&ws.qp) {
                Ok(solution) => solution,
                Err(_) => {
                    result.status = ControlStatus::NumericalFailure;
                    return result;
                }
            };
            result.qp_iterations += solution.iterations;
            match solution.status {
                QpStatus::Solved => {}
                QpStatus::Infeasible => {
                    result.status = ControlStatus::Infeasible;
                    return result;
                }
                _ => {
                    result.status = ControlStatus::NumericalFailure;
                    return result;
                }
            }
            let scaled = &solution.point[..cols];
            result.slack = solution.point[cols..].iter().copied().fold(0.0, f64::max);
            let du2: f64 = scaled.iter().map(|v| v * v).sum();
            for k in 0..d.n2 {
                let block = d.block(k);
                for l in 0..d.m {
                    // The QP meets the bounds up to rounding; the projection removes it.
                    let bound = if k == 0 {
                        self.bounds.feasible_input(l, obs.previous_input[l])
                    } else {
                        self.bounds.input[l]
                    };
                    let v = &mut ws.plan[k * d.m + l];
                    *v = bound.clamp(*v + scaled[block * d.m + l] * ws.scales[l]);
                }
            }
            result.final_du2 = du2;
            if du2 < self.settings.tolerance {
                result.converged = true;
                result.status = ControlStatus::Solved;
                return result;
            }
        }
        result
    }
}

impl Controller for EpsacController {
    fn name(&self) -> &str {
        &self.name
    }

    fn compute(&mut self, obs: &Observation<'_>) -> Result<ControlOutput, ControlError> {
        self.check_dimensions(obs)?;
        let first = !self.disturbance.is_started();
        if first {
            let start = self
                .initial_state
                .clone()
                .unwrap_or_else(|| obs.state.to_vec());
            self.disturbance.start(&start);
        } else {
            self.disturbance
                .advance(self.model.as_ref(), obs.previous_input);
        }
        self.apply_measured_disturbances(obs.measured_disturbances);
        self.shift_plan(obs.previous_input, first);
        let measured_ok = obs.outputs.iter().all(|v| v.is_finite());
        if !measured_ok {
            let held: Vec<f64> = obs
                .previous_input
                .iter()
                .zip(&self.bounds.input)
                .map(|(u, b)| b.clamp(*u))
                .collect();
            let mut out = ControlOutput::new(held, ControlStatus::NumericalFailure, 0);
            out.diagnostics = vec![("converged", 0.0), ("non_finite_measurement", 1.0)];
            return Ok(out);
        }
        let step = if self.disturbance.update(self.model.as_ref(), obs.outputs) {
            self.iterate(obs)
        } else {
            StepResult {
                status: ControlStatus::NumericalFailure,
                iterations: 0,
                converged: false,
                final_du2: f64::NAN,
                qp_iterations: 0,
                slack: 0.0,
            }
        };
        let input = match step.status {
            ControlStatus::Solved | ControlStatus::MaxIterations => {
                self.workspace.plan[..self.workspace.dims.m].to_vec()
            }
            _ => {
                self.qp.reset();
                self.fallback_input(obs.previous_input)
            }
        };
        let mut out = ControlOutput::new(input, step.status, step.iterations);
        out.diagnostics = vec![
            ("converged", f64::from(u8::from(step.converged))),
            ("final_du2", step.final_du2),
            ("qp_iterations", step.qp_iterations as f64),
            ("output_slack", step.slack),
        ];
        Ok(out)
    }
}
