//! EPSAC LTV on the van de Vusse CSTR, the study's Fig. 2 scenario (SPEC B.6).

use strata::control::{EpsacController, EpsacSettings, SensitivityMethod};
use strata::plants::{CstrExtreme, PlantKind, PlantSpec, UNCERTAIN_PARAMETERS};
use strata::problem::{ControlProblem, Horizon, Objective, Tracking};
use strata::sim::{Event, EventAction, Simulation};

/// The study's requirement on c_B (SPEC B.6).
const C_B_TOLERANCE: f64 = 0.02;

fn extreme_value(name: &str, extreme: CstrExtreme) -> f64 {
    let p = PlantKind::Cstr
        .parameters()
        .into_iter()
        .find(|p| p.name == name)
        .expect("known parameter");
    let delta = p.uncertainty.expect("uncertain parameter");
    match extreme {
        CstrExtreme::Plus => p.nominal + delta,
        CstrExtreme::Minus => p.nominal - delta,
        CstrExtreme::Nominal => p.nominal,
    }
}

#[test]
fn fig2_scenario_meets_the_tolerance_after_every_event() {
    let mut spec = PlantSpec::new(PlantKind::Cstr).with_substeps(10);
    for name in UNCERTAIN_PARAMETERS {
        spec = spec.with_parameter(name, extreme_value(name, CstrExtreme::Plus));
    }
    let plant = spec.build().expect("plant");
    let model = PlantSpec::new(PlantKind::Cstr).build().expect("model");
    let bounds = strata::catalogue::cstr_bounds();
    let mut events = vec![
        Event {
            time: 400.0,
            action: EventAction::SetReference {
                output: 1,
                value: 0.8,
            },
        },
        Event {
            time: 1100.0,
            action: EventAction::SetPlantParameter {
                name: "theta0".into(),
                value: 100.0,
                measured: true,
            },
        },
        Event {
            time: 2300.0,
            action: EventAction::SetReference {
                output: 1,
                value: 1.09,
            },
        },
        Event {
            time: 3000.0,
            action: EventAction::SetPlantParameter {
                name: "theta0".into(),
                value: 115.0,
                measured: true,
            },
        },
    ];
    for name in UNCERTAIN_PARAMETERS {
        events.push(Event {
            time: 1800.0,
            action: EventAction::SetPlantParameter {
                name: name.into(),
                value: extreme_value(name, CstrExtreme::Minus),
                measured: false,
            },
        });
    }
    let x0 = strata::catalogue::CSTR_OPERATING_STATE.to_vec();
    let sim = Simulation::new(plant, x0.clone(), vec![14.19, -1113.5], 180)
        .and_then(|s| s.with_reference("c_B", 1.09))
        .expect("simulation")
        .with_events(events);
    let settings = EpsacSettings {
        sensitivity: SensitivityMethod::Ltv,
        ..EpsacSettings::default()
    };
    let mut problem = ControlProblem::new(model, Objective::Tracking(Tracking::default()));
    problem.horizon = Horizon::new(3, 1);
    problem.bounds = bounds.clone();
    let mut c = EpsacController::new(problem, settings, x0).expect("valid");
    let out = sim.run(&mut c);
    assert!(out.error.is_none(), "{:?}", out.error);
    let t = &out.trajectory;
    for s in &t.steps {
        for (l, u) in s.input.iter().enumerate() {
            assert!(
                bounds.input[l].contains(*u, 0.0),
                "t = {}: input {l} = {u}",
                s.time
            );
        }
    }
    for end in [400.0, 1100.0, 1800.0, 2300.0, 3000.0, 3600.0] {
        let last = t
            .steps
            .iter()
            .rev()
            .find(|s| s.time < end - 1.0)
            .expect("sample");
        let error = (last.outputs[1] - last.reference[1]).abs();
        assert!(
            error <= C_B_TOLERANCE,
            "before t = {end}: c_B = {}, reference {}",
            last.outputs[1],
            last.reference[1]
        );
    }
}

#[test]
fn catalogue_experiments_pass() {
    for id in ["epsac-g-vectors", "epsac-robot", "epsac-cstr-fig2"] {
        let experiment = strata::catalogue::experiments()
            .into_iter()
            .find(|e| e.id == id)
            .unwrap_or_else(|| panic!("experiment {id} is registered"));
        let result = (experiment.run)().unwrap_or_else(|e| panic!("{id} runs: {e}"));
        assert!(!result.checks.is_empty());
        for c in &result.checks {
            eprintln!(
                "{}: expected {} measured {} pass {} ({})",
                c.name, c.expected, c.measured, c.pass, c.detail
            );
        }
        for n in &result.notes {
            eprintln!("note: {n}");
        }
        let failed: Vec<_> = result.checks.iter().filter(|c| !c.pass).collect();
        assert!(failed.is_empty(), "{id}: failed checks {failed:#?}");
        assert!(!result.figures.is_empty() || id == "epsac-g-vectors");
    }
}
