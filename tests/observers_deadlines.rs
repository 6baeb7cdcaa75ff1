//! Observers stay off the control path (issue 13): `pursuit run` on fig12 with the
//! recorder and the viewer attached, and a Foxglove client subscribed to the scene,
//! misses no more deadlines than the same run without them, within a budget that
//! holds on a noisy shared 2-core machine: 1 percentage point (the README's measured
//! figures, from `pursuit bench`'s `observers` section, are the precise comparison).
//! It also checks that the observers did their job meanwhile: the recording lost
//! nothing and the client received scene updates.

mod common;
mod observe;

use std::time::Duration;

/// Allowed extra missed deadlines with observers, percentage points of the ticks.
const BUDGET_PCT: f64 = 1.0;

fn missed_pct(summary: &serde_json::Value) -> (u64, u64, f64) {
    let ticks = summary["counters"]["ticks"].as_u64().expect("ticks");
    let missed = summary["counters"]["missed_deadlines"]
        .as_u64()
        .expect("missed");
    (
        ticks,
        missed,
        100.0 * missed as f64 / (ticks + missed).max(1) as f64,
    )
}

#[test]
fn a_run_with_recorder_viewer_and_client_misses_no_more_deadlines() {
    let dir = common::temp_dir("obsdl");
    // Without observers.
    let p0 = common::prefix("obs0");
    let bare = dir.join("bare").display().to_string();
    let (status, out, err) = common::pursuit(&[
        "run",
        "--prefix",
        &p0,
        "--out",
        &bare,
        "--json",
        "--no-record",
    ]);
    assert!(status.success(), "pursuit run failed: {err}\n{out}");
    let without: serde_json::Value = serde_json::from_str(&out).expect("summary");
    common::remove_shm(&p0);

    // With: recording (the default), --view on a free port, and a client.
    let p1 = common::prefix("obs1");
    let with_dir = dir.join("with");
    let with_s = with_dir.display().to_string();
    let view_log = with_dir.join("view.log");
    let client = std::thread::spawn(move || {
        let line = observe::wait_line(&view_log, "pursuit view: serving", Duration::from_secs(20));
        let port: u16 = line
            .split("ws://")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|a| a.rsplit(':').next())
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("no port in {line:?}"));
        let _ = pursuit_rt::cpus::pin_peer_process(&pursuit_rt::config::CpuChoice::Auto);
        pursuit_record::probe::probe(
            "127.0.0.1",
            port,
            "/scene",
            Duration::from_secs(10),
            Duration::from_secs(8),
        )
    });
    let (status, out, err) = common::pursuit(&[
        "run",
        "--prefix",
        &p1,
        "--out",
        &with_s,
        "--json",
        "--view",
        "--view-port",
        "0",
    ]);
    assert!(status.success(), "pursuit run --view failed: {err}\n{out}");
    let with: serde_json::Value = serde_json::from_str(&out).expect("summary");
    common::remove_shm(&p1);
    let probed = client
        .join()
        .expect("client thread")
        .expect("the client connected");

    let (t0, m0, pct0) = missed_pct(&without);
    let (t1, m1, pct1) = missed_pct(&with);
    eprintln!(
        "without observers: {m0} of {t0} missed ({pct0:.3} %); with: {m1} of {t1} ({pct1:.3} %); client got {} scene updates at {:.1} Hz",
        probed.messages,
        probed.rate_hz()
    );
    assert!(
        pct1 <= pct0 + BUDGET_PCT,
        "with observers {pct1:.3} % missed, without {pct0:.3} % (budget +{BUDGET_PCT} points)"
    );
    assert_eq!(with["recording"]["lost"], 0, "{with:#}");
    assert!(probed.messages > 100, "{probed:?}");
    assert_eq!(probed.schema_name, "foxglove.SceneUpdate");
    assert_eq!(with["grasped"], true, "{with:#}");
    let _ = std::fs::remove_dir_all(&dir);
}
