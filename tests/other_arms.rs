//! Other arms than fig12's: the 8-joint arm (scenario `arm8`) and fig12's arm with a
//! 20 ms first-order actuator lag and a 2 ms transport delay (scenario `lagged`,
//! plant config `config/plant-lagged.toml`). pursuitd and sim-plant are started
//! under their own prefix with the scenario (and the plant config), `pursuit run
//! --attach` follows the run, and the scene's ground truth must show a grasp within
//! the scenario's duration with no collision.

mod common;

use std::time::Duration;

use common::Proc;

fn grasps(tag: &str, scenario: &str, plant_config: Option<&str>) -> serde_json::Value {
    let prefix = common::prefix(tag);
    let dir = common::temp_dir(tag);
    let mut plant_args = vec!["--prefix", &prefix, "--scenario", scenario];
    if let Some(c) = plant_config {
        plant_args.extend(["--config", c]);
    }
    let mut daemon = Proc::start(
        "pursuitd",
        &["--prefix", &prefix, "--scenario", scenario],
        &dir.join("daemon.log"),
    );
    let mut plant = Proc::start("sim-plant", &plant_args, &dir.join("plant.log"));
    let (status, stdout, stderr) = common::run_attached(&prefix, scenario, &dir.join("run"));
    assert!(
        daemon.stop(Duration::from_secs(5)).success(),
        "pursuitd stop"
    );
    assert!(
        plant.stop(Duration::from_secs(5)).success(),
        "sim-plant stop"
    );
    assert!(status.success(), "pursuit run --attach failed: {stderr}");
    let (v, t) = common::run_grasped(&stdout, scenario);
    assert!(
        v["min_clearance_mm"].as_f64().expect("clearance") > 0.0,
        "{v}"
    );
    eprintln!(
        "{scenario}: grasped at {t} s via {}, min clearance {} mm",
        v["path"], v["min_clearance_mm"]
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
    v
}

#[test]
fn eight_joint_arm_grasps() {
    let s = pursuit_client::scenarios::load("arm8", &[]).expect("arm8");
    assert_eq!(s.arm.lengths_mm.len(), 8, "arm8 has 8 joints");
    grasps("arm8", "arm8", None);
}

#[test]
fn lagged_arm_grasps() {
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/config/plant-lagged.toml");
    let text = std::fs::read_to_string(cfg).expect("plant-lagged.toml");
    assert!(text.contains("lag_time_constant_ms = 20.0"), "20 ms lag");
    assert!(text.contains("transport_delay_ms = 2.0"), "2 ms delay");
    grasps("lagged", "lagged", Some(cfg));
}
