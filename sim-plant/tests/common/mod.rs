//! Shared helpers of the process tests: a unique prefix per test, the binary started
//! under it with stderr in a file, and a guard that kills it and removes the prefix's
//! shared memory whatever happens.
#![allow(dead_code)]

use std::fs::File;
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use pursuit_interface::{ServiceNames, transport};

/// `simplant_test_<pid>_<n>`.
pub fn prefix(n: u32) -> String {
    format!("simplant_test_{}_{n}", std::process::id())
}

/// A running (or finished) `sim-plant` under its own prefix.
pub struct Plant {
    pub child: Option<Child>,
    pub names: ServiceNames,
    pub stderr: PathBuf,
}

impl Plant {
    /// Starts `sim-plant --prefix <prefix> <args>`.
    pub fn start(prefix: &str, args: &[&str]) -> Self {
        let names = ServiceNames::new(prefix).expect("valid test prefix");
        let _ = transport::remove_shm_files(&names);
        let stderr = std::env::temp_dir().join(format!("{prefix}.stderr"));
        let file = File::create(&stderr).expect("stderr file");
        let child = Command::new(env!("CARGO_BIN_EXE_sim-plant"))
            .arg("--prefix")
            .arg(prefix)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::from(file))
            .spawn()
            .expect("sim-plant starts");
        Self {
            child: Some(child),
            names,
            stderr,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().expect("running").id()
    }

    /// Waits up to `timeout` for the exit.
    pub fn wait(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let child = self.child.as_mut()?;
        let until = Instant::now() + timeout;
        loop {
            if let Some(s) = child.try_wait().expect("try_wait") {
                self.child = None;
                return Some(s);
            }
            if Instant::now() >= until {
                return None;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    pub fn signal(&self, sig: nix::sys::signal::Signal) {
        let pid = nix::unistd::Pid::from_raw(i32::try_from(self.pid()).expect("pid fits"));
        nix::sys::signal::kill(pid, sig).expect("signal delivered");
    }

    pub fn stderr_text(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }
}

impl Drop for Plant {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
        let _ = transport::remove_shm_files(&self.names);
        let _ = std::fs::remove_file(&self.stderr);
    }
}

/// Runs `sim-plant <args>` to completion (for start-up refusals): exit status and
/// stderr.
pub fn run_to_exit(prefix: &str, args: &[&str]) -> (ExitStatus, String) {
    let mut p = Plant::start(prefix, args);
    let status = p.wait(Duration::from_secs(20)).expect("exits on its own");
    let text = p.stderr_text();
    assert!(
        transport::shm_files(&p.names).is_empty(),
        "a refused start-up leaves no shared memory"
    );
    (status, text)
}
