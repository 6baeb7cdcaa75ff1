//! The plant describes itself (`docs/interface.md` 3.7) and the daemon builds its
//! arm model from the plant it finds: `pursuitd` with no scenario argument controls
//! an 8-joint `sim-plant --scenario arm8` to a grasp, and refuses a 4-joint plant that
//! cannot reach the scenario's object, naming the reach. Before protocol version 2 the
//! default daemon refused the 8-joint plant's states (`joint_count_mismatch`, about
//! 1000 a second) and stayed `waiting`.

mod common;

use std::time::Duration;

use common::Proc;

#[test]
fn a_default_daemon_grasps_with_an_eight_joint_plant() {
    let prefix = common::prefix("desc8");
    let dir = common::temp_dir("desc8");
    // No --scenario: the daemon's default (fig12's algorithm), the arm from the plant.
    let mut daemon = common::daemon(&prefix, &dir, "daemon.log", &[]);
    let mut plant = Proc::start(
        "sim-plant",
        &["--prefix", &prefix, "--scenario", "arm8"],
        &dir.join("plant.log"),
    );
    let (status, stdout, stderr) = common::run_attached(&prefix, "arm8", &dir.join("run"));
    assert!(daemon.stop(Duration::from_secs(5)).success(), "pursuitd");
    assert!(plant.stop(Duration::from_secs(5)).success(), "sim-plant");
    let log = common::log_text(&dir.join("daemon.log"));
    assert!(status.success(), "pursuit run --attach: {stderr}\n{log}");
    let (v, t) = common::run_grasped(&stdout, "arm8");
    assert!(
        log.contains("plant \"sim-plant arm8\"") && log.contains("8 joints"),
        "the daemon names the plant it found: {log}"
    );
    assert!(
        !log.contains("joint_count_mismatch") && !log.contains("joint count"),
        "no joint-count refusal: {log}"
    );
    eprintln!(
        "default pursuitd + 8-joint sim-plant: grasped at {t} s via {}",
        v["path"]
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_plant_that_cannot_reach_the_object_is_refused_naming_the_reach() {
    let prefix = common::prefix("desc4");
    let dir = common::temp_dir("desc4");
    // fig12 with a 4 x 80 mm arm: 320 mm of reach, the object never comes that close.
    let fig12 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/scenarios/fig12.toml"
    ))
    .expect("fig12.toml");
    let short = fig12
        .replace(
            "lengths_mm = [150.0, 150.0, 150.0, 150.0, 150.0, 150.0]",
            "lengths_mm = [80.0, 80.0, 80.0, 80.0]",
        )
        .replace(
            "initial_rad = [0.8, -0.3, 0.6, 0.5, 0.5, 0.8]",
            "initial_rad = [0.8, -0.3, 0.6, 0.5]",
        )
        .replace("name = \"fig12\"", "name = \"short4\"");
    assert_ne!(short, fig12, "the arm was replaced");
    let file = dir.join("short4.toml");
    std::fs::write(&file, short).expect("write scenario");
    let mut plant = common::arm(
        &prefix,
        &dir,
        "plant.log",
        &["--scenario", file.to_str().expect("utf-8")],
    );
    let mut daemon = common::daemon(&prefix, &dir, "daemon.log", &[]);
    let exit = daemon.wait_for(Duration::from_secs(15));
    let log = common::log_text(&dir.join("daemon.log"));
    let exit = exit.unwrap_or_else(|| panic!("pursuitd did not refuse the plant:\n{log}"));
    assert!(!exit.success(), "refused with a failure exit: {log}");
    for want in [
        "plant \"sim-plant short4\" cannot do scenario fig12",
        "reaches 320.0 mm (4 links)",
        "no closer than",
    ] {
        assert!(log.contains(want), "{want:?} in the refusal:\n{log}");
    }
    assert!(plant.stop(Duration::from_secs(5)).success(), "sim-plant");
    let plant_log = common::log_text(&dir.join("plant.log"));
    assert!(
        plant_log.contains("commands 0 accepted"),
        "the refused plant was never commanded: {plant_log}"
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
