//! Starting and stopping `pursuitd` and `sim-plant` as child processes.
//!
//! The binaries are looked up next to the running `pursuit` (`current_exe()`'s
//! directory, i.e. `target/release/` after `cargo build --release --workspace`), or in
//! `$PURSUIT_BIN_DIR` when set (tests use it to substitute fake peers). Each child gets
//! its own process group, so a Ctrl-C in the terminal reaches only `pursuit`, which
//! then stops the children in order (daemon first, so it can command a final hold
//! and flush its statistics). Their stdout and stderr go to `<name>.log` in the run
//! directory; the tail of that file explains a failed start.
//!
//! Stop: SIGINT, wait up to a timeout, then SIGKILL as a last resort (reported).

use std::fs::File;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

/// Environment variable: directory to take `pursuitd` and `sim-plant` from instead of
/// the directory of the running `pursuit`.
pub const BIN_DIR_ENV: &str = "PURSUIT_BIN_DIR";
/// The daemon's binary name.
pub const DAEMON_BIN: &str = "pursuitd";
/// The plant simulator's binary name.
pub const PLANT_BIN: &str = "sim-plant";
/// Lines of a child's log quoted in an error.
pub const TAIL_LINES: usize = 15;

/// The directory the children are taken from.
pub fn bin_dir() -> Result<PathBuf> {
    if let Some(d) = std::env::var_os(BIN_DIR_ENV) {
        return Ok(PathBuf::from(d));
    }
    let exe = std::env::current_exe().context("cannot locate the running pursuit executable")?;
    exe.parent()
        .map(Path::to_path_buf)
        .with_context(|| format!("{} has no parent directory", exe.display()))
}

/// The path of binary `name` in [`bin_dir`], or an error saying how to build it.
pub fn find(name: &str) -> Result<PathBuf> {
    let dir = bin_dir()?;
    let path = dir.join(name);
    if path.is_file() {
        return Ok(path);
    }
    let whence = if std::env::var_os(BIN_DIR_ENV).is_some() {
        format!("in ${BIN_DIR_ENV}")
    } else {
        "next to pursuit".to_string()
    };
    anyhow::bail!(
        "{name} not found {whence} at {}: build with cargo build --release --workspace",
        path.display()
    )
}

/// How a child ended when asked to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopHow {
    /// It had already exited before the stop.
    AlreadyExited,
    /// It exited after SIGINT.
    Sigint,
    /// It ignored SIGINT for the whole timeout and was killed with SIGKILL.
    Sigkill,
}

impl StopHow {
    /// `"already_exited"`, `"sigint"`, `"sigkill"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::AlreadyExited => "already_exited",
            Self::Sigint => "sigint",
            Self::Sigkill => "sigkill",
        }
    }
}

/// What stopping one child did.
#[derive(Debug, Clone)]
pub struct StopReport {
    /// Binary name.
    pub name: String,
    /// Process id.
    pub pid: u32,
    /// How it ended.
    pub how: StopHow,
    /// Seconds from the signal to its exit.
    pub took_s: f64,
    /// Exit code, or `None` when a signal ended it.
    pub code: Option<i32>,
    /// The signal that ended it, if any.
    pub signal: Option<i32>,
}

impl StopReport {
    /// One line for the summary.
    pub fn describe(&self) -> String {
        let end = match (self.code, self.signal) {
            (Some(c), _) => format!("exit code {c}"),
            (None, Some(s)) => format!("signal {s}"),
            _ => "unknown status".into(),
        };
        match self.how {
            StopHow::AlreadyExited => {
                format!(
                    "{} (pid {}) had already exited ({end})",
                    self.name, self.pid
                )
            }
            StopHow::Sigint => format!(
                "{} (pid {}) stopped on SIGINT in {:.2} s ({end})",
                self.name, self.pid, self.took_s
            ),
            StopHow::Sigkill => format!(
                "{} (pid {}) ignored SIGINT for {:.1} s and was killed with SIGKILL",
                self.name, self.pid, self.took_s
            ),
        }
    }
}

/// A started child process.
#[derive(Debug)]
pub struct Child {
    name: String,
    process: std::process::Child,
    log: PathBuf,
    done: Option<ExitStatus>,
}

impl Child {
    /// Starts `path` with `args`, stdout and stderr into `log`, in a new process group.
    pub fn spawn(path: &Path, args: &[String], log: &Path) -> Result<Self> {
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into(),
        );
        let out = File::create(log).with_context(|| format!("cannot create {}", log.display()))?;
        let err = out
            .try_clone()
            .with_context(|| format!("cannot reopen {}", log.display()))?;
        let process = Command::new(path)
            .args(args)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .process_group(0)
            .spawn()
            .with_context(|| format!("cannot start {}", path.display()))?;
        Ok(Self {
            name,
            process,
            log: log.to_path_buf(),
            done: None,
        })
    }

    /// Calls it `name` in reports (default: the binary's file name).
    pub fn named(mut self, name: &str) -> Self {
        name.clone_into(&mut self.name);
        self
    }

    /// Binary name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Process id.
    pub fn pid(&self) -> u32 {
        self.process.id()
    }

    /// Its log file.
    pub fn log(&self) -> &Path {
        &self.log
    }

    /// `Some(status)` once it has exited (reaps it).
    pub fn exited(&mut self) -> Result<Option<ExitStatus>> {
        if self.done.is_none() {
            self.done = self
                .process
                .try_wait()
                .with_context(|| format!("cannot query {} (pid {})", self.name, self.pid()))?;
        }
        Ok(self.done)
    }

    /// The last `lines` lines of its log.
    pub fn tail(&self, lines: usize) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let all: Vec<&str> = text.lines().collect();
        all[all.len().saturating_sub(lines)..].join("\n")
    }

    /// "`name` (pid N) log tail:" and the tail, indented, for error messages.
    pub fn tail_report(&self) -> String {
        let tail = self.tail(TAIL_LINES);
        let body = if tail.trim().is_empty() {
            "    (empty)".to_string()
        } else {
            tail.lines()
                .map(|l| format!("    {l}"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        format!(
            "{} (pid {}), last lines of {}:\n{body}",
            self.name,
            self.pid(),
            self.log.display()
        )
    }

    fn signal(&self, sig: Signal) {
        if let Ok(raw) = i32::try_from(self.pid()) {
            // ESRCH (already gone) is fine: the wait below sees the exit.
            let _ = kill(Pid::from_raw(raw), sig);
        }
    }

    fn wait_for(&mut self, timeout: Duration) -> Result<Option<ExitStatus>> {
        let start = Instant::now();
        loop {
            if let Some(s) = self.exited()? {
                return Ok(Some(s));
            }
            if start.elapsed() >= timeout {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// SIGINT, wait up to `timeout`, then SIGKILL.
    pub fn stop(&mut self, timeout: Duration) -> Result<StopReport> {
        let pid = self.pid();
        let name = self.name.clone();
        let report = |how, took_s: f64, s: ExitStatus| StopReport {
            name: name.clone(),
            pid,
            how,
            took_s,
            code: s.code(),
            signal: s.signal(),
        };
        if let Some(s) = self.exited()? {
            return Ok(report(StopHow::AlreadyExited, 0.0, s));
        }
        let start = Instant::now();
        self.signal(Signal::SIGINT);
        if let Some(s) = self.wait_for(timeout)? {
            return Ok(report(StopHow::Sigint, start.elapsed().as_secs_f64(), s));
        }
        self.signal(Signal::SIGKILL);
        let s = self
            .process
            .wait()
            .with_context(|| format!("cannot wait for {} (pid {pid})", self.name))?;
        self.done = Some(s);
        Ok(report(StopHow::Sigkill, start.elapsed().as_secs_f64(), s))
    }
}

/// Drop stops a child still running (an early error return), gracefully if it can.
impl Drop for Child {
    fn drop(&mut self) {
        if matches!(self.exited(), Ok(None)) {
            let _ = self.stop(Duration::from_secs(2));
        }
    }
}

/// The children run this much longer than `--duration` on their own (`--duration`
/// passed to them), so they end even if `pursuit` itself is killed, s.
pub const CHILD_DURATION_MARGIN_S: f64 = 10.0;

/// The command lines of the two children.
pub fn child_args(
    prefix: &str,
    scenario: &str,
    rate_hz: f64,
    stats_dir: &Path,
    duration_s: f64,
) -> (Vec<String>, Vec<String>) {
    let d = format!("{}", duration_s + CHILD_DURATION_MARGIN_S);
    let daemon = vec![
        "--prefix".into(),
        prefix.into(),
        "--scenario".into(),
        scenario.into(),
        "--rate".into(),
        format!("{rate_hz}"),
        "--stats-dir".into(),
        stats_dir.display().to_string(),
        "--duration".into(),
        d.clone(),
    ];
    let plant = vec![
        "--prefix".into(),
        prefix.into(),
        "--scenario".into(),
        scenario.into(),
        "--duration".into(),
        d,
    ];
    (daemon, plant)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("pursuit-children-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("temp dir");
        d
    }

    #[test]
    fn sigint_stops_a_cooperative_child_and_sigkill_the_stubborn_one() {
        let dir = temp("stop");
        let sh = Path::new("/bin/sh");
        let mut nice = Child::spawn(
            sh,
            &[
                "-c".into(),
                "trap 'echo bye; exit 3' INT; echo hello; while :; do sleep 0.02; done".into(),
            ],
            &dir.join("nice.log"),
        )
        .expect("spawn");
        let mut stubborn = Child::spawn(
            sh,
            &[
                "-c".into(),
                "trap '' INT; while :; do sleep 0.02; done".into(),
            ],
            &dir.join("stubborn.log"),
        )
        .expect("spawn");
        std::thread::sleep(Duration::from_millis(200));
        assert!(nice.exited().expect("query").is_none());
        let r = nice.stop(Duration::from_secs(3)).expect("stop");
        assert_eq!(r.how, StopHow::Sigint, "{}", r.describe());
        assert_eq!(r.code, Some(3));
        assert_eq!(nice.tail(5), "hello\nbye");
        let r = stubborn.stop(Duration::from_millis(300)).expect("stop");
        assert_eq!(r.how, StopHow::Sigkill, "{}", r.describe());
        assert_eq!(r.signal, Some(9));
        assert!(r.describe().contains("SIGKILL"));
        let again = stubborn.stop(Duration::from_millis(10)).expect("stop");
        assert_eq!(again.how, StopHow::AlreadyExited);
        std::fs::remove_dir_all(dir).expect("cleanup");
    }

    #[test]
    fn a_missing_binary_names_the_path_and_the_build_command() {
        // Not set in unit tests: look next to the test executable.
        if std::env::var_os(BIN_DIR_ENV).is_some() {
            return;
        }
        let e = find("no-such-pursuit-binary").expect_err("missing");
        let msg = e.to_string();
        assert!(
            msg.contains("no-such-pursuit-binary not found next to pursuit at"),
            "{msg}"
        );
        assert!(msg.contains("cargo build --release --workspace"), "{msg}");
    }
}
