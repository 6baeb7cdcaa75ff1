//! `pursuit run` on the default scenario (fig12), three real processes over
//! iceoryx2: the object is grasped with no collision, on the same path and within
//! 0.5 s of `pursuit simulate` on the same scenario (the offline loop of the same
//! algorithm: the scenario's avoidance, re-planning and motion planning; `pursuit
//! reproduce synthetic` runs the paper's method instead); every latency has samples
//! and its percentiles in order (p50 <= p99 <= p99.9 <= max).

mod common;

#[test]
fn run_grasps_like_the_offline_reproduction() {
    let prefix = common::prefix("grasp");
    let out = common::temp_dir("grasp");
    let (status, stdout, stderr) = common::pursuit(&[
        "run",
        "--json",
        "--prefix",
        &prefix,
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(status.success(), "pursuit run failed: {stderr}");
    let v: serde_json::Value =
        serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("run --json: {e}: {stdout}"));

    let scenario = pursuit_client::scenarios::load(pursuit_client::scenarios::DEFAULT, &[])
        .expect("default scenario");
    let offline = pursuit_client::score::scene::run(&scenario).expect("simulate");
    let want = pursuit_client::score::scene::summary(&offline);
    let want_t = want.t_grasp_s.expect("offline grasp");
    let want_path = want.path.clone().expect("offline path");

    assert_eq!(v["grasped"], true, "not grasped: {v}");
    let t = v["t_grasp_s"].as_f64().expect("t_grasp_s");
    assert!(
        (t - want_t).abs() <= 0.5,
        "grasped at {t} s, offline at {want_t} s"
    );
    assert_eq!(v["path"].as_str(), Some(want_path.as_str()), "path");
    assert_eq!(v["collisions"].as_u64(), Some(0), "collisions: {v}");
    assert!(v["min_clearance_mm"].as_f64().expect("clearance") > 0.0);
    assert_ne!(
        v["pids"]["daemon"], v["pids"]["plant"],
        "separate processes"
    );
    for k in [
        "wake_latency_us",
        "tick_compute_us",
        "obs_to_cmd_us",
        "cmd_to_state_us",
    ] {
        let count = v[k]["count"]
            .as_u64()
            .unwrap_or_else(|| panic!("{k}.count missing: {v}"));
        assert!(count > 0, "{k}: no samples: {}", v[k]);
        let mut last = 0.0;
        for p in ["p50", "p99", "p999", "max"] {
            let x = v[k][p]
                .as_f64()
                .unwrap_or_else(|| panic!("{k}.{p} missing: {v}"));
            assert!(x.is_finite() && x >= 0.0, "{k}.{p} = {x}");
            assert!(
                x >= last,
                "{k}: p50 <= p99 <= p99.9 <= max broken at {p}: {}",
                v[k]
            );
            last = x;
        }
    }
    for f in ["summary.json", "trajectory.csv"] {
        assert!(out.join(f).exists(), "{f} written");
    }
    assert!(
        common::shm_files(&prefix).is_empty(),
        "shared memory left: {:?}",
        common::shm_files(&prefix)
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&out);
}
