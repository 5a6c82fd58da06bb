//! Nonlinear EPSAC on a user-written plant: a tank of cross-section 0.5 m² whose level h obeys
//! `0.5·ḣ = q_in − sqrt(h)`, filled from 0.25 m to 1.5 m with the inflow q_in ∈ [0, 2].
//! Run with `cargo run --example epsac_custom_plant`.

use strata::control::{EpsacController, EpsacSettings};
use strata::error::ModelError;
use strata::model::{
    ContinuousDynamics, DiscreteModel, Discretized, Integrator, ModelInfo, Parameter,
};
use strata::model::{Scalar, Signal};
use strata::problem::{Bounds, ControlProblem, Horizon, Interval, Objective, Tracking};
use strata::sim::Simulation;

/// The tank; its outflow coefficient c = 1 m^2.5/s is fixed (no tunable parameters).
#[derive(Debug, Clone)]
struct Tank(ModelInfo);

impl ContinuousDynamics for Tank {
    fn info(&self) -> &ModelInfo {
        &self.0
    }
    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]) {
        dx[0] = (u[0] - x[0].sqrt()) / 0.5;
    }
    fn output<S: Scalar>(&self, x: &[S], y: &mut [S]) {
        y[0] = x[0];
    }
    fn parameters(&self) -> Vec<Parameter> {
        Vec::new()
    }
    fn set_parameter(&mut self, name: &str, _value: f64) -> Result<(), ModelError> {
        let (model, name, known) = ("tank".into(), name.into(), String::new());
        Err(ModelError::UnknownParameter { model, name, known })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let level = || Signal::new("h", "m", "level");
    let info = ModelInfo {
        name: "tank".into(),
        states: vec![level()],
        inputs: vec![Signal::new("q_in", "m^3/s", "inflow")],
        outputs: vec![level()],
        seconds_per_time_unit: 1.0,
    };
    let plant: Box<dyn DiscreteModel> =
        Box::new(Discretized::new(Tank(info), 0.5, 4, Integrator::Rk4)?);
    let bounds = Bounds {
        input: vec![Interval::new(0.0, 2.0)?],
        input_rate: vec![Interval::new(-0.2, 0.2)?],
        output: vec![Interval::new(0.0, 2.0)?],
    };
    let tracking = Tracking {
        move_weights: vec![0.1],
        ..Default::default()
    };
    let mut problem = ControlProblem::new(plant.clone(), Objective::Tracking(tracking));
    problem.horizon = Horizon::new(10, 2);
    problem.bounds = bounds;
    let mut controller = EpsacController::new(problem, EpsacSettings::default(), vec![0.25])?;
    let sim = Simulation::new(plant, vec![0.25], vec![0.5], 60)?.with_reference("h", 1.5)?;
    let outcome = sim.run(&mut controller);
    for s in outcome.trajectory.steps.iter().step_by(6) {
        let (h, q) = (s.outputs[0], s.input[0]);
        let (t, status, iterations) = (s.time, s.status, s.iterations);
        println!("t = {t:4.1} s  h = {h:.4}  q_in = {q:.4}  {status:?}, iterations {iterations}");
    }
    Ok(())
}
