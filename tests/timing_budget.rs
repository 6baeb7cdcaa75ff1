//! The timing budget on a 2-core machine: pursuitd and sim-plant pinned to cores
//! 0-1 (the control thread on 1, everything else on 0), a bounded CPU load added by the test itself, 10 s at 1 kHz: at most 1 %
//! missed deadlines and a tick compute p99 under 50 us. The budgets are generous on
//! purpose (the precise figures belong to `pursuit bench` and the README).
//!
//! This VM now and then stalls as a whole for ~100 ms (both vCPUs; seen by every
//! process at once). The daemon cannot keep deadlines the machine does not keep, so
//! a bare deadline sleeper (`pursuit_rt::timing::floor_loop`, what cyclictest
//! measures) runs beside it at the same priority, and the deadlines the floor
//! missed too are not held against the daemon: the budget is 1 % of the ticks plus
//! the floor's own misses.

mod common;

use common::Proc;
use std::time::{Duration, Instant};

/// The shipped config with its `"auto"` CPU keys replaced by `values`
/// (`(key, value)`), each of which must be in the file.
fn with_cpus(
    file: &str,
    dir: &std::path::Path,
    name: &str,
    values: &[(&str, &str)],
) -> std::path::PathBuf {
    let mut text =
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file))
            .expect("config");
    for (k, v) in values {
        let auto = format!("\n{k} = \"auto\"\n");
        assert!(text.contains(&auto), "{file} has no {auto:?}");
        text = text.replace(&auto, &format!("\n{k} = {v}\n"));
    }
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write config");
    path
}

#[test]
fn ten_seconds_at_1khz_under_load_meet_the_budget() {
    let prefix = common::prefix("budget");
    let dir = common::temp_dir("budget");
    // Cores 0-1 whatever the machine: the control thread on 1 (kept awake), the
    // daemon's other threads and the whole plant on 0, as "auto" lays out 2 cores.
    let dcfg = with_cpus(
        "config/daemon.toml",
        &dir,
        "daemon.toml",
        &[("cpus", "[1]"), ("process_cpus", "[0]")],
    );
    let pcfg = with_cpus(
        "config/plant.toml",
        &dir,
        "plant.toml",
        &[("process_cpus", "[0]")],
    );
    let stats = dir.join("stats");
    let s = |p: &std::path::Path| p.to_str().expect("utf-8").to_string();
    let mut plant = Proc::start(
        "sim-plant",
        &[
            "--config",
            &s(&pcfg),
            "--prefix",
            &prefix,
            "--duration",
            "14",
        ],
        &dir.join("plant.log"),
    );
    let mut daemon = Proc::start(
        "pursuitd",
        &[
            "--config",
            &s(&dcfg),
            "--prefix",
            &prefix,
            "--rate",
            "1000",
            "--duration",
            "10",
            "--stats-dir",
            &s(&stats),
        ],
        &dir.join("daemon.log"),
    );

    // The machine's floor over the same 10 s: a bare deadline sleeper at the daemon's
    // priority on the daemon's control CPU (1), so it sees the same stalls.
    let floor = std::thread::spawn(|| {
        let rt = pursuit_rt::rt::apply(&pursuit_rt::rt::RtConfig {
            mlock: false,
            fifo_priority: Some(80),
            cpus: Some(vec![1]),
            timer_slack_ns: Some(1),
        });
        let run = pursuit_rt::timing::floor_loop(1000.0, Duration::from_secs(10), |_| {})
            .expect("floor loop at 1 kHz");
        (run, rt.to_string())
    });

    // The bounded load: one thread busy half of every 4 ms for the 10 s.
    let load = std::thread::spawn(|| {
        let t0 = Instant::now();
        let mut x = 0u64;
        while t0.elapsed() < Duration::from_secs(10) {
            let busy = Instant::now();
            while busy.elapsed() < Duration::from_millis(2) {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        x
    });

    let exit = daemon
        .wait_for(Duration::from_secs(30))
        .expect("pursuitd ends after --duration 10");
    let _ = load.join();
    let (floor, floor_rt) = floor.join().expect("floor thread");
    assert!(exit.success(), "pursuitd exit {exit:?}");
    plant.stop(Duration::from_secs(5));

    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(stats.join("summary.json")).expect("summary.json"),
    )
    .expect("json");
    let ticks = summary["ticks"].as_f64().expect("ticks");
    let missed = summary["missed_deadlines"].as_f64().expect("missed");
    let p99 = summary["latency_us"]["tick_compute"]["p99"]
        .as_f64()
        .expect("tick p99");
    assert!(ticks >= 9000.0, "ran {ticks} ticks in 10 s at 1 kHz");
    assert!(
        missed <= 0.01 * ticks + floor.missed as f64,
        "missed {missed} of {ticks} deadlines (budget 1 % plus the floor's {} of {} \
         missed, floor rt: {floor_rt})",
        floor.missed,
        floor.wakes
    );
    assert!(p99 < 50.0, "tick compute p99 {p99} us (budget 50 us)");
    assert_eq!(
        summary["rt"]["pinned"], true,
        "pinned to cores 0-1: {}",
        summary["rt"]
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
