//! The Python plant (`plants/python/plant.py`, iceoryx2 0.10.0 from PyPI) against the
//! contract: `pursuit check-plant` passes against it, and pursuitd grasps in fig12
//! with it while `sim-plant --no-arm` provides the scene.
//!
//! Needs the virtual environment `.venv-plant` (`.ci/run` makes it:
//! `python3 -m venv .venv-plant && .venv-plant/bin/pip install -r
//! plants/python/requirements.txt`). Without it the tests are skipped with a message,
//! unless `CI=true`, where they fail.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::Proc;

fn python() -> Option<PathBuf> {
    let py = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".venv-plant/bin/python");
    if py.exists() {
        return Some(py);
    }
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    assert!(
        !ci,
        "CI=true but {} is missing: .ci/run must create the venv (python3 -m venv .venv-plant && .venv-plant/bin/pip install -r plants/python/requirements.txt)",
        py.display()
    );
    eprintln!(
        "SKIPPED: {} not found; create it with `python3 -m venv .venv-plant && .venv-plant/bin/pip install -r plants/python/requirements.txt`",
        py.display()
    );
    None
}

fn start_python_plant(py: &Path, prefix: &str, extra: &[&str], log: &Path) -> Proc {
    let mut args = vec!["plants/python/plant.py", "--prefix", prefix];
    args.extend(extra);
    Proc::start_program("plant.py", py, &args, log)
}

/// Gives the interpreter time to start (check-plant itself waits up to 3 s more for
/// the first joint state).
fn wait_for_plant() {
    std::thread::sleep(Duration::from_millis(1000));
}

#[test]
fn check_plant_passes_against_the_python_plant() {
    let Some(py) = python() else { return };
    let prefix = common::prefix("pycheck");
    let dir = common::temp_dir("pycheck");
    let mut plant = start_python_plant(&py, &prefix, &[], &dir.join("plant.log"));
    wait_for_plant();
    let (status, stdout, stderr) = common::pursuit(&["check-plant", "--json", "--prefix", &prefix]);
    let log = std::fs::read_to_string(dir.join("plant.log")).unwrap_or_default();
    assert!(
        status.success(),
        "check-plant failed against plant.py: {stdout} {stderr}\nplant log:\n{log}"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("json");
    assert_eq!(v["passed"], true, "{v:#}");
    assert_eq!(v["clauses"].as_array().map(Vec::len), Some(12), "{v:#}");
    assert!(
        plant.stop(Duration::from_secs(5)).success(),
        "plant.py exit"
    );
    let log = std::fs::read_to_string(dir.join("plant.log")).unwrap_or_default();
    assert!(log.contains("stopped after"), "clean stop: {log}");
    common::remove_shm(&prefix);
}

#[test]
fn daemon_grasps_in_fig12_with_the_python_plant() {
    let Some(py) = python() else { return };
    let prefix = common::prefix("pygrasp");
    let dir = common::temp_dir("pygrasp");
    let mut plant = start_python_plant(&py, &prefix, &[], &dir.join("plant.log"));
    let (v, t) = common::fig12_grasp_with(&prefix, &dir, &mut plant);
    // sim-plant ran without its arm: the joint states came from plant.py.
    let log = std::fs::read_to_string(dir.join("plant.log")).unwrap_or_default();
    assert!(log.contains("stopped after"), "plant.py log: {log}");
    eprintln!("fig12 with plant.py: grasped at {t} s via {}", v["path"]);
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}

/// docs/interface.md section 5: a plant speaking protocol version 0 is refused by the
/// daemon, which names both versions in its status and never commands it.
#[test]
fn daemon_refuses_a_plant_of_another_protocol_version() {
    let Some(py) = python() else { return };
    let prefix = common::prefix("pyver");
    let dir = common::temp_dir("pyver");
    let log = dir.join("plant.log");
    let mut plant = start_python_plant(&py, &prefix, &["--protocol-version", "0"], &log);
    let mut daemon = Proc::start("pursuitd", &["--prefix", &prefix], &dir.join("daemon.log"));
    let v = common::poll(Duration::from_secs(15), || {
        common::status(&prefix).filter(|v| {
            v["counters"]["rejected"]["protocol_version"]
                .as_u64()
                .is_some_and(|n| n > 100)
        })
    })
    .expect("the daemon counts protocol_version rejections");
    assert_eq!(v["plant_connected"], false, "{v}");
    assert_eq!(v["phase"], "waiting", "{v}");
    let e = v["last_error"].as_str().expect("last_error");
    assert!(
        e.contains("protocol version 0")
            && e.contains(&format!("expected {}", pursuit_interface::PROTOCOL_VERSION)),
        "names both versions: {e}"
    );
    assert!(daemon.stop(Duration::from_secs(5)).success(), "pursuitd");
    assert!(plant.stop(Duration::from_secs(5)).success(), "plant.py");
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        text.contains("0 commands refused"),
        "the daemon never commanded the mismatched plant: {text}"
    );
    common::remove_shm(&prefix);
}
