//! One seed gives bit-identical trajectories, also when several seeded closed loops run at the
//! same time on different threads (no shared random stream, cache or global state).

mod lmga_support;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use lmga_support::{order_a, run, settings};
use rayon::prelude::*;
use strata::sim::Trajectory;

/// Short runs keep the debug test suite fast; 25 samples cover the opening transient.
const STEPS: usize = 25;
/// Seeds of the loops run side by side.
const SEEDS: [u64; 4] = [3, 4, 5, 6];
/// How long the first two loops wait for each other before giving up (a failure, not a hang).
const MEET_TIMEOUT: Duration = Duration::from_secs(30);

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

/// Runs the seeded loops with `par_iter` in a pool of `threads` threads, one job per loop.
/// With more than one thread, the first two loops first wait until both have started, so they
/// provably overlap in time on two threads. Returns the trajectories in seed order and the
/// number of distinct pool threads that ran a loop.
fn in_pool(threads: usize) -> (Vec<Trajectory>, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let arrived = AtomicUsize::new(0);
    let used: Vec<AtomicUsize> = (0..threads).map(|_| AtomicUsize::new(0)).collect();
    let trajectories = pool.install(|| {
        SEEDS
            .par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(i, seed)| {
                if let Some(t) = rayon::current_thread_index() {
                    used[t].fetch_add(1, Ordering::SeqCst);
                }
                if threads > 1 && i < 2 {
                    arrived.fetch_add(1, Ordering::SeqCst);
                    let start = Instant::now();
                    while arrived.load(Ordering::SeqCst) < 2 && start.elapsed() < MEET_TIMEOUT {
                        std::thread::yield_now();
                    }
                    assert!(
                        arrived.load(Ordering::SeqCst) >= 2,
                        "loops 0 and 1 never ran at the same time"
                    );
                }
                run(&order_a(), settings(20, *seed), STEPS)
            })
            .collect::<Vec<_>>()
    });
    let distinct = used.iter().filter(|c| c.load(Ordering::SeqCst) > 0).count();
    (trajectories, distinct)
}

#[test]
fn concurrent_loops_match_sequential_ones_bit_for_bit() {
    let sequential: Vec<Trajectory> = SEEDS
        .iter()
        .map(|seed| run(&order_a(), settings(20, *seed), STEPS))
        .collect();
    // The seeds must matter, or equal trajectories would prove nothing.
    assert!(!sequential[0].same_signals(&sequential[1]));
    for threads in [1, 2] {
        let (parallel, distinct) = in_pool(threads);
        assert_eq!(
            distinct, threads,
            "{threads}-thread pool used {distinct} threads"
        );
        assert_eq!(parallel.len(), sequential.len());
        for (seed, (a, b)) in SEEDS.iter().zip(parallel.iter().zip(&sequential)) {
            assert!(
                a.same_signals(b),
                "seed {seed}: the loop run in a {threads}-thread pool differs from the sequential run"
            );
        }
    }
}
