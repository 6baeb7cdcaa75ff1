//! Each bad config stops start-up with a non-zero exit and a message naming the file,
//! the key and the reason (issue 4), before any shared memory is touched.

mod common;

use std::path::Path;
use std::process::Command;

use common::TestPrefix;

/// Runs pursuitd with `--config path`; returns (success, stderr).
fn run_with(p: &TestPrefix, path: &Path) -> (bool, String) {
    let path = path.to_str().expect("utf-8 path");
    let (ok, err, _) = run_args(p, &["--config", path]);
    (ok, err)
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

/// Runs pursuitd with `args` under `p`'s prefix; returns (success, stderr, elapsed).
fn run_args(p: &TestPrefix, args: &[&str]) -> (bool, String, std::time::Duration) {
    let t0 = std::time::Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_pursuitd"))
        .args(["--prefix", &p.prefix, "--duration", "0.2"])
        .args(args)
        .output()
        .expect("run pursuitd");
    assert!(
        p.shm_files().is_empty(),
        "no shared memory on a refused start"
    );
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        t0.elapsed(),
    )
}

/// Issue 12 (6): a `--stats-dir` that cannot be written was found only at exit, and
/// the run's statistics were lost. Now the start is refused, naming the directory.
/// A directory under a regular file cannot be created even by root (CI runs as root,
/// so file permissions would not do).
#[test]
fn unwritable_stats_dir_is_refused_at_start() {
    let p = TestPrefix::new(105);
    let file = p.dir.join("a-file");
    std::fs::write(&file, "not a directory").expect("write");
    let dir = file.join("stats");
    let dir_text = dir.display().to_string();
    let (ok, err, took) = run_args(&p, &["--stats-dir", &dir_text]);
    assert!(!ok, "started with an unwritable --stats-dir: {err}");
    assert!(err.contains(&dir_text), "names the directory: {err}");
    assert!(
        err.contains("statistics directory"),
        "says what it is: {err}"
    );
    assert!(!err.contains("running"), "refused before running: {err}");
    assert!(
        took < std::time::Duration::from_secs(5),
        "at start: {took:?}"
    );
}

/// Issue 12 (6): `--rate -5` (with a space) was taken for an unknown flag `-5`, so
/// clap said "unexpected argument" instead of the range error.
#[test]
fn negative_rate_with_a_space_gets_the_range_error() {
    let p = TestPrefix::new(106);
    let (ok, err, _) = run_args(&p, &["--rate", "-5"]);
    assert!(!ok, "started at -5 Hz: {err}");
    assert!(!err.contains("unexpected argument"), "{err}");
    assert!(err.contains("--rate"), "names the flag: {err}");
    assert!(
        err.contains("outside 100..=10000"),
        "gives the range: {err}"
    );
}
