//! `pursuit check-plant` against real plants: it passes against `sim-plant --no-scene`,
//! and fails, naming the clause, against a plant whose watchdog is far beyond the
//! documented 10 ms (sim-plant with `arm.watchdog_ms = 1000`: it keeps moving on an
//! old command), and it refuses to run next to a live daemon.

mod common;

use std::time::Duration;

use common::Proc;

fn check(prefix: &str) -> (bool, serde_json::Value, String) {
    let (status, stdout, stderr) = common::pursuit(&["check-plant", "--json", "--prefix", prefix]);
    let v: serde_json::Value = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("check-plant --json: {e}: {stdout} / {stderr}"));
    (status.success(), v, stderr)
}

fn clause<'a>(v: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    v["clauses"]
        .as_array()
        .expect("clauses")
        .iter()
        .find(|c| c["clause"] == name)
        .unwrap_or_else(|| panic!("clause {name} missing: {v}"))
}

#[test]
fn passes_against_sim_plant() {
    let prefix = common::prefix("cpok");
    let dir = common::temp_dir("cpok");
    let mut plant = Proc::start(
        "sim-plant",
        &["--no-scene", "--prefix", &prefix],
        &dir.join("plant.log"),
    );
    std::thread::sleep(Duration::from_millis(500));
    let (ok, v, stderr) = check(&prefix);
    assert!(ok, "check-plant failed against sim-plant: {v:#} {stderr}");
    assert_eq!(v["passed"], true);
    let names: Vec<_> = v["clauses"]
        .as_array()
        .expect("clauses")
        .iter()
        .map(|c| c["clause"].as_str().expect("name").to_string())
        .collect();
    let d = clause(&v, "description");
    let detail = d["detail"].as_str().expect("detail");
    assert!(
        detail.contains("sim-plant fig12")
            && detail.contains("6 joints")
            && detail.contains("reach 900.0 mm"),
        "the description is reported: {detail}"
    );
    for want in [
        "joint_state_rate",
        "stamps_and_sequences",
        "joint_count_and_limits",
        "description",
        "follows_command",
        "holds_on_silence",
        "refuses_nan",
        "clamps_limits",
        "refuses_wrong_version",
        "refuses_future_stamp",
        "refuses_second_commander",
        "holds_before_first_command",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "{want} not checked: {names:?}"
        );
    }
    let hz = clause(&v, "joint_state_rate")["measured"]
        .as_f64()
        .expect("rate");
    assert!((900.0..=1100.0).contains(&hz), "rate {hz}");
    let hold = clause(&v, "holds_on_silence")["measured"]
        .as_f64()
        .expect("hold");
    assert!(hold <= 20.0, "hold after {hold} ms");
    assert!(plant.stop(Duration::from_secs(5)).success());
    common::remove_shm(&prefix);
}

#[test]
fn fails_naming_the_clause_against_a_plant_that_does_not_hold() {
    let prefix = common::prefix("cpbad");
    let dir = common::temp_dir("cpbad");
    let cfg = dir.join("plant-no-hold.toml");
    std::fs::write(&cfg, "[arm]\nwatchdog_ms = 1000.0\n").expect("write config");
    let mut plant = Proc::start(
        "sim-plant",
        &[
            "--no-scene",
            "--prefix",
            &prefix,
            "--config",
            cfg.to_str().expect("utf-8"),
        ],
        &dir.join("plant.log"),
    );
    std::thread::sleep(Duration::from_millis(500));
    let (ok, v, stderr) = check(&prefix);
    assert!(!ok, "check-plant passed a plant that keeps moving: {v:#}");
    assert_eq!(
        v["failed"],
        serde_json::json!(["holds_on_silence"]),
        "{v:#}"
    );
    assert!(
        stderr.contains("holds_on_silence"),
        "the error names the clause: {stderr}"
    );
    assert!(plant.stop(Duration::from_secs(5)).success());
    common::remove_shm(&prefix);
}

#[test]
fn refuses_to_run_next_to_a_live_daemon() {
    let prefix = common::prefix("cpdaemon");
    let dir = common::temp_dir("cpdaemon");
    let mut plant = Proc::start("sim-plant", &["--prefix", &prefix], &dir.join("plant.log"));
    let mut daemon = Proc::start("pursuitd", &["--prefix", &prefix], &dir.join("daemon.log"));
    assert!(
        common::poll(Duration::from_secs(10), || common::status(&prefix)).is_some(),
        "daemon status"
    );
    let (status, _, stderr) = common::pursuit(&["check-plant", "--prefix", &prefix]);
    assert!(!status.success());
    assert!(stderr.contains("daemon"), "{stderr}");
    assert!(daemon.stop(Duration::from_secs(5)).success());
    assert!(plant.stop(Duration::from_secs(5)).success());
    common::remove_shm(&prefix);
}
