//! Drives the CSTR open loop from its operating point through the study's feed-temperature
//! step, and prints how far c_B drifts without a controller.
//!
//! `cargo run --release -p strata --example open_loop`

use strata::control::HoldController;
use strata::plants::{PlantKind, PlantSpec};
use strata::problem::Bounds;
use strata::sim::{Event, EventAction, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plant = PlantSpec::new(PlantKind::Cstr).with_substeps(8).build()?;
    let bounds = Bounds::unbounded(plant.info());
    let u = strata::catalogue::CSTR_OPERATING_INPUT.to_vec();
    let sim = Simulation {
        plant,
        initial_state: strata::catalogue::CSTR_OPERATING_STATE.to_vec(),
        initial_input: u.clone(),
        initial_reference: vec![f64::NAN; 4],
        steps: 180,
        events: vec![Event {
            time: 1100.0,
            action: EventAction::SetPlantParameter {
                name: "theta0".into(),
                value: 100.0,
                measured: true,
            },
        }],
        bounds,
        noise: None,
    };
    let outcome = sim.run(&mut HoldController::new(u)?, &mut |_, _| {});
    if let Some(error) = outcome.error {
        return Err(error.into());
    }
    let c_b = outcome.trajectory.output("c_B").unwrap_or_default();
    let first = c_b.first().copied().unwrap_or(f64::NAN);
    let last = c_b.last().copied().unwrap_or(f64::NAN);
    println!(
        "c_B: {first:.4} mol/l at t = 0, {last:.4} mol/l at t = 3580 s (theta0 100 °C from 1100 s)"
    );
    Ok(())
}
