//! Shared by the record / replay / view system tests: the Python venv with the
//! outside readers (`tests/py/requirements.txt`), waiting for an observer's ready
//! line, and reading a recording back with `pursuit-record`'s reader.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use pursuit_interface::{DaemonStatus, Message, Observation};
use pursuit_record::reader::{self, Item, ReadError};

/// How to make the venv (what `.ci/run` does).
pub const VENV_HINT: &str = "python3 -m venv .venv-plant && .venv-plant/bin/pip install -r plants/python/requirements.txt -r tests/py/requirements.txt";

/// The venv's Python when it exists and imports `modules`; `None` (the test skips,
/// saying so) when not, except under `CI=true`, where that fails the test.
pub fn python(modules: &[&str]) -> Option<PathBuf> {
    let py = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".venv-plant/bin/python");
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    if !py.exists() {
        assert!(
            !ci,
            "CI=true but {} is missing: .ci/run must create it ({VENV_HINT})",
            py.display()
        );
        eprintln!(
            "SKIPPED: {} not found; create it with `{VENV_HINT}`",
            py.display()
        );
        return None;
    }
    let import = format!("import {}", modules.join(", "));
    let ok = Command::new(&py)
        .args(["-c", &import])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            !ci,
            "CI=true but {} cannot `{import}`: .ci/run must install tests/py/requirements.txt ({VENV_HINT})",
            py.display()
        );
        eprintln!(
            "SKIPPED: {} cannot `{import}`; install with `{VENV_HINT}`",
            py.display()
        );
        return None;
    }
    Some(py)
}

/// Runs `tests/py/<script>` with `args`; its stdout as JSON.
pub fn run_python(py: &Path, script: &str, args: &[&str]) -> serde_json::Value {
    let out = Command::new(py)
        .arg(Path::new("tests/py").join(script))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("run {script}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{script} failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("{script} printed no JSON ({e}): {stdout}"))
}

/// Waits up to `timeout` for a line of `log` starting with `start`; returns it.
pub fn wait_line(log: &Path, start: &str, timeout: Duration) -> String {
    let t0 = Instant::now();
    loop {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        if let Some(l) = text.lines().find(|l| l.starts_with(start)) {
            return l.to_owned();
        }
        assert!(
            t0.elapsed() < timeout,
            "no line starting with {start:?} in {} within {timeout:?}:\n{text}",
            log.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The daemon's view of a run, read back from its recording.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    /// Publish time (= stamp) of the first observation, ns.
    pub first_observation_ns: Option<u64>,
    /// Stamp of the first status in phase `grasped`, ns.
    pub grasp_status_ns: Option<u64>,
    /// The path that status reported.
    pub grasp_path: Option<u32>,
    /// Messages per MCAP topic.
    pub messages: std::collections::BTreeMap<String, u64>,
    /// Joint-command sequence numbers, in file order.
    pub command_sequences: Vec<u64>,
}

impl Timeline {
    /// Time from the first observation to the daemon's grasp, s.
    pub fn grasp_after_first_observation_s(&self) -> Option<f64> {
        Some((self.grasp_status_ns? as f64 - self.first_observation_ns? as f64) / 1e9)
    }
}

/// Reads `path` with `pursuit-record`'s reader.
pub fn timeline(path: &Path) -> Result<Timeline, ReadError> {
    let mut topics = std::collections::BTreeMap::new();
    let mut t = Timeline::default();
    reader::read::<ReadError>(path, |_, item| {
        match item {
            Item::Channel { id, topic, .. } => {
                topics.insert(id, topic.to_owned());
            }
            Item::Message {
                channel_id,
                publish_time,
                data,
                ..
            } => {
                let topic = topics.get(&channel_id).cloned().unwrap_or_default();
                *t.messages.entry(topic.clone()).or_default() += 1;
                match topic.as_str() {
                    "/observation" if Observation::from_bytes(data).is_some() => {
                        t.first_observation_ns.get_or_insert(publish_time);
                    }
                    "/status" => {
                        if let Some(s) = DaemonStatus::from_bytes(data)
                            && s.phase == pursuit_interface::Phase::Grasped as u32
                            && t.grasp_status_ns.is_none()
                        {
                            t.grasp_status_ns = Some(s.header.stamp_ns);
                            t.grasp_path = Some(s.path);
                        }
                    }
                    "/joint_command" => {
                        if let Some(c) = pursuit_interface::JointCommand::from_bytes(data) {
                            t.command_sequences.push(c.header.sequence);
                        }
                    }
                    _ => {}
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    Ok(t)
}

/// A counter of the daemon's `stats/counters.csv`.
pub fn daemon_counter(stats_dir: &Path, name: &str) -> u64 {
    let path = stats_dir.join("counters.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{name},")))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("{}: no counter {name}:\n{text}", path.display()))
}
