//! Config fuzz (issue 4, "Fuzzing"): arbitrary text and bytes fed to the daemon's
//! config parser (`DaemonConfig::from_toml` and the range checks of `settings`), the
//! plant's (`PlantConfig::from_toml`, which checks ranges too) and the scenario
//! parser (`Scenario::from_toml`) never panic; they return a value or an error, and
//! every value they accept is within its documented range (checked here against
//! the numbers in `config/*.toml` and `config/scenarios/README.md`, not against the
//! parsers' own code). The inputs mix free text, arbitrary bytes (lossily decoded),
//! and valid files with one key replaced by a random value, so the parsers get past
//! the TOML syntax into the range checks.

use std::path::Path;

use proptest::prelude::*;
use pursuit_core::scenario::Scenario;
use pursuit_interface::ServiceNames;
use pursuit_rt::config::{CpuChoice, RtSettings};
use pursuitd::config::{DaemonConfig, Overrides, Settings};
use sim_plant::PlantConfig;

const DAEMON: &str = include_str!("../config/daemon.toml");
const PLANT: &str = include_str!("../config/plant.toml");
const SCENARIO: &str = include_str!("../config/scenarios/fig12.toml");

fn within(what: &str, v: f64, lo: f64, hi: f64) {
    assert!(
        v.is_finite() && (lo..=hi).contains(&v),
        "accepted {what} = {v}, outside [{lo}, {hi}]"
    );
}

fn cpus_ok(what: &str, c: &CpuChoice) {
    if let CpuChoice::List(l) = c {
        assert!(
            !l.is_empty() && l.iter().all(|&c| c <= 1023),
            "accepted {what} = {l:?}"
        );
    }
}

/// `[rt]` (config/daemon.toml, config/plant.toml): priority 1..=99, slack
/// 1..=10000000 ns, CPU lists non-empty and <= 1023.
fn rt_ok(mlock_fifo_slack: (Option<i32>, Option<u64>), cpus: &CpuChoice, process: &CpuChoice) {
    let (fifo, slack) = mlock_fifo_slack;
    if let Some(p) = fifo {
        within("rt.fifo_priority", f64::from(p), 1.0, 99.0);
    }
    if let Some(ns) = slack {
        within("rt.timer_slack_ns", ns as f64, 1.0, 1e7);
    }
    cpus_ok("rt.cpus", cpus);
    cpus_ok("rt.process_cpus", process);
}

/// config/daemon.toml's ranges.
fn daemon_in_range(s: &Settings) {
    assert!(
        ServiceNames::new(&s.prefix).is_ok(),
        "accepted prefix {:?}",
        s.prefix
    );
    within("rate_hz", s.rate_hz, 100.0, 10_000.0);
    within("planner_rate_hz", s.planner_rate_hz, 1.0, 1000.0);
    within("status_rate_hz", s.status_rate_hz, 1.0, 100.0);
    within(
        "plant_timeout_ms",
        s.plant_timeout_ns as f64 / 1e6,
        0.5,
        10_000.0,
    );
    within(
        "observation_stale_ms",
        s.observation_stale_ns as f64 / 1e6,
        10.0,
        60_000.0,
    );
    rt_ok(
        (s.rt.fifo_priority, s.rt.timer_slack_ns),
        &s.cpus,
        &s.process_cpus,
    );
    assert_eq!(s.rt.cpus, None, "the control CPUs are resolved at start-up");
}

/// config/plant.toml's ranges.
fn plant_in_range(c: &PlantConfig) {
    assert!(
        ServiceNames::new(&c.prefix).is_ok(),
        "accepted prefix {:?}",
        c.prefix
    );
    let a = &c.arm;
    within("arm.rate_hz", a.rate_hz, 100.0, 10_000.0);
    within("arm.watchdog_ms", a.watchdog_ms, 1.0, 1000.0);
    assert!(
        a.watchdog_ms >= 2.0 * 1000.0 / a.rate_hz,
        "accepted a watchdog of {} ms, under two periods at {} Hz",
        a.watchdog_ms,
        a.rate_hz
    );
    within(
        "arm.lag_time_constant_ms",
        a.lag_time_constant_ms,
        0.0,
        1000.0,
    );
    within("arm.transport_delay_ms", a.transport_delay_ms, 0.0, 200.0);
    if let Some(r) = c.scene.rate_hz {
        within("scene.rate_hz", r, 1.0, 1000.0);
    }
    let rt: RtSettings = c.rt_settings();
    rt_ok(
        (rt.fifo_priority, rt.timer_slack_ns),
        &rt.cpus,
        &rt.process_cpus,
    );
    if let Some(f) = &c.iceoryx2_config {
        assert!(
            !f.as_os_str().is_empty(),
            "accepted an empty iceoryx2_config"
        );
    }
}

/// config/scenarios/README.md's ranges (the keys whose meaning is settled).
fn scenario_in_range(s: &Scenario) {
    within("duration_s", s.duration_s, 0.01, 3600.0);
    let a = &s.arm;
    let n = a.lengths_mm.len();
    assert!((3..=12).contains(&n), "accepted {n} links");
    for l in &a.lengths_mm {
        assert!(l.is_finite() && *l > 0.0, "accepted a link of {l} mm");
    }
    assert_eq!(a.initial_rad.len(), n, "one initial angle per link");
    within(
        "arm.joint_min_rad",
        a.joint_min_rad,
        -std::f64::consts::PI,
        0.0,
    );
    within(
        "arm.joint_max_rad",
        a.joint_max_rad,
        0.0,
        std::f64::consts::PI,
    );
    for q in &a.initial_rad {
        within("arm.initial_rad", *q, a.joint_min_rad, a.joint_max_rad);
    }
    within("arm.max_velocity_rad_s", a.max_velocity_rad_s, 1e-3, 100.0);
    assert!(
        s.obstacles.len() <= pursuit_core::MAX_OBSTACLES,
        "accepted {} obstacles",
        s.obstacles.len()
    );
    for o in &s.obstacles {
        within("obstacles.radius_mm", o.radius_mm, 0.1, 1000.0);
    }
    within("sensor.rate_hz", s.sensor.rate_hz, 1.0, 1000.0);
    within("sensor.noise_mm", s.sensor.noise_mm, 0.0, 100.0);
    within("sensor.noise_rad", s.sensor.noise_rad, 0.0, 1.0);
    within("planner.observe_s", s.planner.observe_s, 0.1, 60.0);
    within(
        "planner.history_points",
        s.planner.history_points as f64,
        5.0,
        512.0,
    );
    within(
        "planner.predicted_points",
        s.planner.predicted_points as f64,
        1.0,
        512.0,
    );
    within("grasp.position_mm", s.grasp.position_mm, 1e-3, 100.0);
    within("grasp.attitude_rad", s.grasp.attitude_rad, 1e-5, 1.0);
}

fn all_parsers(text: &str) {
    if let Ok(c) = DaemonConfig::from_toml(text, Path::new("fuzz.toml"))
        && let Ok(s) = c.settings(Some(Path::new("fuzz.toml")), &Overrides::default())
    {
        daemon_in_range(&s);
    }
    if let Ok(c) = PlantConfig::from_toml(text, "fuzz.toml") {
        plant_in_range(&c);
    }
    if let Ok(s) = Scenario::from_toml(text) {
        scenario_in_range(&s);
        // A parsed scenario must also build its derived parts without panicking.
        let _ = s.sim_config(0.001);
    }
}

/// A valid file with the value of its `line`-th `key = value` line replaced.
fn spliced(base: &str, line: usize, value: &str) -> String {
    let lines: Vec<&str> = base.lines().collect();
    let keyed: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let l = lines[i].trim_start();
            !l.starts_with('#') && l.contains('=')
        })
        .collect();
    let mut out: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
    if let Some(&i) = keyed.get(line % keyed.len().max(1)) {
        let key = lines[i].split('=').next().unwrap_or("").trim_end();
        out[i] = format!("{key} = {value}");
    }
    out.join("\n")
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:?}")),
        any::<i64>().prop_map(|x| x.to_string()),
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("1e400".to_owned()),
        Just("\"\"".to_owned()),
        Just("[]".to_owned()),
        Just("{}".to_owned()),
        Just("[1e308, -1e308, 0]".to_owned()),
        Just("true".to_owned()),
        "[ -~]{0,20}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        all_parsers(&text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        all_parsers(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn valid_files_with_one_value_spoiled_never_panic(line in 0usize..64, v in value()) {
        all_parsers(&spliced(DAEMON, line, &v));
        all_parsers(&spliced(PLANT, line, &v));
        all_parsers(&spliced(SCENARIO, line, &v));
    }

    #[test]
    fn truncated_valid_files_never_panic(cut in 0usize..2000) {
        for base in [DAEMON, PLANT, SCENARIO] {
            let mut end = cut.min(base.len());
            while !base.is_char_boundary(end) {
                end -= 1;
            }
            all_parsers(&base[..end]);
        }
    }
}

#[test]
fn the_shipped_files_parse() {
    // The generators above start from these: they must be valid, or the spliced
    // cases never reach the range checks.
    let d = DaemonConfig::from_toml(DAEMON, Path::new("config/daemon.toml")).expect("daemon.toml");
    let s = d
        .settings(Some(Path::new("config/daemon.toml")), &Overrides::default())
        .expect("daemon.toml ranges");
    daemon_in_range(&s);
    plant_in_range(&PlantConfig::from_toml(PLANT, "config/plant.toml").expect("plant.toml"));
    scenario_in_range(&Scenario::from_toml(SCENARIO).expect("fig12.toml"));
}
