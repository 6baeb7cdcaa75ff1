//! `kill -9` of the plant (the arm process) during tracking: the daemon stays up,
//! says the plant is lost (phase `holding`, PLANT_CONNECTED cleared) within 20 ms,
//! publishes no command while it is lost; a restarted plant is picked up, the first
//! command equals the new plant's reported position, and the object is grasped.
//!
//! Arm and scene run as separate `sim-plant` processes (`--no-scene`, `--no-arm`),
//! so killing the arm leaves the camera (and the judge of the grasp) running. The
//! test subscribes to status, joint_command, joint_state and ground_truth itself.
//!
//! Timing is taken from stamps, not from polling the CLI: `kill_ns` is
//! CLOCK_MONOTONIC just before SIGKILL; the daemon's detection is the stamp of the
//! first status saying "lost" (the status thread publishes at once on a change; it
//! polls every 5 ms). Budget: watchdog 5 ms + one tick 1 ms + status poll 5 ms =
//! 11 ms nominal; asserted <= 20 ms + MARGIN_MS for scheduling on a loaded 2-core
//! machine.

mod common;

use common::{Recorder, ms};
use pursuit_interface::{DaemonStatus, GroundTruth, JointCommand, JointState, Phase};
use std::time::Duration;

/// Scheduling allowance on top of the 20 ms of the issue (2 shared cores).
const MARGIN_MS: f64 = 5.0;

#[test]
fn plant_killed_during_tracking_is_detected_commanded_nothing_and_resumed() {
    let prefix = common::prefix("killplant");
    let dir = common::temp_dir("killplant");
    let status = Recorder::<DaemonStatus>::start(&prefix, Duration::from_micros(500));
    let cmds = Recorder::<JointCommand>::start(&prefix, Duration::from_micros(200));
    let states = Recorder::<JointState>::start(&prefix, Duration::from_micros(500));
    let truth = Recorder::<GroundTruth>::start(&prefix, Duration::from_millis(2));

    let mut d = common::daemon(&prefix, &dir, "d.log", &[]);
    let mut a = common::arm(&prefix, &dir, "a1.log", &[]);
    let mut s = common::scene(&prefix, &dir, "s.log", &[]);

    common::wait_tracking(&status, &dir.join("d.log"));
    std::thread::sleep(Duration::from_millis(1200));
    let old_pid = a.pid() as u32;
    let kill_ns = common::kill9(&mut a);

    let lost = status
        .wait_for(Duration::from_secs(2), 0, |m| {
            m.header.stamp_ns >= kill_ns && !common::plant_connected(m)
        })
        .expect("status says the plant is lost")
        .1;
    let detect_ms = ms(lost.header.stamp_ns - kill_ns);
    let last_state = states
        .snapshot()
        .iter()
        .rev()
        .find(|(_, m)| m.header.source_id == old_pid)
        .map(|(_, m)| m.header.stamp_ns)
        .expect("states of the killed arm");
    eprintln!(
        "plant lost: status stamp {detect_ms:.2} ms after SIGKILL, {:.2} ms after the last joint state",
        ms(lost.header.stamp_ns - last_state)
    );
    assert_eq!(common::phase_of(&lost), Some(Phase::Holding), "{lost:?}");
    assert!(lost.plant_losses >= 1);
    assert!(
        detect_ms <= 20.0 + MARGIN_MS,
        "plant loss reported {detect_ms:.2} ms after the kill"
    );

    // Lost for a while: the daemon stays up and commands nothing.
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        d.child.try_wait().expect("try_wait").is_none(),
        "daemon died"
    );
    let restart_ns = common::monotonic_ns();
    let mut a2 = common::arm(&prefix, &dir, "a2.log", &[]);
    let new_pid = a2.pid() as u32;

    let resumed = status
        .wait_for(Duration::from_secs(10), restart_ns, |m| {
            common::plant_connected(m)
        })
        .expect("restarted plant picked up");
    eprintln!(
        "plant picked up {:.1} ms after the restart (process start included)",
        ms(resumed.1.header.stamp_ns - restart_ns)
    );
    let grasp = truth.wait_for(Duration::from_secs(30), restart_ns, common::grasped);
    std::thread::sleep(Duration::from_millis(100));
    let cmds = cmds.finish();
    let states = states.finish();
    let statuses = status.finish();
    drop(truth);

    let during: Vec<_> = cmds
        .iter()
        .filter(|(_, c)| c.header.stamp_ns > lost.header.stamp_ns && c.header.stamp_ns < restart_ns)
        .collect();
    assert!(
        during.is_empty(),
        "{} commands while the plant was lost",
        during.len()
    );
    let before = cmds
        .iter()
        .rev()
        .find(|(_, c)| c.header.stamp_ns <= lost.header.stamp_ns)
        .expect("commands before the loss")
        .1;
    let first = cmds
        .iter()
        .find(|(_, c)| c.header.stamp_ns >= restart_ns)
        .expect("commands after the restart")
        .1;
    assert_eq!(
        first.header.sequence,
        before.header.sequence + 1,
        "a command was published (unseen) while the plant was lost"
    );
    let new_state = states
        .iter()
        .find(|(_, m)| m.header.source_id == new_pid)
        .expect("states of the new arm")
        .1;
    let n = new_state.joint_count as usize;
    for i in 0..n {
        assert_eq!(
            first.position_rad[i], new_state.position_rad[i],
            "first command after the return, joint {i}: a jump"
        );
        assert_eq!(first.velocity_rad_s[i], 0.0, "joint {i}");
    }
    assert!(
        statuses.iter().all(|(_, m)| m.pid == statuses[0].1.pid),
        "the daemon was never restarted"
    );
    let g = grasp.unwrap_or_else(|| {
        panic!(
            "not grasped after the plant came back: {}",
            common::log_text(&dir.join("s.log"))
        )
    });
    assert!(
        g.1.evaluation.grasp_stamp_ns > restart_ns,
        "grasped before the plant was restarted"
    );
    eprintln!(
        "grasped at scene time {:.2} s",
        ms(g.1.evaluation.grasp_stamp_ns - g.1.evaluation.scenario_start_ns) / 1e3
    );

    assert!(d.stop(Duration::from_secs(5)).success(), "daemon exit");
    assert!(a2.stop(Duration::from_secs(5)).success());
    assert!(s.stop(Duration::from_secs(5)).success());
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
