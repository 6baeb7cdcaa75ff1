//! `pursuit view` speaks the Foxglove WebSocket protocol (issue 13): a client we did
//! not write against our code (`tests/py/foxglove_client.py`, the `websockets`
//! package, protocol `foxglove.sdk.v1`) connects, finds the scene channel advertised
//! as `foxglove.SceneUpdate` with its rate in the channel metadata, subscribes, and
//! receives updates at that rate (within 20 %) while `sim-plant` publishes.

mod common;
mod observe;

use std::time::Duration;

use common::Proc;

#[test]
fn a_foxglove_client_receives_the_scene_at_the_advertised_rate() {
    let Some(py) = observe::python(&["websockets"]) else {
        return;
    };
    let prefix = common::prefix("view");
    let dir = common::temp_dir("view");
    let mut plant = Proc::start(
        "sim-plant",
        &["--prefix", &prefix, "--duration", "30"],
        &dir.join("sim-plant.log"),
    );
    let log = dir.join("view.log");
    let mut viewer = Proc::start(
        "pursuit",
        &["view", "--prefix", &prefix, "--port", "0"],
        &log,
    );
    let line = observe::wait_line(&log, "pursuit view: serving", Duration::from_secs(15));
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("ws://"))
        .unwrap_or_else(|| panic!("no ws:// address in {line:?}"))
        .to_owned();
    let v = observe::run_python(
        &py,
        "foxglove_client.py",
        &["--url", &url, "--topic", "/scene", "--seconds", "4"],
    );
    assert!(v.get("error").is_none(), "{v:#}");
    assert_eq!(v["subprotocol"], "foxglove.sdk.v1", "{v:#}");
    assert_eq!(v["server_info"]["name"], "pursuit", "{v:#}");
    let ch = &v["channel"];
    assert_eq!(ch["schema_name"], "foxglove.SceneUpdate", "{v:#}");
    assert_eq!(ch["encoding"], "protobuf", "{v:#}");
    let advertised: f64 = ch["metadata"]["rate_hz"]
        .as_str()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no rate_hz in the advertisement: {v:#}"));
    let rate = v["rate_hz"].as_f64().expect("rate");
    assert!(
        (rate - advertised).abs() <= 0.2 * advertised,
        "received {rate:.1} Hz, advertised {advertised} Hz: {v:#}"
    );
    assert!(
        v["messages"].as_u64().unwrap_or(0) as f64 >= 3.0 * advertised,
        "{v:#}"
    );
    assert!(v["min_payload_bytes"].as_u64().unwrap_or(0) > 100, "{v:#}");
    assert_eq!(v["log_times_increasing"], true, "{v:#}");
    let topics: Vec<&str> = v["topics"]
        .as_array()
        .map(|a| a.iter().filter_map(|t| t.as_str()).collect())
        .unwrap_or_default();
    assert!(topics.contains(&"/errors"), "{v:#}");

    assert!(
        viewer.stop(Duration::from_secs(5)).success(),
        "pursuit view exit"
    );
    assert!(
        plant.stop(Duration::from_secs(5)).success(),
        "sim-plant exit"
    );
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(text.contains("with a client subscribed"), "{text}");
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_port_in_use_is_a_clear_error() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = listener.local_addr().expect("addr").port().to_string();
    let prefix = common::prefix("viewport");
    let (status, _out, err) = common::pursuit(&[
        "view",
        "--prefix",
        &prefix,
        "--port",
        &port,
        "--duration",
        "2",
    ]);
    assert!(!status.success(), "a second server on port {port} started");
    assert!(err.contains(&format!("127.0.0.1:{port}")), "{err}");
    common::remove_shm(&prefix);
}
