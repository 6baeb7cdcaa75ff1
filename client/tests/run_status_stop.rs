//! `pursuit status`, `pursuit stop` and `pursuit run` against fake peers (a daemon,
//! a scene and a plant played by this test under a prefix of its own) and fake
//! children (shell scripts standing in for `pursuitd` and `sim-plant`).

mod common;

use std::path::Path;

use common::*;
use pursuit_client::operations::stop::pid_alive;
use pursuit_interface::{DaemonStatus, Phase};

fn json(o: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "not one JSON object ({e}): stdout {} stderr {}",
            stdout(o),
            stderr(o)
        )
    })
}

#[test]
fn status_without_a_daemon_fails_naming_the_service() {
    let p = Prefix::new();
    let out = pursuit(&["status", "--prefix", &p.name]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains(&format!(
            "no pursuitd status on service {}/status within 1 s",
            p.name
        )),
        "{err}"
    );
    // Issue 12 (6): it left the prefix's `…global_mgmt` file behind.
    assert_eq!(
        pursuit_interface::transport::shm_files(&p.names),
        Vec::<String>::new(),
        "no file of the prefix left in /dev/shm"
    );
}

#[test]
fn status_json_and_text_show_phase_connections_and_counters_of_a_fake_daemon() {
    let p = Prefix::new();
    let daemon = fake_daemon(&p.names, false, |_| status_template());
    let out = pursuit(&["status", "--json", "--prefix", &p.name]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["phase"], "tracking");
    assert_eq!(v["plant_connected"], true);
    assert_eq!(v["scene_connected"], true);
    assert_eq!(v["path"], "C2");
    assert_eq!(v["pid"], std::process::id());
    let c = &v["counters"];
    assert_eq!(c["ticks"], 4242);
    assert_eq!(c["missed_deadlines"], 3);
    assert_eq!(c["plant_losses"], 1);
    assert_eq!(c["rejected"]["not_finite"], 5);
    assert_eq!(c["rejected"]["stamp_too_old"], 2);
    assert_eq!(c["rejected"]["protocol_version"], 0);
    // Slot 1 (tick_compute): p99 = 2 * 2000 ns.
    assert_eq!(v["latency_us"]["tick_compute"]["p99"], 4.0);
    assert_eq!(v["rt"]["fifo"], false);
    assert!(v["ground_truth"].is_null(), "no scene published");

    let out = pursuit(&["status", "--prefix", &p.name]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for want in [
        "phase tracking",
        "plant connected: yes",
        "path: C2",
        "missed deadlines 3",
        "not_finite 5, stamp_too_old 2",
        "observation_to_command",
    ] {
        assert!(text.contains(want), "missing {want:?} in\n{text}");
    }
    assert!(daemon.finish().published > 0);
}

#[test]
fn status_refuses_a_status_with_an_unknown_phase() {
    let p = Prefix::new();
    let _daemon = fake_daemon(&p.names, false, |_| DaemonStatus {
        phase: 9,
        ..status_template()
    });
    let out = pursuit(&["status", "--prefix", &p.name]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("no pursuitd status"), "{err}");
    assert!(
        err.contains("status refused"),
        "the refusal is named: {err}"
    );
}

#[test]
fn stop_sends_stop_and_waits_until_the_status_stops() {
    let p = Prefix::new();
    let daemon = fake_daemon(&p.names, true, |_| status_template());
    let out = pursuit(&["stop", "--prefix", &p.name, "--timeout", "5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    // The fake runs inside this (living) process, so it is the status that stops.
    assert!(
        text.contains(&format!(
            "pursuitd (pid {}) on {}/status stopped publishing status",
            std::process::id(),
            p.name
        )),
        "{text}"
    );
    assert!(daemon.finish().stop_requests >= 1);
}

#[test]
fn stop_gives_up_on_a_daemon_that_ignores_it() {
    let p = Prefix::new();
    let daemon = fake_daemon(&p.names, false, |_| status_template());
    let out = pursuit(&["stop", "--prefix", &p.name, "--timeout", "1.5"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("still running 1.5 s after the stop request"),
        "{err}"
    );
    assert!(daemon.finish().stop_requests >= 1, "the request was sent");
}

#[test]
fn stop_without_a_daemon_fails() {
    let p = Prefix::new();
    let out = pursuit(&["stop", "--prefix", &p.name]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("nothing to stop"), "{err}");
    assert!(err.contains(&format!("{}/status", p.name)), "{err}");
    // Issue 12 (6): it left the prefix's `…global_mgmt` file behind.
    assert_eq!(
        pursuit_interface::transport::shm_files(&p.names),
        Vec::<String>::new(),
        "no file of the prefix left in /dev/shm"
    );
}

/// Issue 12 (6): `pursuit run --rate 1e9` started pursuitd and sim-plant, and only
/// the daemon refused the rate. Now the rate is checked against the daemon's range
/// first, and nothing starts; `--rate -5` (with a space) gets the same range error,
/// not clap's "unexpected argument".
#[test]
fn run_refuses_a_rate_out_of_range_before_starting_anything() {
    let p = Prefix::new();
    let bins = temp_dir("rate-bins");
    let daemon = fake_child(&bins, "pursuitd", false);
    let _plant = fake_child(&bins, "sim-plant", false);
    let out_dir = temp_dir("rate-out");
    for rate in ["1e9", "-5"] {
        let out = pursuit_env(
            &[
                "run",
                "--prefix",
                &p.name,
                "--rate",
                rate,
                "--out",
                out_dir.to_str().expect("utf-8"),
            ],
            &[("PURSUIT_BIN_DIR", &bins)],
        );
        assert!(!out.status.success(), "ran at {rate} Hz");
        let err = stderr(&out);
        assert!(!err.contains("unexpected argument"), "{err}");
        assert!(err.contains("--rate"), "names the flag: {err}");
        assert!(
            err.contains("outside 100..=10000 Hz"),
            "gives the range: {err}"
        );
        let marker = daemon.with_extension("args");
        assert!(
            !marker.exists(),
            "{} was started at {rate} Hz",
            daemon.display()
        );
        assert!(
            !bins.join("sim-plant.args").exists(),
            "sim-plant was started at {rate} Hz"
        );
    }
    let _ = std::fs::remove_dir_all(bins);
    let _ = std::fs::remove_dir_all(out_dir);
}

#[test]
fn run_with_an_unknown_scenario_lists_the_builtin_names() {
    let out = pursuit(&["run", "--scenario", "no-such-scenario", "--attach"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("no scenario named \"no-such-scenario\""),
        "{err}"
    );
    for name in pursuit_core::scenario::builtin::names() {
        assert!(err.contains(name), "{name} missing from {err}");
    }
}

#[test]
fn run_attach_with_nothing_running_fails_clearly() {
    let p = Prefix::new();
    let out_dir = temp_dir("attach-none");
    let out = pursuit(&[
        "run",
        "--attach",
        "--prefix",
        &p.name,
        "--out",
        out_dir.to_str().expect("utf-8"),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("--attach: nothing to attach to"), "{err}");
    assert!(
        err.contains(&format!("no pursuitd status on service {}/status", p.name)),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(out_dir);
}

#[test]
fn run_without_the_binaries_says_how_to_build_them() {
    let p = Prefix::new();
    let bins = temp_dir("no-bins");
    let out = pursuit_env(
        &["run", "--prefix", &p.name, "--duration", "1"],
        &[("PURSUIT_BIN_DIR", &bins)],
    );
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("pursuitd not found"), "{err}");
    assert!(
        err.contains(&bins.join("pursuitd").display().to_string()),
        "{err}"
    );
    assert!(err.contains("cargo build --release --workspace"), "{err}");
    let _ = std::fs::remove_dir_all(bins);
}

fn check_run_dir(dir: &Path, v: &serde_json::Value) {
    for f in [
        "summary.json",
        "trajectory.csv",
        "path.svg",
        "errors.svg",
        "latency.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing in {}", dir.display());
        assert!(
            v["files"].as_array().expect("files").iter().any(|x| x == f),
            "{f} not listed"
        );
    }
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("read"))
            .expect("summary.json parses");
    assert_eq!(&on_disk, v, "summary.json is what --json printed");
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).expect("csv");
    let mut lines = csv.lines();
    let header = lines.next().expect("header");
    assert!(header.starts_with("t_s,phase,path,q1_rad"), "{header}");
    let cols = header.split(',').count();
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() > 20, "{} rows", rows.len());
    for r in &rows {
        assert_eq!(r.split(',').count(), cols, "{r}");
    }
    let svg = std::fs::read_to_string(dir.join("path.svg")).expect("svg");
    assert!(svg.contains("end-effector") && svg.contains("obstacles at the start"));
}

#[test]
fn run_attach_follows_fake_peers_to_the_grasp_and_writes_the_run_directory() {
    let p = Prefix::new();
    let daemon = fake_daemon(&p.names, false, status_template_at);
    let scene = fake_scene(&p.names, Some(1.0));
    let dir = temp_dir("attach-run");
    let out = pursuit(&[
        "run",
        "--attach",
        "--json",
        "--prefix",
        &p.name,
        "--duration",
        "5",
        "--out",
        dir.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["scenario"], "fig12");
    assert_eq!(v["grasped"], true);
    assert_eq!(v["end"], "grasped");
    assert_eq!(v["t_grasp_s"], 1.0, "scene time of the grasp");
    assert_eq!(v["path"], "C2");
    assert_eq!(v["min_clearance_mm"], 11.5);
    assert_eq!(v["collisions"], 0);
    assert_eq!(v["rate_hz"], 1000.0);
    assert_eq!(v["ticks"], 4242);
    assert_eq!(v["missed_deadlines"], 3);
    for k in [
        "wake_latency_us",
        "tick_compute_us",
        "obs_to_cmd_us",
        "cmd_to_state_us",
    ] {
        for q in ["p50", "p99", "p999", "max"] {
            assert!(v[k][q].is_number(), "{k}.{q}");
        }
    }
    assert_eq!(v["obs_to_cmd_us"]["p99"], 10.0, "slot 4: 2 * 5000 ns");
    assert_eq!(v["pids"]["daemon"], std::process::id());
    assert_eq!(v["pids"]["plant"], std::process::id());
    assert_eq!(v["rt"]["pinned"], false);
    assert_eq!(v["attached"], true);
    assert!(v["stops"].as_array().expect("stops").is_empty());
    assert_eq!(
        v["run_dir"],
        dir.canonicalize().expect("dir").display().to_string()
    );
    check_run_dir(&dir, &v);
    drop(scene);
    drop(daemon);
    let _ = std::fs::remove_dir_all(dir);
}

/// Observing for the first 0.5 s, tracking after.
fn status_template_at(t: f64) -> DaemonStatus {
    let mut s = status_template();
    if t < 0.5 {
        s.phase = Phase::Observing as u32;
        s.path = 0;
    }
    s
}

#[test]
fn run_starts_the_children_passes_their_arguments_and_stops_them_with_sigint() {
    let p = Prefix::new();
    let bins = temp_dir("bins");
    fake_child(&bins, "pursuitd", false);
    fake_child(&bins, "sim-plant", false);
    // The test plays the peers the fake children cannot (they speak no iceoryx2).
    let daemon = fake_daemon(&p.names, false, status_template_at);
    let scene = fake_scene(&p.names, None);
    // The status only appears after the children start: run refuses a prefix where
    // a daemon already publishes. So start the fakes, then check that refusal first.
    std::thread::sleep(std::time::Duration::from_millis(300));
    let dir = temp_dir("run");
    let dir_s = dir.to_str().expect("utf-8");
    let out = pursuit_env(
        &["run", "--prefix", &p.name, "--out", dir_s],
        &[("PURSUIT_BIN_DIR", &bins)],
    );
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("already publishes on"),
        "{}",
        stderr(&out)
    );
    drop(daemon);
    drop(scene);
    std::thread::sleep(std::time::Duration::from_millis(600));

    // Now start the peers once `pursuit run` has started the children (the fake
    // daemon writes its arguments first thing).
    let name = p.name.clone();
    let names = p.names.clone();
    let marker = bins.join("pursuitd.args");
    let peers = std::thread::spawn(move || {
        let t0 = std::time::Instant::now();
        while !marker.exists() && t0.elapsed() < std::time::Duration::from_secs(20) {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        let d = fake_daemon(&names, false, status_template_at);
        let s = fake_scene(&names, None);
        (d, s)
    });
    let out = pursuit_env(
        &[
            "run",
            "--json",
            "--prefix",
            &name,
            "--duration",
            "1.5",
            "--rate",
            "500",
            "--out",
            dir_s,
        ],
        &[("PURSUIT_BIN_DIR", &bins)],
    );
    let (d, s) = peers.join().expect("peers");
    assert!(out.status.success(), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["grasped"], false);
    assert_eq!(v["end"], "duration");
    assert!(v["t_grasp_s"].is_null());
    assert_eq!(v["attached"], false);
    let stops = v["stops"].as_array().expect("stops");
    assert_eq!(stops.len(), 2);
    for (s, name) in stops.iter().zip(["pursuitd", "sim-plant"]) {
        assert_eq!(s["name"], name, "daemon stopped first");
        assert_eq!(s["how"], "sigint");
        assert_eq!(s["exit_code"], 0);
        let pid = u32::try_from(s["pid"].as_u64().expect("pid")).expect("pid fits");
        assert!(!pid_alive(pid), "{name} (pid {pid}) is gone");
    }
    assert_eq!(v["pids"]["daemon"], stops[0]["pid"]);
    assert_eq!(v["pids"]["plant"], stops[1]["pid"]);
    let stats = dir.canonicalize().expect("dir").join("stats");
    let args = std::fs::read_to_string(bins.join("pursuitd.args")).expect("daemon args");
    assert_eq!(
        args.trim(),
        format!(
            "--prefix {name} --scenario fig12 --rate 500 --stats-dir {} --duration 11.5",
            stats.display()
        )
    );
    let args = std::fs::read_to_string(bins.join("sim-plant.args")).expect("plant args");
    assert_eq!(
        args.trim(),
        format!("--prefix {name} --scenario fig12 --duration 11.5")
    );
    // The daemon's files (written on SIGINT into --stats-dir) are in the listing.
    assert!(
        v["files"]
            .as_array()
            .expect("files")
            .iter()
            .any(|f| f == "stats/tick_compute.hgrm"),
        "{}",
        v["files"]
    );
    // The daemon's summary.json stays in stats/ and is quoted, not overwritten.
    assert_eq!(v["daemon_summary"]["fake"], true, "{}", v["daemon_summary"]);
    let log = std::fs::read_to_string(dir.join("pursuitd.log")).expect("log");
    assert!(log.contains("fake pursuitd up") && log.contains("fake pursuitd stopping"));
    check_run_dir(&dir, &v);
    drop(s);
    drop(d);
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(bins);
}

#[test]
fn run_connect_timeout_quotes_the_child_logs_and_kills_a_child_that_ignores_sigint() {
    let p = Prefix::new();
    let bins = temp_dir("bins-timeout");
    fake_child(&bins, "pursuitd", false);
    fake_child(&bins, "sim-plant", true);
    let dir = temp_dir("run-timeout");
    let out = pursuit_env(
        &[
            "run",
            "--prefix",
            &p.name,
            "--connect-timeout",
            "1",
            "--stop-timeout",
            "0.5",
            "--out",
            dir.to_str().expect("utf-8"),
        ],
        &[("PURSUIT_BIN_DIR", &bins)],
    );
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("pursuitd and sim-plant did not connect within 1 s"),
        "{err}"
    );
    assert!(
        err.contains(&format!("no status on service {}/status", p.name)),
        "{err}"
    );
    assert!(err.contains("fake pursuitd up"), "daemon log tail: {err}");
    assert!(err.contains("fake sim-plant up"), "plant log tail: {err}");
    assert!(
        err.contains("sim-plant (pid") && err.contains("killed with SIGKILL"),
        "the last-resort kill is reported: {err}"
    );
    assert!(
        err.contains("pursuitd (pid") && err.contains("stopped on SIGINT"),
        "{err}"
    );
    // Both children are gone.
    std::thread::sleep(std::time::Duration::from_millis(100));
    let procs = std::process::Command::new("pgrep")
        .args(["-f", &bins.display().to_string()])
        .output()
        .expect("pgrep");
    assert!(
        String::from_utf8_lossy(&procs.stdout).trim().is_empty(),
        "children left: {}",
        String::from_utf8_lossy(&procs.stdout)
    );
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(bins);
}
