//! `pursuit bench --quick --json` runs to the end and reports every key of
//! issue 5, each figure finite and positive (the `rate` counts `missed`,
//! `missed_pct` and `max_hz` finite and >= 0: 0 is a legitimate result), every
//! latency with samples and its percentiles in order (p50 <= p99 <= p99.9 <= max),
//! and `meta.not_measured` is gone; issue 10's verdict on the constrained tick is the
//! measured p99's against the budget. (Values belong to the benchmark, not to this test.)
//! It also leaves no shared-memory file of its prefixes behind. The `rate` and
//! `memory` sections start the real `pursuitd` and `sim-plant` from the target
//! directory: build them first (`cargo build --release --workspace`).

use serde_json::Value;
use std::process::Command;

fn figure(v: &Value, path: &str) -> f64 {
    let mut cur = v;
    for k in path.split('.') {
        cur = cur
            .get(k)
            .unwrap_or_else(|| panic!("missing key {path} (at {k}) in {v}"));
    }
    let x = cur
        .as_f64()
        .unwrap_or_else(|| panic!("{path} is not a number: {cur}"));
    assert!(x.is_finite() && x > 0.0, "{path} = {x}");
    x
}

/// The figures at `group.{name}` for `names` (in order) are non-decreasing.
fn in_order(v: &Value, group: &str, names: &[&str]) {
    let mut last = f64::MIN;
    for n in names {
        let path = format!("{group}.{n}");
        let x = figure(v, &path);
        assert!(
            x >= last,
            "{group}: {names:?} must not decrease, {path} = {x} after {last}"
        );
        last = x;
    }
}

/// A sample count at `path`: present and at least 1.
fn samples(v: &Value, path: &str) {
    let n = count(v, path);
    assert!(n >= 1.0, "{path} = {n}: no samples");
}

fn count(v: &Value, path: &str) -> f64 {
    let x = v
        .pointer(&format!("/{}", path.replace('.', "/")))
        .unwrap_or_else(|| panic!("missing key {path} in {v}"))
        .as_f64()
        .unwrap_or_else(|| panic!("{path} is not a number"));
    assert!(x.is_finite() && x >= 0.0, "{path} = {x}");
    x
}

#[test]
fn quick_bench_reports_every_key() {
    let dir = std::env::temp_dir().join(format!("pursuit-bench-quick-{}", std::process::id()));
    let t0 = std::time::Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_pursuit"))
        .args(["bench", "--quick", "--json", "--out"])
        .arg(&dir)
        .output()
        .expect("runs pursuit");
    let elapsed = t0.elapsed();
    assert!(
        out.status.success(),
        "pursuit bench failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(elapsed.as_secs() < 60, "--quick took {elapsed:?}");
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object on stdout");

    let mut keys = Vec::new();
    let ticks = [
        "obstacles_4",
        "obstacles_16",
        "obstacles_32",
        "naive_4",
        "constrained_4",
        "constrained_16",
        "constrained_32",
    ];
    for n in ticks {
        for p in ["p50_ns", "p99_ns"] {
            keys.push(format!("tick.{n}.{p}"));
        }
    }
    keys.push("tick.vs_naive".into());
    // Issue 10's verdict at 4 and 32 obstacles: the measured p99 against the budget.
    for n in ["constrained_4", "constrained_32"] {
        keys.push(format!("tick.issue10.{n}.budget_p99_ns"));
        let p99 = figure(&v, &format!("tick.issue10.{n}.p99_ns"));
        assert_eq!(p99, figure(&v, &format!("tick.{n}.p99_ns")), "{n}");
        let budget = figure(&v, &format!("tick.issue10.{n}.budget_p99_ns"));
        let met = v
            .pointer(&format!("/tick/issue10/{n}/met"))
            .and_then(Value::as_bool)
            .unwrap_or_else(|| panic!("tick.issue10.{n}.met is not a boolean"));
        assert_eq!(met, p99 < budget, "{n}: the verdict is the measured p99's");
    }
    for n in ["obstacles_4", "obstacles_16", "obstacles_32"] {
        let ticks = count(&v, &format!("meta.tick.constrained.{n}.ticks"));
        assert!(ticks >= 1.0, "meta.tick.constrained.{n}.ticks = {ticks}");
        for k in ["active", "relaxed", "guard_near"] {
            let x = count(&v, &format!("meta.tick.constrained.{n}.{k}"));
            assert!(x <= ticks, "meta.tick.constrained.{n}.{k} = {x} of {ticks}");
        }
    }
    for n in ["obstacles_4", "obstacles_32"] {
        for k in [
            "ours.p50_ns",
            "ours.p99_ns",
            "clarabel.p50_ns",
            "clarabel.p99_ns",
            "vs_clarabel",
            "vs_clarabel_p99",
        ] {
            keys.push(format!("qp.{n}.{k}"));
        }
    }
    let four = ["p50_us", "p99_us", "p999_us", "max_us"];
    for n in ["ours", "floor"] {
        keys.extend(four.iter().map(|p| format!("wake.{n}.{p}")));
    }
    keys.push("wake.vs_floor_p99".into());
    keys.push("wake.vs_floor_p999".into());
    for n in ["iceoryx2", "uds", "udp", "floor"] {
        keys.extend(four.iter().map(|p| format!("ipc.{n}.{p}")));
    }
    for r in ["vs_uds_p99", "vs_udp_p99", "vs_floor_p99"] {
        keys.push(format!("ipc.{r}"));
    }
    for b in [5, 17, 33] {
        for h in [40, 200] {
            for p in ["p50_us", "p99_us"] {
                keys.push(format!("planner.bodies_{b}_hist_{h}.{p}"));
            }
        }
    }
    for p in ["p50_us", "p99_us"] {
        keys.push(format!("planner.poly_bodies_17_hist_40.{p}"));
    }
    for p in ["p50_us", "p99_us", "p999_us", "max_us"] {
        keys.push(format!("motion.update.{p}"));
    }
    for hz in [1000, 2000, 5000, 10000] {
        keys.push(format!("rate.hz_{hz}.ticks"));
        count(&v, &format!("rate.hz_{hz}.missed"));
        let pct = count(&v, &format!("rate.hz_{hz}.missed_pct"));
        assert!(pct <= 100.0, "rate.hz_{hz}.missed_pct = {pct}");
    }
    let max_hz = count(&v, "rate.max_hz");
    assert!(
        [0.0, 1000.0, 2000.0, 5000.0, 10000.0].contains(&max_hz),
        "rate.max_hz = {max_hz} is none of the rates run"
    );
    for k in ["daemon_rss_mib", "daemon_rss_last_mib", "samples"] {
        keys.push(format!("memory.{k}"));
    }
    for k in ["scenes", "jobs", "elapsed_s", "scenes_per_s"] {
        keys.push(format!("suite.{k}"));
    }
    assert_eq!(
        count(&v, "suite.scenes"),
        20.0,
        "the quick suite runs 20 scenes"
    );
    for run in ["without", "with"] {
        keys.push(format!("observers.{run}.ticks"));
        for m in ["tick", "wake"] {
            for p in ["p50", "p99", "p999"] {
                keys.push(format!("observers.{run}.{m}_{p}_us"));
            }
        }
        count(&v, &format!("observers.{run}.missed"));
        count(&v, &format!("observers.{run}.missed_pct"));
    }
    for k in [
        "tick_p99_with_vs_without",
        "wake_p99_with_vs_without",
        "recorded_messages",
        "viewer_messages",
        "viewer_rate_hz",
    ] {
        keys.push(format!("observers.{k}"));
    }
    count(&v, "observers.lost");
    for k in &keys {
        figure(&v, k);
    }
    assert!(
        v.pointer("/meta/not_measured").is_none(),
        "every section is measured now"
    );
    // Each latency has samples and its percentiles in order.
    for n in ["ours", "floor"] {
        in_order(&v, &format!("wake.{n}"), &four);
        samples(&v, &format!("meta.wake.samples.{n}"));
    }
    for n in ["iceoryx2", "uds", "udp", "floor"] {
        in_order(&v, &format!("ipc.{n}"), &four);
        samples(&v, &format!("meta.ipc.samples.{n}"));
    }
    for n in ticks {
        in_order(&v, &format!("tick.{n}"), &["p50_ns", "p99_ns"]);
    }
    samples(&v, "meta.tick.ticks");
    for n in ["obstacles_4", "obstacles_32"] {
        in_order(&v, &format!("qp.{n}.ours"), &["p50_ns", "p99_ns"]);
        in_order(&v, &format!("qp.{n}.clarabel"), &["p50_ns", "p99_ns"]);
        samples(&v, &format!("meta.qp.{n}.problems"));
        assert_eq!(
            count(&v, &format!("meta.qp.{n}.disagree")),
            0.0,
            "our QP solver worse than Clarabel on some problem: {}",
            v["meta"]["qp"]
        );
    }
    for b in [5, 17, 33] {
        for h in [40, 200] {
            in_order(
                &v,
                &format!("planner.bodies_{b}_hist_{h}"),
                &["p50_us", "p99_us"],
            );
        }
    }
    samples(&v, "meta.planner.updates");
    in_order(
        &v,
        "motion.update",
        &["p50_us", "p99_us", "p999_us", "max_us"],
    );
    samples(&v, "motion.scenes");
    let updates = count(&v, "motion.updates");
    let found = count(&v, "motion.found");
    assert!(
        updates >= 1.0 && found <= updates,
        "motion: a path in {found} of {updates} updates"
    );

    for f in ["wake_latency.svg", "ipc_round_trip.svg", "bench.json"] {
        let p = dir.join(f);
        let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(!text.is_empty(), "{} is empty", p.display());
    }
    // Each ipc prefix (`bench{pid}{transport}`) is cleaned up afterwards.
    let pid = v
        .pointer("/meta/pid")
        .and_then(Value::as_u64)
        .expect("meta.pid");
    let mut prefixes: Vec<String> = ["iceoryx2", "uds", "udp", "floor"]
        .iter()
        .map(|t| format!("bench{pid}{t}_"))
        .collect();
    prefixes.push(format!("bench_rate_{pid}_"));
    prefixes.push(format!("bench_obs_{pid}_"));
    let leftovers: Vec<String> = std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| prefixes.iter().any(|p| n.starts_with(p)))
                .collect()
        })
        .unwrap_or_default();
    assert!(leftovers.is_empty(), "left in /dev/shm: {leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
