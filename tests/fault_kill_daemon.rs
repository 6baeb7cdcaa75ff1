//! `kill -9` of the daemon during tracking: the plant holds still within 20 ms (its
//! 10 ms command watchdog: zero velocity, flag HOLDING_WATCHDOG, position frozen);
//! a restarted daemon cleans the dead nodes of its predecessor, resumes without a
//! jump (its first command equals the plant's reported position) and grasps.
//!
//! Timing from stamps: `kill_ns` is CLOCK_MONOTONIC just before SIGKILL; the hold
//! time is the stamp of the first joint state with HOLDING_WATCHDOG and zero
//! velocity. Budget: watchdog 10 ms + one arm period 1 ms; asserted <= 20 ms +
//! MARGIN_MS.

mod common;

use common::{Recorder, ms};
use pursuit_interface::plant_to_daemon::JOINT_STATE_HOLDING_WATCHDOG;
use pursuit_interface::{DaemonStatus, GroundTruth, JointCommand, JointState};
use std::time::Duration;

/// fig11-36 (object at 36 mm/s, no obstacles, no prediction): the arm tracks from
/// the first observation, so it is moving when the daemon is killed, and a daemon
/// started mid-run can still catch the object. (In fig12 a daemon restarted during
/// tracking starts its 6 s observation anew, and by then the predicted direct path
/// C1 runs into the obstacle line: no grasp, by the scenario's design.)
///
/// The scene is stretched from fig11-36's 5 s to 20 s for all three processes (the
/// object stays within reach: 683 mm from the base at 20 s): with 5 s, a slow start
/// on a loaded 2-core CI machine used most of the scene before the restart, the
/// scene ended before the new daemon could grasp, and the test failed on "not
/// grasped" (CI, 2026-12-15) although the restart had worked.
const SCENARIO: &[&str] = &["--scenario", "fig11-36", "--set", "duration_s=20"];

/// Scheduling allowance on top of the 20 ms of the issue (2 shared cores).
const MARGIN_MS: f64 = 5.0;

fn still(m: &JointState) -> bool {
    m.flags & JOINT_STATE_HOLDING_WATCHDOG != 0
        && m.velocity_rad_s[..m.joint_count as usize]
            .iter()
            .all(|v| *v == 0.0)
}

#[test]
fn daemon_killed_during_tracking_plant_holds_and_a_new_daemon_resumes_and_grasps() {
    let prefix = common::prefix("killd");
    let dir = common::temp_dir("killd");
    let status = Recorder::<DaemonStatus>::start(&prefix, Duration::from_millis(1));
    let cmds = Recorder::<JointCommand>::start(&prefix, Duration::from_micros(200));
    let states = Recorder::<JointState>::start(&prefix, Duration::from_micros(300));
    let truth = Recorder::<GroundTruth>::start(&prefix, Duration::from_millis(2));

    let mut d = common::daemon(&prefix, &dir, "d1.log", SCENARIO);
    let mut a = common::arm(&prefix, &dir, "a.log", SCENARIO);
    let mut s = common::scene(&prefix, &dir, "s.log", SCENARIO);
    common::wait_tracking(&status, &dir.join("d1.log"));
    std::thread::sleep(Duration::from_millis(250));
    let old_pid = d.pid() as u32;
    let kill_ns = common::kill9(&mut d);
    assert!(
        common::node_states(&prefix).1 >= 1,
        "the killed daemon left dead nodes"
    );

    let hold = states
        .wait_for(Duration::from_secs(2), 0, |m| {
            m.header.stamp_ns >= kill_ns && still(m)
        })
        .expect("plant holds")
        .1;
    let hold_ms = ms(hold.header.stamp_ns - kill_ns);
    let last_cmd = cmds
        .snapshot()
        .iter()
        .rev()
        .find(|(_, c)| c.header.source_id == old_pid)
        .expect("commands of the killed daemon")
        .1;
    eprintln!(
        "plant holding {hold_ms:.2} ms after SIGKILL, {:.2} ms after the last command",
        ms(hold.header.stamp_ns - last_cmd.header.stamp_ns)
    );
    assert!(
        hold_ms <= 20.0 + MARGIN_MS,
        "plant held {hold_ms:.2} ms after the kill"
    );
    // It was moving before: the hold is a change, not the start-up state.
    let moving_before = states
        .snapshot()
        .iter()
        .any(|(_, m)| m.header.stamp_ns < kill_ns && m.velocity_rad_s.iter().any(|v| *v != 0.0));
    assert!(moving_before, "the arm never moved before the kill");

    std::thread::sleep(Duration::from_millis(500));
    let dead_before = common::node_states(&prefix).1;
    assert!(dead_before >= 1, "the killed daemon left dead nodes");
    let restart_ns = common::monotonic_ns();
    let mut d2 = common::daemon(&prefix, &dir, "d2.log", SCENARIO);
    let new_pid = d2.pid() as u32;
    let first = cmds
        .wait_for(Duration::from_secs(10), restart_ns, |c| {
            c.header.source_id == new_pid
        })
        .expect("the new daemon commands")
        .1;
    let grasp = truth.wait_for(Duration::from_secs(30), restart_ns, common::grasped);
    let states = states.finish();
    let _ = cmds.finish();
    drop(status);
    drop(truth);

    // Between the hold and the new daemon's first command the arm did not move.
    let frozen: Vec<_> = states
        .iter()
        .filter(|(_, m)| {
            m.header.stamp_ns >= hold.header.stamp_ns && m.header.stamp_ns < first.header.stamp_ns
        })
        .collect();
    assert!(frozen.len() > 100, "{} states while holding", frozen.len());
    let n = hold.joint_count as usize;
    for (_, m) in &frozen {
        assert!(still(m), "moved while no daemon was there: {m:?}");
        assert_eq!(
            m.position_rad[..n],
            hold.position_rad[..n],
            "drifted while holding"
        );
    }
    for i in 0..n {
        assert_eq!(
            first.position_rad[i], hold.position_rad[i],
            "the new daemon's first command, joint {i}: a jump"
        );
        assert_eq!(first.velocity_rad_s[i], 0.0);
    }
    // The new daemon's start-up removed them (iceoryx2 cleans dead nodes when a node
    // is created, and `pursuit_interface::cleanup::reclaim_dead_nodes` sweeps whatever is left).
    let log = common::log_text(&dir.join("d2.log"));
    let dead_after = common::node_states(&prefix).1;
    eprintln!("dead nodes: {dead_before} before the restart, {dead_after} after");
    assert_eq!(dead_after, 0, "dead nodes left after the restart: {log}");
    let g = grasp.unwrap_or_else(|| panic!("not grasped after the daemon restart: {log}"));
    assert!(
        g.1.evaluation.grasp_stamp_ns > first.header.stamp_ns,
        "grasped before the new daemon took over"
    );
    eprintln!(
        "grasped at scene time {:.2} s",
        ms(g.1.evaluation.grasp_stamp_ns - g.1.evaluation.scenario_start_ns) / 1e3
    );
    assert!(d2.stop(Duration::from_secs(5)).success(), "daemon exit");
    assert!(a.stop(Duration::from_secs(5)).success());
    assert!(s.stop(Duration::from_secs(5)).success());
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
