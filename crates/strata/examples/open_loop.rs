//! Drives the CSTR open loop from its operating point through the study's feed-temperature
//! step, and prints how far c_B drifts without a controller.
//!
//! `cargo run --release -p strata --example open_loop`

use strata::control::HoldController;
use strata::plants::{PlantKind, PlantSpec};
use strata::sim::{Event, EventAction, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plant = PlantSpec::new(PlantKind::Cstr).with_substeps(8).build()?;
    let u = strata::catalogue::CSTR_OPERATING_INPUT.to_vec();
    let state = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let sim = Simulation::new(plant, state, u.clone(), 180)?.with_events(vec![Event {
        time: 1100.0,
        action: EventAction::SetPlantParameter {
            name: "theta0".into(),
            value: 100.0,
            measured: true,
        },
    }]);
    let outcome = sim.run(&mut HoldController::new(u)?);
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
