//! Regression (issue 12 follow-up): the daemon builds its arm model from the plant it
//! finds at start, and a plant that went away and came back as another arm (the
//! same joint count, other link lengths) was commanded with the old model: nothing
//! looked at the description after discovery. Now the daemon watches it: the same
//! arm coming back is controlled on; another arm stops the daemon, naming both arms.

mod common;

use std::time::Duration;

#[test]
fn a_plant_that_returns_as_another_arm_stops_the_daemon_naming_both() {
    let prefix = common::prefix("changed");
    let dir = common::temp_dir("changed");
    let mut daemon = common::daemon(&prefix, &dir, "daemon.log", &["--duration", "60"]);
    let mut arm = common::arm(&prefix, &dir, "arm1.log", &[]);
    let pre: &str = &prefix;
    let connected =
        |want: bool| move || common::status(pre).filter(|v| v["plant_connected"] == want);
    common::poll(Duration::from_secs(15), connected(true)).expect("the daemon finds the plant");

    // The same arm comes back: the daemon controls it on.
    assert!(arm.stop(Duration::from_secs(5)).success(), "sim-plant 1");
    common::poll(Duration::from_secs(5), connected(false)).expect("the daemon sees it go");
    let mut arm = common::arm(&prefix, &dir, "arm2.log", &[]);
    common::poll(Duration::from_secs(15), connected(true)).expect("the same arm is taken back");
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        daemon.wait_for(Duration::from_millis(10)).is_none(),
        "the daemon stopped on the same arm: {}",
        common::log_text(&dir.join("daemon.log"))
    );

    // Another arm: 6 joints as before, the first link 10 mm longer.
    assert!(arm.stop(Duration::from_secs(5)).success(), "sim-plant 2");
    common::poll(Duration::from_secs(5), connected(false)).expect("the daemon sees it go");
    let mut other = common::arm(
        &prefix,
        &dir,
        "arm3.log",
        &[
            "--set",
            "arm.lengths_mm=[160.0, 150.0, 150.0, 150.0, 150.0, 150.0]",
        ],
    );
    let status = daemon
        .wait_for(Duration::from_secs(10))
        .expect("the daemon stops within 10 s of another arm's description");
    let log = common::log_text(&dir.join("daemon.log"));
    assert!(!status.success(), "a changed arm is an error exit: {log}");
    assert!(
        log.contains("now describes 6 links [160.0, 150.0, 150.0, 150.0, 150.0, 150.0] mm")
            && log.contains("6 links [150.0, 150.0, 150.0, 150.0, 150.0, 150.0] mm"),
        "names both arms: {log}"
    );
    assert!(other.stop(Duration::from_secs(5)).success(), "sim-plant 3");
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
