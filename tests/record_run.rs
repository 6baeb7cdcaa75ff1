//! `pursuit run` records `run.mcap` (issue 13): the joint-command channel holds every
//! command the daemon sent (its own count: the ticks that published a command,
//! `stats/counters.csv` `flag_bit_7`, plus the final hold), in sequence, none lost;
//! every channel carries its schema; and a reader we did not write, the `mcap`
//! package from PyPI with `mcap-ros1-support`, reads and decodes it
//! (`tests/py/read_recording.py`).

mod common;
mod observe;

use std::path::PathBuf;
use std::time::Duration;

/// `TICK_COMMAND` is bit 7 of the daemon's tick flags (`pursuitd::control`).
const COMMAND_FLAG_COUNTER: &str = "flag_bit_7";

/// `pursuit run --json` on the default scenario for `duration` s under its own
/// prefix (`tag`), with `extra` arguments; returns the prefix, the temporary
/// directory, the run directory and the summary. Panics if the run fails.
fn run_json(
    tag: &str,
    duration: &str,
    extra: &[&str],
) -> (String, PathBuf, PathBuf, serde_json::Value) {
    let prefix = common::prefix(tag);
    let dir = common::temp_dir(tag);
    let run = dir.join("run");
    let run_s = run.display().to_string();
    let mut args = vec![
        "run",
        "--prefix",
        &prefix,
        "--duration",
        duration,
        "--out",
        &run_s,
        "--json",
    ];
    args.extend_from_slice(extra);
    let (status, stdout, stderr) = common::pursuit(&args);
    assert!(status.success(), "pursuit run failed: {stderr}\n{stdout}");
    let summary = serde_json::from_str(&stdout).expect("summary json");
    (prefix, dir, run, summary)
}

#[test]
fn a_ten_second_run_records_every_command_readable_by_the_mcap_package() {
    let (prefix, dir, run, summary) = run_json("rec", "10", &[]);
    let rec = &summary["recording"];
    assert_eq!(rec["complete"], true, "{summary:#}");
    assert_eq!(rec["lost"], 0, "{summary:#}");
    let file = run.join("run.mcap");
    assert!(file.exists(), "{}", file.display());

    // The daemon's own count of the commands it published.
    let stats = run.join("stats");
    assert_eq!(observe::daemon_counter(&stats, "dropped_tick_records"), 0);
    let sent = observe::daemon_counter(&stats, COMMAND_FLAG_COUNTER) + 1;
    assert!(sent > 5000, "the daemon sent only {sent} commands");

    // Read back in Rust: every command, in order, from 1.
    let t = observe::timeline(&file).expect("readable");
    assert_eq!(
        t.command_sequences.len() as u64,
        sent,
        "commands recorded vs sent"
    );
    assert!(
        t.command_sequences.iter().copied().eq(1..=sent),
        "sequences not 1..={sent}"
    );

    // Read back by the mcap package.
    let Some(py) = observe::python(&["mcap", "mcap_ros1"]) else {
        return;
    };
    let file_s = file.display().to_string();
    let v = observe::run_python(&py, "read_recording.py", &[&file_s]);
    let channels = v["channels"].as_object().expect("channels");
    let expected = [
        ("/joint_state", "pursuit/JointState", "ros1msg", "ros1"),
        ("/joint_command", "pursuit/JointCommand", "ros1msg", "ros1"),
        ("/observation", "pursuit/Observation", "ros1msg", "ros1"),
        ("/ground_truth", "pursuit/GroundTruth", "ros1msg", "ros1"),
        ("/status", "pursuit/DaemonStatus", "ros1msg", "ros1"),
        ("/control", "pursuit/ControlRequest", "ros1msg", "ros1"),
        (
            "/plant_description",
            "pursuit/PlantDescription",
            "ros1msg",
            "ros1",
        ),
        ("/scene", "foxglove.SceneUpdate", "protobuf", "protobuf"),
        ("/errors", "pursuit.Errors", "jsonschema", "json"),
    ];
    assert_eq!(channels.len(), expected.len(), "{v:#}");
    for (topic, schema, schema_encoding, encoding) in expected {
        let c = &channels[topic];
        assert_eq!(c["schema_name"], schema, "{topic}: {c:#}");
        assert_eq!(c["schema_encoding"], schema_encoding, "{topic}: {c:#}");
        assert_eq!(c["message_encoding"], encoding, "{topic}: {c:#}");
        assert!(
            c["schema_bytes"].as_u64().unwrap_or(0) > 50,
            "{topic}: {c:#}"
        );
    }
    for topic in [
        "/joint_state",
        "/joint_command",
        "/observation",
        "/ground_truth",
        "/status",
        "/scene",
        "/errors",
    ] {
        assert!(
            channels[topic]["messages"].as_u64().unwrap_or(0) > 0,
            "{topic} empty: {v:#}"
        );
    }
    // The decoder built the types from our ros1msg text and decoded every command.
    let jc = &v["joint_command"];
    assert_eq!(jc["count"], sent, "{jc}");
    assert_eq!(
        (jc["first"].as_u64(), jc["last"].as_u64()),
        (Some(1), Some(sent)),
        "{jc}"
    );
    assert_eq!(jc["gaps"], 0, "{jc}");
    assert_eq!(channels["/joint_command"]["messages"], sent);
    for topic in [
        "/joint_state",
        "/observation",
        "/ground_truth",
        "/status",
        "/plant_description",
    ] {
        let d = &v["decoded"][topic];
        assert_eq!(
            d["protocol_version"],
            pursuit_interface::PROTOCOL_VERSION,
            "{topic}: {d}"
        );
        assert_eq!(
            d["stamp_ns"], d["publish_time"],
            "{topic}: publish time is the stamp"
        );
    }
    // The scene's advertised rate, and about that many updates over the run.
    let rate: f64 = channels["/scene"]["metadata"]["rate_hz"]
        .as_str()
        .and_then(|s| s.parse().ok())
        .expect("rate_hz");
    let scenes = channels["/scene"]["messages"].as_u64().unwrap_or(0) as f64;
    let elapsed = v["metadata"]["pursuit.losses"]["elapsed_s"]
        .as_str()
        .and_then(|s| s.parse::<f64>().ok())
        .expect("elapsed_s");
    assert!(
        scenes >= 0.8 * rate * (elapsed - 1.0),
        "{scenes} scene updates in {elapsed} s at {rate} Hz"
    );
    let errors = &v["errors"];
    assert!(
        errors["with_position_error"].as_u64().unwrap_or(0) * 10
            >= errors["messages"].as_u64().unwrap_or(0) * 9,
        "errors messages without a position error: {errors}"
    );
    assert_eq!(errors["last"]["source"], "ground_truth", "{errors}");
    let losses = &v["metadata"]["pursuit.losses"];
    assert_eq!(losses["lost"], "0", "{losses}");
    assert_eq!(
        losses["joint_command.received"],
        sent.to_string(),
        "{losses}"
    );
    assert_eq!(v["metadata"]["pursuit.session"]["prefix"], prefix.as_str());

    std::thread::sleep(Duration::from_millis(100));
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_record_leaves_no_recording() {
    let (prefix, dir, run, summary) = run_json("norec", "1", &["--no-record"]);
    assert!(summary.get("recording").is_none(), "{summary:#}");
    assert!(!run.join("run.mcap").exists());
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
