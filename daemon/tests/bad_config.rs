//! Each bad config stops start-up with a non-zero exit and a message naming the file,
//! the key and the reason (issue 4), before any shared memory is touched.

mod common;

use std::path::Path;
use std::process::Command;

use common::TestPrefix;

/// Runs pursuitd with `--config path`; returns (success, stderr).
fn run_with(p: &TestPrefix, path: &Path) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pursuitd"))
        .arg("--config")
        .arg(path)
        .arg("--prefix")
        .arg(&p.prefix)
        .arg("--duration")
        .arg("0.2")
        .output()
        .expect("run pursuitd");
    assert!(
        p.shm_files().is_empty(),
        "no shared memory on a refused start"
    );
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn refused(n: u32, text: &str, key: &str, reason: &str) {
    let p = TestPrefix::new(n);
    let path = p.dir.join("daemon.toml");
    std::fs::write(&path, text).expect("write config");
    let (ok, err) = run_with(&p, &path);
    assert!(!ok, "started with {text:?}: {err}");
    let file = path.display().to_string();
    assert!(err.contains(&file), "names the file {file}: {err}");
    assert!(
        err.contains(&format!("`{key}`")),
        "names the key {key}: {err}"
    );
    assert!(err.contains(reason), "gives the reason {reason:?}: {err}");
}

#[test]
fn unknown_key_is_refused() {
    refused(
        101,
        "rate_hz = 1000\n[rt]\nmlock = true\npriority = 3\n",
        "rt.priority",
        "unknown field",
    );
}

#[test]
fn wrong_type_is_refused() {
    refused(
        102,
        "plant_timeout_ms = \"five\"\n",
        "plant_timeout_ms",
        "invalid type",
    );
}

#[test]
fn out_of_range_value_is_refused() {
    refused(103, "rate_hz = 20000\n", "rate_hz", "outside 100..=10000");
}

#[test]
fn missing_file_is_refused() {
    let p = TestPrefix::new(104);
    let path = p.dir.join("no-such-daemon.toml");
    let (ok, err) = run_with(&p, &path);
    assert!(!ok, "started without its config file: {err}");
    assert!(
        err.contains(&path.display().to_string()),
        "names the file: {err}"
    );
    assert!(err.contains("cannot read"), "gives the reason: {err}");
}
