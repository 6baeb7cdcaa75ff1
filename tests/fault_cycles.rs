//! Twenty `kill -9`-and-restart cycles of the plant (with the daemon running), and
//! twenty of the daemon (with the plant running): every restart starts and
//! connects (no failed start), and the number of files of the prefix in /dev/shm
//! does not grow (dead nodes' resources are reclaimed by the next start-up and on
//! peer loss). The two tests use their own prefixes and run in parallel.

mod common;

use common::{Proc, Recorder};
use pursuit_interface::DaemonStatus;
use std::time::{Duration, Instant};

const CYCLES: usize = 20;

/// Waits until the prefix's file count is stable for 100 ms (or 2 s pass).
fn settled_count(prefix: &str) -> usize {
    let t0 = Instant::now();
    let mut last = common::shm_files(prefix).len();
    let mut since = Instant::now();
    while t0.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(20));
        let n = common::shm_files(prefix).len();
        if n != last {
            last = n;
            since = Instant::now();
        } else if since.elapsed() >= Duration::from_millis(100) {
            break;
        }
    }
    last
}

fn connected(m: &DaemonStatus) -> bool {
    use pursuit_interface::daemon_to_client::STATUS_SCENE_CONNECTED;
    common::plant_connected(m) && m.flags & STATUS_SCENE_CONNECTED != 0
}

fn cycles(tag: &str, kill_daemon: bool) {
    let prefix = common::prefix(tag);
    let dir = common::temp_dir(tag);
    let status = Recorder::<DaemonStatus>::start(&prefix, Duration::from_millis(1));
    let start_plant = |i: usize| -> Proc {
        Proc::start(
            "sim-plant",
            &["--prefix", &prefix],
            &dir.join(format!("p{i}.log")),
        )
    };
    let mut d = common::daemon(&prefix, &dir, "d0.log", &[]);
    let mut p = start_plant(0);
    assert!(
        status
            .wait_for(Duration::from_secs(10), 0, connected)
            .is_some(),
        "first start"
    );
    let mut counts = vec![settled_count(&prefix)];
    let t0 = Instant::now();
    for i in 1..=CYCLES {
        let victim = if kill_daemon { &mut d } else { &mut p };
        let _ = common::kill9(victim);
        let restart_ns = common::monotonic_ns();
        if kill_daemon {
            d = common::daemon(&prefix, &dir, &format!("d{i}.log"), &[]);
        } else {
            p = start_plant(i);
        }
        let pid = d.pid() as u32;
        let up = status.wait_for(Duration::from_secs(10), restart_ns, |m| {
            // A plant kill must first be seen as a loss (the i-th), then the new
            // plant as connected; a daemon restart shows as a new pid.
            let seen = kill_daemon || m.plant_losses >= i as u64;
            m.pid == pid && m.header.stamp_ns > restart_ns && seen && connected(m)
        });
        let log = if kill_daemon {
            format!("d{i}.log")
        } else {
            format!("p{i}.log")
        };
        assert!(
            up.is_some(),
            "cycle {i}: the restarted process did not connect: {}",
            common::log_text(&dir.join(log))
        );
        for proc in [&mut d, &mut p] {
            assert!(
                proc.child.try_wait().expect("try_wait").is_none(),
                "cycle {i}: {} exited",
                proc.name
            );
        }
        counts.push(settled_count(&prefix));
    }
    eprintln!(
        "{tag}: {CYCLES} cycles in {:.1} s; files of the prefix after each: {counts:?}",
        t0.elapsed().as_secs_f64()
    );
    let first = counts[0];
    assert!(
        counts.iter().all(|&n| n <= first),
        "files in /dev/shm grew over the cycles: {counts:?}"
    );
    drop(status);
    assert!(d.stop(Duration::from_secs(5)).success(), "daemon exit");
    assert!(p.stop(Duration::from_secs(5)).success(), "plant exit");
    let left = common::shm_files(&prefix);
    common::remove_shm(&prefix);
    assert!(left.is_empty(), "left after the clean stop: {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn twenty_plant_kills_no_growth_no_failed_start() {
    cycles("cyplant", false);
}

#[test]
fn twenty_daemon_kills_no_growth_no_failed_start() {
    cycles("cydaemon", true);
}
