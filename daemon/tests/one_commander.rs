//! Regression (issue 12, item 4): a second `pursuitd` on a prefix started, took the
//! plant and the scene, and both daemons commanded the arm; a third failed with
//! iceoryx2's `ExceedsMaxSupportedPublishers`. Now every daemon after the first is
//! refused at start, within a second, naming the running daemon's pid; of two
//! started at the same moment exactly one runs.

mod common;

use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::*;

fn pursuitd(p: &TestPrefix) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pursuitd"));
    c.args(["--prefix", &p.prefix]);
    c
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Until the first daemon holds the prefix: it takes the claim before it looks for
/// a plant (there is none in this test, so it waits for one, holding the claim).
fn wait_running(p: &TestPrefix) {
    let t0 = Instant::now();
    while !(daemon_log(p).contains("running: prefix")
        || daemon_log(p).contains("waiting for a plant"))
    {
        assert!(
            t0.elapsed() < Duration::from_secs(15),
            "the first daemon did not start: {}",
            daemon_log(p)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn assert_refused(out: &Output, pid: u32, took: Duration) {
    let err = stderr(out);
    assert!(!out.status.success(), "a second daemon ran: {err}");
    assert!(err.contains("already running on prefix"), "says why: {err}");
    assert!(
        err.contains(&format!("pid {pid}")),
        "names pid {pid}: {err}"
    );
    assert!(!err.contains("ExceedsMaxSupportedPublishers"), "{err}");
    assert!(took < Duration::from_secs(1), "refused after {took:?}");
}

#[test]
fn a_second_and_a_third_daemon_are_refused_at_once_naming_the_first() {
    let p = TestPrefix::new(201);
    let mut first = KillOnDrop(spawn_daemon(&p, &["--duration", "30"]));
    wait_running(&p);
    let pid = first.0.id();
    for _ in 0..2 {
        let t0 = Instant::now();
        let out = pursuitd(&p)
            .args(["--duration", "5"])
            .output()
            .expect("run pursuitd");
        assert_refused(&out, pid, t0.elapsed());
    }
    assert!(
        matches!(first.0.try_wait(), Ok(None)),
        "the first daemon runs on"
    );
    signal(pid, "INT");
    let status = wait_exit(&mut first.0, Duration::from_secs(10)).expect("first exits");
    assert!(status.success(), "first exits cleanly: {}", daemon_log(&p));
    // Its claim is released with it: a new daemon may start now.
    let mut next = KillOnDrop(
        pursuitd(&p)
            .args(["--duration", "0.5"])
            .stderr(Stdio::piped())
            .spawn()
            .expect("start"),
    );
    let status = wait_exit(&mut next.0, Duration::from_secs(15)).expect("next exits");
    assert!(status.success(), "a daemon starts after the first stopped");
}

#[test]
fn of_two_daemons_started_together_exactly_one_runs() {
    let p = TestPrefix::new(202);
    // Each exits by itself (--duration 3) if the test fails midway.
    let spawn = || {
        pursuitd(&p)
            .args(["--duration", "3"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start pursuitd")
    };
    let (a, b) = (spawn(), spawn());
    let (a, b) = (
        a.wait_with_output().expect("a's output"),
        b.wait_with_output().expect("b's output"),
    );
    let ok = [a.status.success(), b.status.success()];
    assert_eq!(
        ok.iter().filter(|x| **x).count(),
        1,
        "exactly one runs: a {}\nb {}",
        stderr(&a),
        stderr(&b)
    );
    let refused = if ok[0] { &b } else { &a };
    assert!(
        stderr(refused).contains("already running on prefix"),
        "{}",
        stderr(refused)
    );
}
