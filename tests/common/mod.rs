//! Shared by the system tests: where the binaries are, a unique iceoryx2 prefix per
//! test, child processes that are always stopped, and shared-memory bookkeeping.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The directory holding `pursuit`, `pursuitd` and `sim-plant`: the test binary
/// lives in `target/<profile>/deps`, the binaries one level up. `cargo test
/// --workspace` builds them (each of those packages has an integration test).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current exe");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>")
        .to_path_buf();
    for b in ["pursuit", "pursuitd", "sim-plant"] {
        assert!(
            dir.join(b).exists(),
            "{b} not found in {}: run `cargo test --release --workspace` (it builds every binary)",
            dir.display()
        );
    }
    dir
}

/// A binary by name.
pub fn bin(name: &str) -> PathBuf {
    bin_dir().join(name)
}

/// A prefix no other test (or run) uses: `sys_<pid>_<tag>_<n>`.
pub fn prefix(tag: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!(
        "sys_{}_{tag}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// The files in /dev/shm that belong to `prefix` (iceoryx2 names them `<prefix>_...`).
pub fn shm_files(prefix: &str) -> Vec<String> {
    let start = format!("{prefix}_");
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(&start))
                .collect()
        })
        .unwrap_or_default()
}

/// Removes what a test left under its prefix (after the assertions on it).
pub fn remove_shm(prefix: &str) {
    for f in shm_files(prefix) {
        let _ = std::fs::remove_file(Path::new("/dev/shm").join(f));
    }
}

/// A child process that is killed if the test ends without stopping it.
pub struct Proc {
    pub name: String,
    pub child: Child,
}

impl Proc {
    /// Starts `name` with `args`, stdout/stderr into `log`.
    pub fn start(name: &str, args: &[&str], log: &Path) -> Proc {
        let out = std::fs::File::create(log).expect("log file");
        let err = out.try_clone().expect("log file");
        let child = Command::new(bin(name))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .unwrap_or_else(|e| panic!("start {name}: {e}"));
        Proc {
            name: name.to_string(),
            child,
        }
    }

    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// Sends a signal.
    pub fn signal(&self, sig: nix::sys::signal::Signal) {
        nix::sys::signal::kill(nix::unistd::Pid::from_raw(self.pid()), sig).expect("kill");
    }

    /// Waits up to `timeout` for the exit; the exit status if it came.
    pub fn wait_for(&mut self, timeout: Duration) -> Option<std::process::ExitStatus> {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if let Some(s) = self.child.try_wait().expect("try_wait") {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        None
    }

    /// SIGINT, then wait; panics (after SIGKILL) if it does not exit within `timeout`.
    pub fn stop(&mut self, timeout: Duration) -> std::process::ExitStatus {
        self.signal(nix::sys::signal::Signal::SIGINT);
        match self.wait_for(timeout) {
            Some(s) => s,
            None => {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("{} did not stop within {timeout:?} of SIGINT", self.name);
            }
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A fresh temporary directory for one test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pursuit-sys-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Runs `pursuit` with `args` to completion and returns (status, stdout, stderr).
pub fn pursuit(args: &[&str]) -> (std::process::ExitStatus, String, String) {
    let out = Command::new(bin("pursuit"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run pursuit");
    (
        out.status,
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `pursuit status --json --prefix P` as JSON, if a daemon answers.
pub fn status(prefix: &str) -> Option<serde_json::Value> {
    let (s, out, _) = pursuit(&["status", "--json", "--prefix", prefix]);
    if !s.success() {
        return None;
    }
    serde_json::from_str(&out).ok()
}

/// Polls `f` every 50 ms until it returns `Some` or `timeout` passes.
pub fn poll<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let t0 = Instant::now();
    while t0.elapsed() < timeout {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    None
}
