//! Equation models as plants: [`ContinuousEquations`] is a [`ContinuousDynamics`] (discretise
//! it with [`Discretized`](crate::model::Discretized)), [`DifferenceEquations`] a
//! [`DiscreteDynamics`] (wrap it in [`ExactDiscrete`](crate::model::ExactDiscrete)); both get
//! the exact dual-number Jacobians and sensitivities of the built-in plants.

use super::model::EquationModel;
use super::system::EquationForm;
use crate::error::ModelError;
use crate::model::{ContinuousDynamics, DiscreteDynamics, ModelInfo, Parameter, Scalar};

fn form_error(expected: EquationForm) -> ModelError {
    ModelError::InvalidSetting {
        field: "form".into(),
        value: match expected {
            EquationForm::Continuous => "difference equations (next.NAME)".into(),
            EquationForm::Difference => "derivatives (der.NAME)".into(),
        },
        accepted: match expected {
            EquationForm::Continuous => "derivatives der.NAME for a continuous plant".into(),
            EquationForm::Difference => "next states next.NAME for a difference equation".into(),
        },
    }
}

/// `ẋ = f(x, u)` given by expressions.
#[derive(Debug, Clone)]
pub struct ContinuousEquations {
    model: EquationModel,
}

impl ContinuousEquations {
    /// Wraps a compiled model whose equations are derivatives.
    pub fn new(model: EquationModel) -> Result<Self, ModelError> {
        if model.form() != EquationForm::Continuous {
            return Err(form_error(EquationForm::Continuous));
        }
        Ok(Self { model })
    }

    /// The compiled model.
    pub fn model(&self) -> &EquationModel {
        &self.model
    }
}

impl ContinuousDynamics for ContinuousEquations {
    fn info(&self) -> &ModelInfo {
        self.model.info()
    }

    #[inline]
    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]) {
        self.model.evaluate(x, u, dx);
    }

    #[inline]
    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        self.model.evaluate_outputs(x, y);
    }

    fn outputs_are_states(&self) -> bool {
        self.model.outputs_are_states()
    }

    fn parameters(&self) -> Vec<Parameter> {
        self.model.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        self.model.set_parameter(name, value)
    }
}

/// `x(k+1) = F(x(k), u(k))` given by expressions, with its sample time.
#[derive(Debug, Clone)]
pub struct DifferenceEquations {
    model: EquationModel,
    sample_time: f64,
}

impl DifferenceEquations {
    /// Wraps a compiled model whose equations are next states, stated for `sample_time`
    /// seconds.
    pub fn new(model: EquationModel, sample_time: f64) -> Result<Self, ModelError> {
        if model.form() != EquationForm::Difference {
            return Err(form_error(EquationForm::Difference));
        }
        if !(sample_time.is_finite() && sample_time > 0.0) {
            return Err(ModelError::InvalidSetting {
                field: "sample_time".into(),
                value: sample_time.to_string(),
                accepted: "a finite number of seconds > 0".into(),
            });
        }
        Ok(Self { model, sample_time })
    }

    /// The compiled model.
    pub fn model(&self) -> &EquationModel {
        &self.model
    }
}

impl DiscreteDynamics for DifferenceEquations {
    fn info(&self) -> &ModelInfo {
        self.model.info()
    }

    fn sample_time(&self) -> f64 {
        self.sample_time
    }

    #[inline]
    fn step<S: Scalar>(&self, x: &[S], u: &[S], x_next: &mut [S]) {
        self.model.evaluate(x, u, x_next);
    }

    #[inline]
    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        self.model.evaluate_outputs(x, y);
    }

    fn outputs_are_states(&self) -> bool {
        self.model.outputs_are_states()
    }

    fn parameters(&self) -> Vec<Parameter> {
        self.model.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), ModelError> {
        self.model.set_parameter(name, value)
    }
}
