//! The observers `pursuit run` starts beside the daemon and the plant: `pursuit
//! record` into `run.mcap` (unless `--no-record`) and `pursuit view` (with `--view`).
//!
//! Each is this very executable in its own process (and process group), logging to
//! `record.log` / `view.log` in the run directory, pinned off the control CPU by
//! itself. They start before the daemon and the plant, so the recording holds the
//! whole run from the first message (and the recorder creates the services with
//! their full buffer room), and they stop after them, so it holds the daemon's final
//! hold command too. An observer that fails does not stop the run: its stop report
//! and log say why, in the summary.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use serde_json::{Value, json};

use crate::children::{Child, StopReport};
use crate::observe;

/// The recording's file name in the run directory.
pub const RECORDING_FILE: &str = "run.mcap";
/// How long an observer may take to report that it is ready.
pub const READY_TIMEOUT: Duration = Duration::from_secs(15);

/// The running observers.
#[derive(Debug, Default)]
pub struct Observers {
    recorder: Option<Child>,
    viewer: Option<(Child, u16)>,
    recording: Option<PathBuf>,
}

/// Waits until `child`'s log has a line starting with `ready`; fails, quoting the
/// log, when the child exits or [`READY_TIMEOUT`] passes.
fn wait_ready(child: &mut Child, ready: &str) -> Result<String> {
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(child.log()).unwrap_or_default();
        if let Some(line) = text.lines().find(|l| l.starts_with(ready)) {
            return Ok(line.to_owned());
        }
        if let Some(s) = child.exited()? {
            anyhow::bail!(
                "{} exited at start ({s})\n{}",
                child.name(),
                child.tail_report()
            );
        }
        if start.elapsed() >= READY_TIMEOUT {
            anyhow::bail!(
                "{} did not report ready within {} s\n{}",
                child.name(),
                READY_TIMEOUT.as_secs(),
                child.tail_report()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The port in a `ws://host:port` of `line`.
fn served_port(line: &str) -> Option<u16> {
    let rest = &line[line.find("ws://")? + 5..];
    let addr = rest.split_whitespace().next()?;
    addr.rsplit(':').next()?.parse().ok()
}

impl Observers {
    /// Starts the recorder (when `record`) and the viewer (when `view_port` is given)
    /// on `prefix`, drawing `scenario`'s arm, and waits until both are ready.
    pub fn start(
        prefix: &str,
        scenario: &str,
        run_dir: &Path,
        record: bool,
        view_port: Option<u16>,
    ) -> Result<Self> {
        let exe = std::env::current_exe().context("cannot locate the running pursuit")?;
        let mut o = Self::default();
        if record {
            let file = run_dir.join(RECORDING_FILE);
            let args: Vec<String> = vec![
                "record".into(),
                "--prefix".into(),
                prefix.into(),
                "--out".into(),
                file.display().to_string(),
                "--scenario".into(),
                scenario.into(),
                "--force".into(),
            ];
            let mut child =
                Child::spawn(&exe, &args, &run_dir.join("record.log"))?.named("pursuit record");
            wait_ready(&mut child, observe::record::READY)?;
            o.recorder = Some(child);
            o.recording = Some(file);
        }
        if let Some(port) = view_port {
            let args: Vec<String> = vec![
                "view".into(),
                "--prefix".into(),
                prefix.into(),
                "--port".into(),
                port.to_string(),
                "--scenario".into(),
                scenario.into(),
            ];
            let mut child =
                Child::spawn(&exe, &args, &run_dir.join("view.log"))?.named("pursuit view");
            let line = wait_ready(&mut child, observe::view::READY)
                .with_context(|| format!("pursuit run --view: port {port} (--view-port)"))?;
            // With --view-port 0 the viewer picked one; it prints ws://host:port.
            let served = served_port(&line).unwrap_or(port);
            o.viewer = Some((child, served));
        }
        Ok(o)
    }

    /// One line per observer for the progress output.
    pub fn describe(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let (Some(c), Some(f)) = (&self.recorder, &self.recording) {
            out.push(format!("recording into {} (pid {})", f.display(), c.pid()));
        }
        if let Some((c, port)) = &self.viewer {
            out.push(format!(
                "Foxglove viewer on ws://localhost:{port} (pid {})",
                c.pid()
            ));
        }
        out
    }

    /// Stops both (SIGINT; SIGKILL after `timeout`), the recorder last.
    pub fn stop(&mut self, timeout: Duration) -> Vec<StopReport> {
        let mut out = Vec::new();
        if let Some((c, _)) = &mut self.viewer {
            out.extend(c.stop(timeout).ok());
        }
        if let Some(c) = &mut self.recorder {
            out.extend(c.stop(timeout).ok());
        }
        out
    }

    /// What the recording holds, from its `pursuit.losses` metadata, for
    /// `summary.json`; `None` without a recorder.
    pub fn recording_json(&self) -> Option<Value> {
        let file = self.recording.as_ref()?;
        let name = file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let losses =
            match pursuit_record::reader::metadata(file, pursuit_record::writer::LOSSES_METADATA) {
                Ok(Some(m)) => m,
                Ok(None) => BTreeMap::new(),
                Err(e) => return Some(json!({"file": name, "error": e.to_string()})),
            };
        let num = |k: &str| losses.get(k).and_then(|v| v.parse::<u64>().ok());
        let mut channels = serde_json::Map::new();
        for t in pursuit_interface::Topic::ALL {
            let k = t.suffix();
            channels.insert(
                k.to_owned(),
                json!({
                    "received": num(&format!("{k}.received")),
                    "lost": num(&format!("{k}.lost")),
                }),
            );
        }
        Some(json!({
            "file": name,
            "complete": !losses.is_empty(),
            "lost": num("lost"),
            "scene_updates": num("scene_updates"),
            "channels": channels,
        }))
    }

    /// The viewer's port, if one runs.
    pub fn view_port(&self) -> Option<u16> {
        self.viewer.as_ref().map(|(_, p)| *p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_served_port_is_read_from_the_ready_line() {
        assert_eq!(
            served_port("pursuit view: serving prefix p on ws://127.0.0.1:40249 (pinned)"),
            Some(40249)
        );
        assert_eq!(served_port("pursuit view: serving"), None);
    }
}
