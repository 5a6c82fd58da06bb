//! The chapter's Fig. 6 with the library API: LMGA, priority order g1 ≻ g2 ≻ g3, p = 20.
//!
//! `cargo run --release -p strata --example lmga_two_tank`

use strata::control::lmga::{LmgaController, LmgaSettings};
use strata::parametrize::Parametrization;
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::{
    Bounds, ControlProblem, Goal, GoalSignal, Horizon, Interval, Objective, Priorities,
};
use strata::sim::Simulation;

fn main() -> Result<(), strata::StrataError> {
    let plant = PlantSpec::new(PlantKind::TwoTank).build()?;
    let bounds = Bounds {
        input: vec![Interval {
            low: 20.0,
            high: 80.0,
        }],
        input_rate: vec![Interval {
            low: -5.0,
            high: 5.0,
        }],
        output: vec![
            Interval {
                low: 0.0,
                high: 100.0
            };
            2
        ],
    };
    // Goals are properties of the problem; the order of the levels is the priority.
    let priorities = Priorities::lexicographic(vec![
        Goal::range("g1", GoalSignal::Output(0), 40.0, 60.0),
        Goal::range("g2", GoalSignal::Output(1), 20.0, 40.0),
        Goal::setpoint("g3", GoalSignal::Output(1), 30.0, 0.95),
    ]);
    // One problem: the model, p = 20, the stair-like plan with β = 0.85, bounds, the goals.
    let mut problem = ControlProblem::new(plant.clone(), Objective::Prioritised(priorities));
    problem.horizon = Horizon::new(20, 1);
    problem.parametrization = Parametrization::stair_like(0.85);
    problem.bounds = bounds;
    let mut settings = LmgaSettings::default(); // M = 10, 20 generations, λ = 0.9, σ² = 5
    settings.ga.seed = 1;
    let mut controller = LmgaController::new(problem, settings)?;
    let simulation = Simulation::new(plant, vec![80.0, 0.0], vec![20.0], 150)?;
    let outcome = simulation.run(&mut controller);
    if let Some(error) = outcome.error {
        return Err(error.into());
    }
    let t = &outcome.trajectory;
    println!(
        "steady state (100-150 s): y1 = {:.3} %, y2 = {:.3} %, u = {:.3} %",
        t.output_mean("y1", 100.0, 150.0).unwrap_or(f64::NAN),
        t.output_mean("y2", 100.0, 150.0).unwrap_or(f64::NAN),
        t.input_mean("u", 100.0, 150.0).unwrap_or(f64::NAN),
    );
    Ok(())
}
