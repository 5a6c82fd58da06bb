//! One seed gives bit-identical trajectories, whatever the thread pool the loop runs in.

mod lmga_support;

use lmga_support::{order_a, run, settings};

/// Short runs keep the debug test suite fast; 25 samples cover the opening transient.
const STEPS: usize = 25;

#[test]
fn same_seed_is_bit_identical_and_another_seed_differs() {
    let a = run(&order_a(), settings(20, 7), STEPS);
    let b = run(&order_a(), settings(20, 7), STEPS);
    assert!(a.same_signals(&b));
    let c = run(&order_a(), settings(20, 8), STEPS);
    assert!(
        !a.same_signals(&c),
        "a different seed should change the GA's choices"
    );
}

#[test]
fn thread_count_does_not_matter() {
    let in_pool = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        pool.install(|| run(&order_a(), settings(20, 3), STEPS))
    };
    let one = in_pool(1);
    let two = in_pool(2);
    assert!(one.same_signals(&two));
}
