//! The C example `examples/c/replay.c`, compiled with the system `cc` against the static
//! library and `include/strata.h`, steps the robot NMPC through a recorded run and gets its
//! inputs and statuses bit for bit.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The static library cargo built for this test: in `target/<profile>/deps/`, beside the
/// test, or in `target/<profile>/` after a `cargo build`.
fn static_library() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let deps = exe.parent().expect("target/<profile>/deps");
    let candidates = [
        deps.to_path_buf(),
        deps.parent().unwrap_or(deps).to_path_buf(),
    ];
    candidates
        .iter()
        .map(|dir| dir.join("libstrata_c.a"))
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("libstrata_c.a is not in {candidates:?}"))
}

#[test]
fn the_c_example_replays_a_recorded_nmpc_run_bit_for_bit() {
    replay("sqp", "");
}

/// The real-time iteration, prepared through `strata_controller_prepare` after every step as
/// the simulator prepares it.
#[test]
fn the_c_example_replays_a_recorded_real_time_iteration_bit_for_bit() {
    replay("rti", "\n[controller.nmpc]\nnlp_solver = \"rti\"\n");
}

fn replay(name: &str, settings: &str) {
    let dir = std::env::temp_dir().join(format!("strata-c-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The recorded run: the robot NMPC shortened to 2 s.
    let path = repo().join("scenarios/robot/nmpc_setpoint.toml");
    let text = std::fs::read_to_string(&path).unwrap() + settings;
    let text = strata::sweep::with_keys(&text, &[("duration".into(), "2.0".into())]).unwrap();
    let scenario_path = dir.join("nmpc.toml");
    std::fs::write(&scenario_path, &text).unwrap();
    let mut built = strata::scenario::Scenario::from_toml_str(&text, "nmpc.toml")
        .unwrap()
        .build()
        .unwrap();
    let outcome = built.run(&mut |_, _| {});
    assert!(outcome.error.is_none());
    let csv = dir.join("trajectory.csv");
    std::fs::write(&csv, strata::io::trajectory_csv(&outcome.trajectory)).unwrap();

    let library = static_library();
    let exe = dir.join("replay");
    let compiled = Command::new("cc")
        .arg("-o")
        .arg(&exe)
        .arg(repo().join("examples/c/replay.c"))
        .arg("-I")
        .arg(repo().join("crates/strata-c/include"))
        .arg(&library)
        .args(["-lpthread", "-ldl", "-lm"])
        .output()
        .expect("cc runs");
    assert!(
        compiled.status.success(),
        "{}",
        String::from_utf8_lossy(&compiled.stderr)
    );
    let replayed = Command::new(&exe)
        .arg(&scenario_path)
        .arg(&csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&replayed.stdout);
    assert!(
        replayed.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&replayed.stderr)
    );
    assert_eq!(stdout.trim(), "20 samples, 0 differ");
    let _ = std::fs::remove_dir_all(dir);
}
