//! A camera that goes silent during tracking: the scene process (`sim-plant
//! --no-arm`) is frozen with SIGSTOP for 1 s and thawed with SIGCONT. The daemon
//! holds once the newest object observation is older than its 200 ms staleness
//! budget (phase `holding`, commands flagged HOLD) and resumes tracking when
//! observations return.
//!
//! Timing from stamps: the hold is the stamp of the first status saying `holding`,
//! measured from the stamp of the last observation before the freeze; asserted
//! within 200 ms + MARGIN_MS (one tick, the 5 ms status poll and scheduling). The
//! resume is the first status saying `tracking` after the first new observation.

mod common;

use common::{Recorder, ms};
use nix::sys::signal::Signal;
use pursuit_interface::daemon_to_plant::COMMAND_HOLD;
use pursuit_interface::{DaemonStatus, GroundTruth, JointCommand, Observation, Phase};
use std::time::Duration;

const BUDGET_MS: f64 = 200.0;
const MARGIN_MS: f64 = 25.0;

#[test]
fn silent_camera_holds_within_the_budget_and_tracking_resumes() {
    let prefix = common::prefix("silent");
    let dir = common::temp_dir("silent");
    let status = Recorder::<DaemonStatus>::start(&prefix, Duration::from_millis(1));
    let obs = Recorder::<Observation>::start(&prefix, Duration::from_millis(1));
    let cmds = Recorder::<JointCommand>::start(&prefix, Duration::from_micros(300));
    let truth = Recorder::<GroundTruth>::start(&prefix, Duration::from_millis(2));
    let mut d = common::daemon(&prefix, &dir, "d.log", &[]);
    let mut a = common::arm(&prefix, &dir, "a.log", &[]);
    let mut s = common::scene(&prefix, &dir, "s.log", &[]);
    common::wait_tracking(&status, &dir.join("d.log"));
    std::thread::sleep(Duration::from_millis(500));

    s.signal(Signal::SIGSTOP);
    let stop_ns = common::monotonic_ns();
    std::thread::sleep(Duration::from_millis(1000));
    let cont_ns = common::monotonic_ns();
    s.signal(Signal::SIGCONT);

    let back = obs
        .wait_for(Duration::from_secs(2), cont_ns, |_| true)
        .expect("observations return")
        .1;
    let resumed = status
        .wait_for(Duration::from_secs(2), cont_ns, |m| {
            common::phase_of(m) == Some(Phase::Tracking)
        })
        .expect("tracking resumes")
        .1;
    let grasp = truth.wait_for(Duration::from_secs(15), cont_ns, common::grasped);
    let obs = obs.finish();
    let statuses = status.finish();
    let cmds = cmds.finish();
    drop(truth);

    let last_obs = obs
        .iter()
        .rev()
        .find(|(_, m)| m.header.stamp_ns < back.header.stamp_ns)
        .expect("observations before the freeze")
        .1
        .header
        .stamp_ns;
    assert!(last_obs <= stop_ns, "an observation after SIGSTOP");
    let hold = statuses
        .iter()
        .find(|(_, m)| m.header.stamp_ns > last_obs && common::phase_of(m) == Some(Phase::Holding))
        .expect("status says holding")
        .1;
    let hold_ms = ms(hold.header.stamp_ns - last_obs);
    let resume_ms = ms(resumed.header.stamp_ns.saturating_sub(back.header.stamp_ns));
    eprintln!(
        "camera silent: holding {hold_ms:.1} ms after the last observation (budget {BUDGET_MS} ms); tracking again {resume_ms:.1} ms after the first new one"
    );
    assert!(hold.scene_losses >= 1);
    assert!(
        (BUDGET_MS - 1.0..=BUDGET_MS + MARGIN_MS).contains(&hold_ms),
        "held {hold_ms:.1} ms after the last observation"
    );
    assert!(
        resume_ms <= 100.0,
        "resumed {resume_ms:.1} ms after observations returned"
    );
    // While stale: every command holds; after the return, commands move again.
    let stale: Vec<_> = cmds
        .iter()
        .filter(|(_, c)| {
            c.header.stamp_ns > hold.header.stamp_ns && c.header.stamp_ns < back.header.stamp_ns
        })
        .collect();
    assert!(stale.len() > 500, "{} commands while stale", stale.len());
    assert!(
        stale.iter().all(|(_, c)| c.flags & COMMAND_HOLD != 0),
        "a command without HOLD while the camera was silent"
    );
    assert!(
        cmds.iter().any(|(_, c)| {
            c.header.stamp_ns > resumed.header.stamp_ns && c.flags & COMMAND_HOLD == 0
        }),
        "no moving command after the return"
    );
    match grasp {
        Some(g) => eprintln!(
            "grasped at scene time {:.2} s",
            ms(g.1.evaluation.grasp_stamp_ns - g.1.evaluation.scenario_start_ns) / 1e3
        ),
        None => eprintln!("not grasped within 15 s of the return"),
    }
    assert!(d.stop(Duration::from_secs(5)).success(), "daemon exit");
    assert!(a.stop(Duration::from_secs(5)).success());
    assert!(s.stop(Duration::from_secs(5)).success());
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
