//! A recorded scene drives a fresh daemon (issue 13): the observations of a
//! `pursuit run`'s `run.mcap`, replayed with `pursuit replay --only observation` into
//! a new `pursuitd` with `sim-plant --no-scene` under another prefix, give the same
//! path and a grasp within 0.5 s of the recorded one.
//!
//! Both grasp times are the daemon's own, measured the same way from a recording:
//! the stamp of its first status in phase `grasped` minus the stamp of the first
//! observation it was given (the replayed run is recorded too).

mod common;
mod observe;

use std::time::Duration;

use common::Proc;

#[test]
fn replaying_a_runs_observations_gives_the_same_path_and_grasp() {
    let dir = common::temp_dir("replay");
    // 1. The recorded run.
    let p1 = common::prefix("rp1");
    let run = dir.join("run");
    let run_s = run.display().to_string();
    let (status, stdout, stderr) =
        common::pursuit(&["run", "--prefix", &p1, "--out", &run_s, "--json"]);
    assert!(status.success(), "pursuit run failed: {stderr}\n{stdout}");
    let summary: serde_json::Value = serde_json::from_str(&stdout).expect("summary");
    assert_eq!(summary["grasped"], true, "{summary:#}");
    common::remove_shm(&p1);
    let recorded = observe::timeline(&run.join("run.mcap")).expect("run.mcap");
    let t_rec = recorded
        .grasp_after_first_observation_s()
        .unwrap_or_else(|| panic!("no grasp in the recording: {recorded:?}"));

    // 2. A fresh daemon and an arm, recorded, driven by the replayed observations.
    let p2 = common::prefix("rp2");
    let replay_file = dir.join("replay.mcap");
    let replay_s = replay_file.display().to_string();
    let mut recorder = Proc::start(
        "pursuit",
        &["record", "--prefix", &p2, "--out", &replay_s],
        &dir.join("record.log"),
    );
    observe::wait_line(
        &dir.join("record.log"),
        "pursuit record: recording",
        Duration::from_secs(15),
    );
    let stats = dir.join("stats");
    let stats_s = stats.display().to_string();
    let mut daemon = Proc::start(
        "pursuitd",
        &["--prefix", &p2, "--stats-dir", &stats_s, "--duration", "40"],
        &dir.join("pursuitd.log"),
    );
    let mut plant = Proc::start(
        "sim-plant",
        &["--prefix", &p2, "--no-scene", "--duration", "40"],
        &dir.join("sim-plant.log"),
    );
    let connected = common::poll(Duration::from_secs(15), || {
        common::status(&p2).filter(|s| s["plant_connected"] == true)
    });
    assert!(
        connected.is_some(),
        "the plant did not connect to the fresh daemon"
    );
    let file = run.join("run.mcap").display().to_string();
    let (status, out, err) = common::pursuit(&[
        "replay",
        &file,
        "--prefix",
        &p2,
        "--only",
        "observation",
        "--json",
    ]);
    assert!(status.success(), "pursuit replay failed: {err}\n{out}");
    let played: serde_json::Value = serde_json::from_str(&out).expect("replay json");
    assert_eq!(
        played["sent"]["observation"].as_u64(),
        recorded.messages.get("/observation").copied(),
        "{played}"
    );
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        daemon.stop(Duration::from_secs(5)).success(),
        "pursuitd exit"
    );
    assert!(
        plant.stop(Duration::from_secs(5)).success(),
        "sim-plant exit"
    );
    assert!(
        recorder.stop(Duration::from_secs(5)).success(),
        "pursuit record exit"
    );
    common::remove_shm(&p2);

    let replayed = observe::timeline(&replay_file).expect("replay.mcap");
    let t_rep = replayed
        .grasp_after_first_observation_s()
        .unwrap_or_else(|| {
            let log = std::fs::read_to_string(dir.join("pursuitd.log")).unwrap_or_default();
            panic!("no grasp in the replayed run: {replayed:?}\n{log}")
        });
    assert_eq!(replayed.grasp_path, recorded.grasp_path, "path");
    assert_eq!(recorded.grasp_path, Some(2), "fig12 goes via C2");
    assert!(
        (t_rep - t_rec).abs() <= 0.5,
        "grasp {t_rep:.3} s after the first observation replayed, {t_rec:.3} s recorded"
    );
    eprintln!("recorded grasp {t_rec:.3} s, replayed {t_rep:.3} s, path C2");
    let _ = std::fs::remove_dir_all(&dir);
}
