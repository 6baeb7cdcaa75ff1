//! `pursuitd` as a process under a test prefix, with a fake plant and scene published
//! from this test process through the interface crate.

mod common;

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use pursuit_interface::daemon_to_client::STATUS_PLANT_CONNECTED;
use pursuit_interface::{
    DaemonStatus, JointCommand, Phase, ValidationParams, open_node, subscriber,
};
use pursuit_rt::clock::monotonic_ns;

use common::*;

/// Newest valid status, waiting up to `timeout` for one.
fn next_status(
    sub: &pursuit_interface::LatestSubscriber<ipc::Service, DaemonStatus>,
    timeout: Duration,
) -> Option<DaemonStatus> {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if let Ok(Some(r)) = sub.latest() {
            let s = r.message;
            s.validate(monotonic_ns(), &ValidationParams::default())
                .expect("valid status");
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

#[test]
fn runs_observes_tracks_reports_and_stops_cleanly_on_sigint() {
    let p = TestPrefix::new(11);
    let scenario = p.scenario_file(true, 1.0);
    let stats = p.dir.join("stats");
    let peers = Peers::start(&p.config, &p.names);
    let plant = peers.plant.clone();
    let mut daemon = KillOnDrop(spawn_daemon(
        &p,
        &[
            "--scenario",
            scenario.to_str().expect("utf-8 path"),
            "--stats-dir",
            stats.to_str().expect("utf-8 path"),
        ],
    ));
    let pid = daemon.0.id();

    let node = open_node::<ipc::Service>(&p.config, "test-client").expect("client node");
    let status_sub = subscriber::<_, DaemonStatus>(&node, &p.names).expect("status subscriber");
    let mut phases = Vec::new();
    let mut first: Option<(Instant, DaemonStatus)> = None;
    let mut last = None;
    let mut messages = 0u32;
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(8) {
        let Some(s) = next_status(&status_sub, Duration::from_millis(500)) else {
            continue;
        };
        messages += 1;
        let phase = Phase::from_u32(s.phase).expect("phase");
        if phases.last() != Some(&phase) {
            phases.push(phase);
        }
        first.get_or_insert((Instant::now(), s));
        last = Some((Instant::now(), s));
        if phase == Phase::Tracking && phases.contains(&Phase::Observing) && messages > 30 {
            break;
        }
    }
    let log = daemon_log(&p);
    assert!(
        phases.contains(&Phase::Observing),
        "phases {phases:?}\n{log}"
    );
    assert!(
        phases.contains(&Phase::Tracking),
        "phases {phases:?}\n{log}"
    );
    let obs_at = phases.iter().position(|&x| x == Phase::Observing);
    let track_at = phases.iter().position(|&x| x == Phase::Tracking);
    assert!(obs_at < track_at, "observing before tracking: {phases:?}");
    let ((t0, s0), (t1, s1)) = (first.expect("a status"), last.expect("a status"));
    let span = (t1 - t0).as_secs_f64();
    let rate = f64::from(messages - 1) / span;
    assert!(
        (5.0..=40.0).contains(&rate),
        "status at {rate:.1} Hz ({messages} in {span:.2} s)"
    );
    assert!(
        s1.ticks > s0.ticks + 500,
        "ticks {} -> {}",
        s0.ticks,
        s1.ticks
    );
    assert_eq!(s1.pid, pid);
    assert_eq!((s1.rate_hz, s1.joint_count), (1000.0, 6));
    assert!(s1.path >= 1, "a path was chosen");
    assert!(
        s1.latency[1].count > 0 && s1.latency[1].p99_ns > 0,
        "tick compute summary"
    );
    assert!(
        plant.commands.load(Ordering::SeqCst) > 1000,
        "the plant got commands"
    );
    assert_eq!(
        plant.bad_commands.load(Ordering::SeqCst),
        0,
        "every command finite and within the limits"
    );

    // Peers leave first (so no node of the prefix is alive at the daemon's exit).
    drop(status_sub);
    drop(node);
    peers.stop();

    let sent = Instant::now();
    signal(pid, "INT");
    let status = wait_exit(&mut daemon.0, Duration::from_secs(2));
    let took = sent.elapsed();
    let log = daemon_log(&p);
    let status = status.unwrap_or_else(|| panic!("no exit within 2 s of SIGINT\n{log}"));
    assert!(status.success(), "exit {status:?}\n{log}");
    assert!(took < Duration::from_secs(2));
    for f in [
        "pursuitd.hlog",
        "tick_compute.hgrm",
        "wake_lateness.hgrm",
        "summary.json",
    ] {
        assert!(stats.join(f).is_file(), "{f} written\n{log}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(stats.join("summary.json")).expect("read"))
            .expect("summary.json is JSON");
    assert!(summary["ticks"].as_u64().expect("ticks") > 1000);
    assert!(
        summary["latency_us"]["tick_compute"]["p99"]
            .as_f64()
            .expect("p99")
            > 0.0
    );
    eprintln!("status {rate:.1} Hz, phases {phases:?}, SIGINT -> exit {took:?}");
    let left = p.shm_files();
    assert!(
        left.is_empty(),
        "shared memory left behind: {left:?}\n{log}"
    );
}

#[test]
fn plant_loss_holds_commands_nothing_and_resumes_without_a_jump() {
    let p = TestPrefix::new(12);
    let scenario = p.scenario_file(false, 6.0);
    let peers = Peers::start(&p.config, &p.names);
    let plant = peers.plant.clone();
    let mut daemon = KillOnDrop(spawn_daemon(
        &p,
        &["--scenario", scenario.to_str().expect("utf-8 path")],
    ));
    let node = open_node::<ipc::Service>(&p.config, "test-client").expect("client node");
    let status_sub = subscriber::<_, DaemonStatus>(&node, &p.names).expect("status subscriber");
    let cmd_sub = subscriber::<_, JointCommand>(&node, &p.names).expect("command subscriber");

    let start = Instant::now();
    let mut tracking = false;
    let mut losses_before = 0;
    while start.elapsed() < Duration::from_secs(5) && !tracking {
        if let Some(s) = next_status(&status_sub, Duration::from_millis(200)) {
            tracking = s.phase == Phase::Tracking as u32;
        }
    }
    std::thread::sleep(Duration::from_millis(300));
    if let Some(s) = next_status(&status_sub, Duration::from_millis(300)) {
        // A loaded machine can stall the test's plant thread past the 5 ms watchdog
        // now and then: count from here.
        losses_before = s.plant_losses;
    }
    assert!(tracking, "tracking\n{}", daemon_log(&p));

    // The plant goes silent.
    plant.paused.store(true, Ordering::SeqCst);
    let paused = Instant::now();
    let mut lost = None;
    while paused.elapsed() < Duration::from_secs(1) {
        if let Ok(Some(r)) = status_sub.latest() {
            let s = r.message;
            if s.phase == Phase::Holding as u32 && s.flags & STATUS_PLANT_CONNECTED == 0 {
                lost = Some((paused.elapsed(), s));
                break;
            }
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    let (after, s) = lost.unwrap_or_else(|| panic!("no plant-lost status\n{}", daemon_log(&p)));
    assert!(
        after < Duration::from_millis(50),
        "plant lost reported after {after:?}"
    );
    assert!(
        s.plant_losses > losses_before,
        "losses {} -> {}",
        losses_before,
        s.plant_losses
    );
    assert!(
        s.last_error().expect("utf-8").contains("plant lost"),
        "{:?}",
        s.last_error()
    );
    // No motion: nothing is commanded while the plant is lost.
    std::thread::sleep(Duration::from_millis(20));
    let before = cmd_sub.latest().expect("receive").map(|r| r.message);
    let last_seq = before.map_or(0, |c| c.header.sequence);
    std::thread::sleep(Duration::from_millis(150));
    assert!(
        cmd_sub.latest().expect("receive").is_none(),
        "a command while the plant is lost"
    );

    // A plant returns elsewhere (a new process at another pose).
    let mut q2 = fig12_initial();
    for (i, x) in q2.iter_mut().enumerate() {
        *x += 0.02 * (i as f64 + 1.0);
    }
    *plant.teleport.lock().expect("lock") = Some(q2);
    plant.paused.store(false, Ordering::SeqCst);
    let mut seen = Vec::new();
    let resumed = Instant::now();
    while resumed.elapsed() < Duration::from_millis(500) && seen.len() < 3 {
        if let Ok(Some(r)) = cmd_sub.latest() {
            seen.push(r.message);
        }
        std::hint::spin_loop();
    }
    assert!(!seen.is_empty(), "commands again after the plant returned");
    let first = seen[0];
    let dt_steps = (first.header.sequence - last_seq) as f64;
    let max_dev = (0..6)
        .map(|i| (first.position_rad[i] - q2[i]).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "plant lost reported after {after:?}; first command seen after resume: seq {} (last before loss {last_seq}), max deviation {max_dev:e} rad",
        first.header.sequence
    );
    if first.header.sequence == last_seq + 1 {
        assert_eq!(
            first.position_rad[..6],
            q2,
            "the first command equals the reported position"
        );
    } else {
        // Missed the very first one (latest-value delivery): still no jump.
        assert!(
            max_dev <= VMAX * 0.001 * dt_steps + 1e-9,
            "jump of {max_dev} rad after {dt_steps} commands"
        );
    }
    assert!(seen.iter().all(command_ok));

    drop(cmd_sub);
    drop(status_sub);
    drop(node);
    peers.stop();
    signal(daemon.0.id(), "TERM");
    let st = wait_exit(&mut daemon.0, Duration::from_secs(2)).expect("exit on SIGTERM");
    assert!(st.success(), "{st:?}\n{}", daemon_log(&p));
}
