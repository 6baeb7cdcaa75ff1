//! `pursuit run --plant 'CMD ARGS'`: the plant library's example
//! (`plant/examples/first_order_plant.rs`, here as the 8-joint arm of `arm8`) runs in
//! place of sim-plant's arm half, sim-plant keeps the scene (`--no-arm`), the daemon
//! takes the arm from the example's description, and the run grasps with the same
//! summary and run directory as a sim-plant run, plus the plant's log.

mod common;

#[test]
fn run_with_a_plant_command_grasps_and_writes_the_run_directory() {
    let prefix = common::prefix("runplant");
    let dir = common::temp_dir("runplant");
    let example = common::bin("examples/first_order_plant");
    assert!(
        example.exists(),
        "{} not found: run `cargo test --release --workspace` (it builds the examples)",
        example.display()
    );
    // `{prefix}` is replaced by the run's prefix.
    let cmd = format!(
        "{} --scenario arm8 --tau-ms 20 --prefix {{prefix}}",
        example.display()
    );
    let out = dir.join("run");
    let (status, stdout, stderr) = common::pursuit(&[
        "run",
        "--json",
        "--scenario",
        "arm8",
        "--prefix",
        &prefix,
        "--plant",
        &cmd,
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    let plant_log = common::log_text(&out.join("plant.log"));
    assert!(
        status.success(),
        "pursuit run --plant failed: {stderr}\nplant log:\n{plant_log}"
    );
    let (v, t) = common::run_grasped(&stdout, "arm8");
    for f in [
        "summary.json",
        "trajectory.csv",
        "pursuitd.log",
        "sim-plant.log",
        "plant.log",
    ] {
        assert!(out.join(f).exists(), "{f} in the run directory");
    }
    assert!(
        plant_log.contains("first-order-plant") && plant_log.contains("stopped after"),
        "the example plant ran and stopped cleanly: {plant_log}"
    );
    let daemon_log = common::log_text(&out.join("pursuitd.log"));
    assert!(
        daemon_log.contains("plant \"first-order plant\"") && daemon_log.contains("8 joints"),
        "the daemon took the example's description: {daemon_log}"
    );
    assert!(
        stderr.contains("the plant `"),
        "progress names the plant command: {stderr}"
    );
    eprintln!(
        "run --plant first_order_plant: grasped at {t} s via {}",
        v["path"]
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_empty_plant_command_is_refused_before_anything_starts() {
    let prefix = common::prefix("runplantempty");
    let (status, _, stderr) = common::pursuit(&["run", "--prefix", &prefix, "--plant", "  "]);
    assert!(!status.success());
    assert!(stderr.contains("--plant: the command is empty"), "{stderr}");
    assert!(common::shm_files(&prefix).is_empty(), "nothing started");
}
