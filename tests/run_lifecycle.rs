//! Real processes under their own prefixes: a clean stop on SIGINT leaves no
//! shared memory behind; a plant started after the daemon, and a daemon started
//! after the plant, both connect.

mod common;

use common::Proc;
use nix::sys::signal::Signal;
use std::time::Duration;

fn connected(prefix: &str) -> bool {
    common::status(prefix)
        .is_some_and(|s| s["plant_connected"] == true && s["scene_connected"] == true)
}

#[test]
fn plant_after_daemon_connects_and_sigint_leaves_no_shared_memory() {
    let prefix = common::prefix("order1");
    let dir = common::temp_dir("order1");
    let mut d = Proc::start(
        "pursuitd",
        &[
            "--prefix",
            &prefix,
            "--stats-dir",
            dir.join("stats").to_str().expect("utf-8"),
        ],
        &dir.join("d.log"),
    );
    assert!(
        common::poll(Duration::from_secs(10), || common::status(&prefix)).is_some(),
        "daemon status"
    );
    std::thread::sleep(Duration::from_millis(500));
    let mut p = Proc::start("sim-plant", &["--prefix", &prefix], &dir.join("p.log"));
    assert!(
        common::poll(Duration::from_secs(10), || connected(&prefix).then_some(())).is_some(),
        "plant and scene connect to a running daemon"
    );
    let s = d.stop(Duration::from_secs(5));
    assert!(s.success(), "daemon exit {s:?}");
    let s = p.stop(Duration::from_secs(5));
    assert!(s.success(), "plant exit {s:?}");
    assert!(
        dir.join("stats")
            .read_dir()
            .map(|r| r.count() > 0)
            .unwrap_or(false),
        "histograms written on exit"
    );
    let left = common::shm_files(&prefix);
    common::remove_shm(&prefix);
    assert!(left.is_empty(), "shared memory left after SIGINT: {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn daemon_after_plant_connects() {
    let prefix = common::prefix("order2");
    let dir = common::temp_dir("order2");
    let mut p = Proc::start("sim-plant", &["--prefix", &prefix], &dir.join("p.log"));
    std::thread::sleep(Duration::from_millis(800));
    let mut d = Proc::start("pursuitd", &["--prefix", &prefix], &dir.join("d.log"));
    assert!(
        common::poll(Duration::from_secs(10), || connected(&prefix).then_some(())).is_some(),
        "a daemon started after the plant connects"
    );
    d.signal(Signal::SIGTERM);
    assert!(
        d.wait_for(Duration::from_secs(5))
            .is_some_and(|s| s.success()),
        "daemon stops on SIGTERM"
    );
    assert!(p.stop(Duration::from_secs(5)).success());
    let left = common::shm_files(&prefix);
    common::remove_shm(&prefix);
    assert!(left.is_empty(), "shared memory left: {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
