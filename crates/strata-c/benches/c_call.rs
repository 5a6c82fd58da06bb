//! The C boundary's own cost: `strata_controller_step` against the library's
//! `OnlineController::step` that it wraps, on the two-tank open-loop scenario (a schedule:
//! the controller itself costs well under a microsecond, so the boundary is not lost in it).
//! Criterion times both; then both are timed again in alternating batches of 1000 steps, in
//! one run, and the median per-step difference (the size checks, the slices, `catch_unwind`,
//! the copy of the input) is printed.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use strata::online::OnlineController;
use strata::scenario::Scenario;
use strata_c::{
    STRATA_OK, StrataController, StrataStatus, strata_controller_free,
    strata_controller_from_scenario, strata_controller_step,
};

const FILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/two_tank/open_loop.toml"
);

struct C(*mut StrataController);

impl C {
    fn new(text: &str) -> Self {
        let mut error = std::ptr::null_mut();
        // SAFETY: a valid text and error slot.
        let ctl = unsafe {
            strata_controller_from_scenario(text.as_ptr().cast(), text.len(), &mut error)
        };
        assert!(!ctl.is_null(), "the scenario builds");
        Self(ctl)
    }

    fn step(&mut self, y: &[f64], u: &mut [f64]) {
        let mut status = StrataStatus::Other;
        // SAFETY: a controller of the library, y and u valid for their counts.
        let code = unsafe {
            strata_controller_step(
                self.0,
                y.as_ptr(),
                y.len(),
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                u.as_mut_ptr(),
                u.len(),
                &mut status,
            )
        };
        assert_eq!(code, STRATA_OK);
    }
}

impl Drop for C {
    fn drop(&mut self) {
        // SAFETY: created by strata_controller_from_scenario, freed once.
        unsafe { strata_controller_free(self.0) };
    }
}

fn bench(c: &mut Criterion) {
    let text = std::fs::read_to_string(FILE).expect("the scenario");
    let built = |text: &str| {
        OnlineController::from_scenario(Scenario::from_toml_str(text, FILE).expect("parses"))
            .expect("builds")
    };
    let mut rust = built(&text);
    let mut ffi = C::new(&text);
    let y = [80.0, 0.0];
    let mut u = [0.0];
    c.bench_function("c boundary/strata_controller_step", |b| {
        b.iter(|| ffi.step(black_box(&y), &mut u));
    });
    c.bench_function("c boundary/OnlineController::step", |b| {
        b.iter(|| {
            black_box(rust.step(black_box(&y), None).expect("steps"));
        });
    });
    const BATCH: u32 = 1000;
    let mut differences: Vec<f64> = (0..400)
        .map(|_| {
            let started = Instant::now();
            for _ in 0..BATCH {
                ffi.step(black_box(&y), &mut u);
            }
            let through_c = started.elapsed();
            let started = Instant::now();
            for _ in 0..BATCH {
                black_box(rust.step(black_box(&y), None).expect("steps"));
            }
            let direct = started.elapsed();
            (through_c.as_secs_f64() - direct.as_secs_f64()) * 1e9 / f64::from(BATCH)
        })
        .collect();
    differences.sort_by(f64::total_cmp);
    let at = |q: f64| differences[((differences.len() - 1) as f64 * q).round() as usize];
    println!(
        "C boundary, strata_controller_step minus OnlineController::step: median {:.1} ns, p10 {:.1} ns, p90 {:.1} ns per step ({} alternating batches of {BATCH})",
        at(0.5),
        at(0.1),
        at(0.9),
        differences.len()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
