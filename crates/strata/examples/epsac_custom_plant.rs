//! Nonlinear EPSAC on a user-written plant: a tank of cross-section 0.5 m² whose level h obeys
//! `0.5·ḣ = q_in − sqrt(h)`, filled from 0.25 m to 1.5 m with the inflow q_in ∈ [0, 2].
//! Run with `cargo run --example epsac_custom_plant`; it prints a few samples and writes
//! `trajectory.csv`, `summary.json` and `plot.svg` into a temporary directory.

use strata::control::{EpsacController, EpsacSettings};
use strata::figure::Figure;
use strata::io::{RunSummary, write_figure_svg, write_summary_json, write_trajectory_csv};
use strata::model::DiscreteModel;
use strata::model::{ContinuousDynamics, Discretized, Integrator, ModelInfo, Real};
use strata::model::{Scalar, Signal};
use strata::problem::{Bounds, ControlProblem, Horizon, Interval, Objective, Tracking};
use strata::sim::{Simulation, Summary};

/// The tank; its outflow coefficient c = 1 m^2.5/s is fixed. The output (the level) is the
/// state and there are no tunable parameters, so the trait's defaults serve for `output`,
/// `parameters` and `set_parameter`.
#[derive(Debug, Clone)]
struct Tank(ModelInfo);

impl ContinuousDynamics for Tank {
    fn info(&self) -> &ModelInfo {
        &self.0
    }
    fn rhs<S: Scalar>(&self, x: &[S], u: &[S], dx: &mut [S]) {
        // An empty tank has no outflow: max(h, 0) keeps the square root real.
        dx[0] = Real(2.0) * (u[0] - x[0].max(S::from(0.0)).sqrt());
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
    problem.bounds = bounds.clone();
    let mut controller = EpsacController::new(problem, EpsacSettings::default(), vec![0.25])?;
    let sim = Simulation::new(plant, vec![0.25], vec![0.5], 60)?.with_reference("h", 1.5)?;
    let outcome = sim.run(&mut controller);
    for s in outcome.trajectory.steps.iter().step_by(6) {
        let (h, q) = (s.outputs[0], s.input[0]);
        let (t, status, iterations) = (s.time, s.status, s.iterations);
        println!("t = {t:4.1} s  h = {h:.4}  q_in = {q:.4}  {status:?}, iterations {iterations}");
    }
    let dir =
        std::env::temp_dir().join(format!("strata-epsac-custom-plant-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let trajectory = &outcome.trajectory;
    let mut csv = std::io::BufWriter::new(std::fs::File::create(dir.join("trajectory.csv"))?);
    write_trajectory_csv(&mut csv, trajectory)?;
    let summary = Summary::of(trajectory, &bounds);
    let run = RunSummary {
        scenario: "epsac_custom_plant",
        description: "EPSAC fills a tank from 0.25 m to 1.5 m",
        controller: "epsac_lti",
        trajectory,
        summary: &summary,
        error: None,
    };
    write_summary_json(&mut std::fs::File::create(dir.join("summary.json"))?, &run)?;
    let figure = Figure::standard("plot", "EPSAC on a tank", trajectory.clone(), &bounds, &[]);
    write_figure_svg(&mut std::fs::File::create(dir.join("plot.svg"))?, &figure)?;
    println!(
        "wrote trajectory.csv, summary.json and plot.svg to {}",
        dir.display()
    );
    Ok(())
}
