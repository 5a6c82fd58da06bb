//! No heap allocation in `strata_controller_step` after the first step, measurements,
//! references and measured disturbances included: a counting global allocator
//! (`allocation-counter`, the calling thread only) counts the allocations of each call over
//! a closed loop of the robot's EPSAC and NMPC scenarios and the CSTR's EPSAC (which measures
//! a disturbance).

use strata::scenario::Scenario;
use strata_c::{
    STRATA_OK, StrataStatus, strata_controller_free, strata_controller_from_scenario,
    strata_controller_sizes, strata_controller_step,
};

fn allocations_per_step(file: &str, steps: usize) -> Vec<u64> {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let built = Scenario::from_toml_str(&text, file)
        .unwrap()
        .build()
        .unwrap();
    let plant = built.simulation.plant().clone_box();
    let mut x = built.simulation.initial_state().to_vec();
    let mut x_next = x.clone();
    let reference = built.simulation.initial_reference().to_vec();
    let mut error = std::ptr::null_mut();
    // SAFETY: a valid text and error slot.
    let ctl =
        unsafe { strata_controller_from_scenario(text.as_ptr().cast(), text.len(), &mut error) };
    assert!(!ctl.is_null());
    let (mut ny, mut nu, mut nd) = (0, 0, 0);
    // SAFETY: a controller and valid out pointers.
    unsafe { strata_controller_sizes(ctl, &mut ny, &mut nu, &mut nd) };
    let mut y = vec![0.0; ny];
    let mut u = vec![0.0; nu];
    // The plant's own parameter values, measured (each finite: all are set every step).
    let measured: Vec<f64> = plant.parameters().iter().map(|p| p.value).collect();
    assert_eq!(measured.len(), nd);
    let mut status = StrataStatus::Other;
    let mut counts = Vec::with_capacity(steps);
    for _ in 0..steps {
        plant.output(&x, &mut y);
        let mut code = 0;
        let info = allocation_counter::measure(|| {
            // SAFETY: each pointer is valid for its count.
            code = unsafe {
                strata_controller_step(
                    ctl,
                    y.as_ptr(),
                    ny,
                    reference.as_ptr(),
                    ny,
                    measured.as_ptr(),
                    nd,
                    u.as_mut_ptr(),
                    nu,
                    &mut status,
                )
            };
        });
        assert_eq!(code, STRATA_OK);
        counts.push(info.count_total);
        plant.step(&x, &u, &mut x_next);
        std::mem::swap(&mut x, &mut x_next);
    }
    // SAFETY: a controller of this library, not used afterwards.
    unsafe { strata_controller_free(ctl) };
    counts
}

#[test]
fn a_c_step_allocates_nothing_after_the_first() {
    for file in [
        "robot/epsac_setpoint.toml",
        "robot/nmpc_setpoint.toml",
        "cstr/epsac_fig2.toml",
    ] {
        let counts = allocations_per_step(file, 12);
        assert!(
            counts[1..].iter().all(|c| *c == 0),
            "{file}: allocations per step {counts:?}"
        );
    }
}
