//! The plant library's example (`plant/examples/first_order_plant.rs`, a first-order
//! arm in one struct and one `main`) against the contract: `pursuit check-plant`
//! passes against it clause by clause, and pursuitd grasps in fig12 with it while
//! `sim-plant --no-arm` provides the scene.
//!
//! `cargo test --release --workspace` builds the example into
//! `target/release/examples/` beside the binaries.

mod common;

use std::time::Duration;

use common::Proc;

const EXAMPLE: &str = "examples/first_order_plant";

fn start_example(prefix: &str, log: &std::path::Path) -> Proc {
    let path = common::bin(EXAMPLE);
    assert!(
        path.exists(),
        "{} not found: run `cargo test --release --workspace` (it builds the examples)",
        path.display()
    );
    Proc::start(EXAMPLE, &["--prefix", prefix], log)
}

#[test]
fn check_plant_passes_against_the_example_plant() {
    let prefix = common::prefix("exok");
    let dir = common::temp_dir("exok");
    let log = dir.join("plant.log");
    let mut plant = start_example(&prefix, &log);
    std::thread::sleep(Duration::from_millis(500));
    let (status, stdout, stderr) = common::pursuit(&["check-plant", "--json", "--prefix", &prefix]);
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        status.success(),
        "check-plant failed against the example plant: {stdout} {stderr}\nplant log:\n{text}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("json");
    assert_eq!(v["passed"], true, "{v:#}");
    assert_eq!(v["clauses"].as_array().map(Vec::len), Some(12), "{v:#}");
    assert!(plant.stop(Duration::from_secs(5)).success(), "example exit");
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(text.contains("stopped after"), "clean stop: {text}");
    assert!(
        common::shm_files(&prefix).is_empty(),
        "the last one out removed the prefix's shared memory: {:?}",
        common::shm_files(&prefix)
    );
    common::remove_shm(&prefix);
}

#[test]
fn daemon_grasps_in_fig12_with_the_example_plant() {
    let prefix = common::prefix("exgrasp");
    let dir = common::temp_dir("exgrasp");
    let mut plant = start_example(&prefix, &dir.join("plant.log"));
    let (v, t) = common::fig12_grasp_with(&prefix, &dir, &mut plant);
    // sim-plant ran without its arm: the joint states came from the example.
    let log = std::fs::read_to_string(dir.join("plant.log")).unwrap_or_default();
    assert!(
        log.contains("first-order-plant stopped after"),
        "example log: {log}"
    );
    eprintln!(
        "fig12 with the example plant: grasped at {t} s via {}",
        v["path"]
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
