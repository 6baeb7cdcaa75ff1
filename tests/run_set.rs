//! `pursuit run --set KEY=VALUE` (issue 9, item 2) reaches both processes: the
//! scene's length reaches `sim-plant` (the scene ends when it says) and the
//! planner switch reaches `pursuitd` (with `planner.prediction=false` its planner
//! thread never plans, and the arm goes straight at the object, C1). A bad key is
//! refused before anything starts, naming the key.

mod common;

use std::time::Instant;

#[test]
fn set_on_run_reaches_the_daemon_and_the_plant() {
    let prefix = common::prefix("runset");
    let dir = common::temp_dir("runset");
    let out = dir.join("run");
    let t0 = Instant::now();
    let (status, stdout, stderr) = common::pursuit(&[
        "run",
        "--json",
        "--no-record",
        "--prefix",
        &prefix,
        "--out",
        out.to_str().expect("utf-8"),
        "--set",
        "duration_s=4",
        "--set",
        "planner.prediction=false",
    ]);
    let took = t0.elapsed().as_secs_f64();
    assert!(status.success(), "pursuit run failed: {stderr}");
    let v: serde_json::Value =
        serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("run --json: {e}: {stdout}"));
    // sim-plant: its scene ran 4 s, not the default scenario's length.
    assert_eq!(v["duration_s"], 4.0, "{v}");
    let scene_t = v["scene"]["scene_time_s"].as_f64().expect("scene_time_s");
    assert!((3.5..=4.5).contains(&scene_t), "scene time {scene_t}: {v}");
    assert!(took < 30.0, "a 4 s run took {took:.1} s");
    // pursuitd: no plan was made, the path is the direct one.
    assert_eq!(v["daemon_summary"]["planner_runs"], 0, "{v}");
    assert_eq!(v["path"], "C1", "{v}");
    assert!(common::shm_files(&prefix).is_empty(), "shared memory left");
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_key_on_run_is_refused_naming_it_before_anything_starts() {
    let prefix = common::prefix("runsetbad");
    let (status, _, stderr) = common::pursuit(&[
        "run",
        "--prefix",
        &prefix,
        "--set",
        "planner.predicton=false",
    ]);
    assert!(!status.success(), "a misspelt key ran");
    assert!(
        stderr.contains("planner.predicton"),
        "names the key: {stderr}"
    );
    assert!(
        common::shm_files(&prefix).is_empty(),
        "nothing started: {:?}",
        common::shm_files(&prefix)
    );
    let (status, _, stderr) =
        common::pursuit(&["run", "--prefix", &prefix, "--set", "duration_s=-1"]);
    assert!(!status.success(), "a negative duration ran");
    assert!(stderr.contains("duration_s"), "names the key: {stderr}");
}
