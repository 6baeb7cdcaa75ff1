//! Shared by the system tests: where the binaries are, a unique iceoryx2 prefix per
//! test, child processes that are always stopped, and shared-memory bookkeeping.

#![allow(dead_code)]

use std::os::unix::process::CommandExt;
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
        Proc::start_program(name, &bin(name), args, log)
    }

    /// Starts `program` (called `name` in messages) with `args` from the repository
    /// root, stdout/stderr into `log`.
    pub fn start_program(name: &str, program: &Path, args: &[&str], log: &Path) -> Proc {
        let out = std::fs::File::create(log).expect("log file");
        let err = out.try_clone().expect("log file");
        let mut command = Command::new(program);
        // The child dies with the test process even when this `Proc` is never
        // dropped (the process ended by `exit`: a fault_hostile run on fa5b524 left
        // its daemon and plant running, SCHED_FIFO, under every later test).
        // SAFETY: prctl is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            command.pre_exec(|| {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) == 0 {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            });
        }
        let child = command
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

/// `pursuit run --attach --json` under `prefix` on `scenario` with the run directory
/// `out`: (exit status, stdout, stderr).
pub fn run_attached(
    prefix: &str,
    scenario: &str,
    out: &Path,
) -> (std::process::ExitStatus, String, String) {
    pursuit(&[
        "run",
        "--attach",
        "--json",
        "--prefix",
        prefix,
        "--scenario",
        scenario,
        "--out",
        out.to_str().expect("utf-8"),
    ])
}

/// The `pursuit run --json` object of a run that must have grasped `scenario`
/// within its duration with no collision, and its grasp time, s.
pub fn run_grasped(stdout: &str, scenario: &str) -> (serde_json::Value, f64) {
    let v: serde_json::Value =
        serde_json::from_str(stdout).unwrap_or_else(|e| panic!("run --json: {e}: {stdout}"));
    assert_eq!(v["grasped"], true, "{scenario}: not grasped: {v}");
    assert_eq!(v["collisions"].as_u64(), Some(0), "{scenario}: {v}");
    let t = v["t_grasp_s"].as_f64().expect("t_grasp_s");
    let s = pursuit_client::scenarios::load(scenario, &[]).expect("scenario");
    assert!(
        t <= s.duration_s,
        "{scenario}: grasp at {t} s > {} s",
        s.duration_s
    );
    (v, t)
}

/// With a plant of one's own already started under `prefix` (as `plant`): starts
/// `pursuitd` and `sim-plant --no-arm` on fig12, follows `pursuit run --attach` to
/// its end, stops the three (the plant last, each must exit cleanly), and returns
/// the run's JSON and grasp time, asserting the grasp ([`run_grasped`]).
pub fn fig12_grasp_with(prefix: &str, dir: &Path, plant: &mut Proc) -> (serde_json::Value, f64) {
    let mut daemon = Proc::start(
        "pursuitd",
        &["--prefix", prefix, "--scenario", "fig12"],
        &dir.join("daemon.log"),
    );
    let mut scene = Proc::start(
        "sim-plant",
        &["--no-arm", "--prefix", prefix, "--scenario", "fig12"],
        &dir.join("scene.log"),
    );
    let (status, stdout, stderr) = run_attached(prefix, "fig12", &dir.join("run"));
    assert!(daemon.stop(Duration::from_secs(5)).success(), "pursuitd");
    assert!(scene.stop(Duration::from_secs(5)).success(), "sim-plant");
    assert!(
        plant.stop(Duration::from_secs(5)).success(),
        "{}",
        plant.name
    );
    assert!(status.success(), "pursuit run --attach failed: {stderr}");
    run_grasped(&stdout, "fig12")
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

// ---------------------------------------------------------------------------
// Fault tests (issue 4): the test process on the prefix's services.

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

pub use pursuit_rt::clock::monotonic_ns;

/// The iceoryx2 service type every process uses.
pub type Ipc = iceoryx2::prelude::ipc::Service;

/// Service names and iceoryx2 config of `prefix` (iceoryx2 defaults, as the daemon
/// and the plant use when their config names no iceoryx2 file).
pub fn ipc_config(prefix: &str) -> (pursuit_interface::ServiceNames, iceoryx2::prelude::Config) {
    let names = pursuit_interface::ServiceNames::new(prefix).expect("prefix");
    let config = pursuit_interface::iceoryx2_config(&names, None).expect("iceoryx2 config");
    (names, config)
}

/// One received sample: the receive time (CLOCK_MONOTONIC ns) and the message.
pub type Rec<T> = (u64, T);

/// A thread that subscribes to `T`'s service on a prefix and records every sample it
/// receives, polling every `poll` (samples published faster than that may be
/// superseded: latest-value QoS with one slot per publisher).
pub struct Recorder<T: pursuit_interface::Message> {
    stop: Arc<AtomicBool>,
    data: Arc<Mutex<Vec<Rec<T>>>>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl<T: pursuit_interface::Message> Recorder<T> {
    /// Starts recording; returns once the subscriber exists.
    pub fn start(prefix: &str, poll: Duration) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let data = Arc::new(Mutex::new(Vec::with_capacity(100_000)));
        let (tx, rx) = std::sync::mpsc::channel();
        let (s, d, p) = (stop.clone(), data.clone(), prefix.to_owned());
        let handle = std::thread::spawn(move || {
            let (names, config) = ipc_config(&p);
            let node =
                pursuit_interface::open_node::<Ipc>(&config, &format!("test-rec-{}", T::TOPIC))
                    .expect("recorder node");
            let sub = pursuit_interface::subscriber::<Ipc, T>(&node, &names).expect("subscriber");
            let _ = tx.send(());
            while !s.load(Ordering::Relaxed) {
                loop {
                    match sub.inner().receive() {
                        Ok(Some(sample)) => {
                            let m = *sample.payload();
                            d.lock().expect("recorder lock").push((monotonic_ns(), m));
                        }
                        Ok(None) => break,
                        Err(e) => panic!("receive on {}: {e:?}", T::TOPIC),
                    }
                }
                std::thread::sleep(poll);
            }
        });
        rx.recv_timeout(Duration::from_secs(10))
            .expect("recorder started");
        Recorder {
            stop,
            data,
            handle: Some(handle),
        }
    }

    /// A copy of everything recorded so far.
    pub fn snapshot(&self) -> Vec<Rec<T>> {
        self.data.lock().expect("recorder lock").clone()
    }

    /// Waits up to `timeout` for a recorded sample (received after `after_ns`) that
    /// satisfies `f`; returns it.
    pub fn wait_for(
        &self,
        timeout: Duration,
        after_ns: u64,
        mut f: impl FnMut(&T) -> bool,
    ) -> Option<Rec<T>> {
        let t0 = Instant::now();
        let mut from = 0;
        while t0.elapsed() < timeout {
            {
                let d = self.data.lock().expect("recorder lock");
                if let Some(r) = d[from..].iter().find(|(t, m)| *t >= after_ns && f(m)) {
                    return Some(*r);
                }
                from = d.len();
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        None
    }

    /// Stops the thread (dropping its port and node) and returns the record.
    pub fn finish(mut self) -> Vec<Rec<T>> {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            h.join().expect("recorder thread");
        }
        self.snapshot()
    }
}

impl<T: pursuit_interface::Message> Drop for Recorder<T> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// Waits up to 20 s for a status saying `tracking` (the fault tests' common start);
/// panics with the daemon's log `daemon_log` if none comes.
pub fn wait_tracking(status: &Recorder<pursuit_interface::DaemonStatus>, daemon_log: &Path) {
    let tracking = status.wait_for(Duration::from_secs(20), 0, |m| {
        phase_of(m) == Some(pursuit_interface::Phase::Tracking)
    });
    assert!(
        tracking.is_some(),
        "never tracking: {}",
        log_text(daemon_log)
    );
}

/// The daemon's phase in a status message.
pub fn phase_of(s: &pursuit_interface::DaemonStatus) -> Option<pursuit_interface::Phase> {
    pursuit_interface::Phase::from_u32(s.phase)
}

/// Whether a status says the plant is connected.
pub fn plant_connected(s: &pursuit_interface::DaemonStatus) -> bool {
    s.flags & pursuit_interface::daemon_to_client::STATUS_PLANT_CONNECTED != 0
}

/// Whether a ground truth's evaluation says the object is grasped.
pub fn grasped(g: &pursuit_interface::GroundTruth) -> bool {
    g.evaluation.flags & pursuit_interface::scene_to_client::EVAL_GRASPED != 0
}

fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
    base.iter().chain(extra).copied().collect()
}

/// Starts the daemon on `prefix` with `extra` arguments, logging into `dir/<log>`.
pub fn daemon(prefix: &str, dir: &Path, log: &str, extra: &[&str]) -> Proc {
    Proc::start(
        "pursuitd",
        &with(&["--prefix", prefix], extra),
        &dir.join(log),
    )
}

/// Starts the arm half only (`sim-plant --no-scene`).
pub fn arm(prefix: &str, dir: &Path, log: &str, extra: &[&str]) -> Proc {
    Proc::start(
        "sim-plant",
        &with(&["--prefix", prefix, "--no-scene"], extra),
        &dir.join(log),
    )
}

/// Starts the scene half only (`sim-plant --no-arm`).
pub fn scene(prefix: &str, dir: &Path, log: &str, extra: &[&str]) -> Proc {
    Proc::start(
        "sim-plant",
        &with(&["--prefix", prefix, "--no-arm"], extra),
        &dir.join(log),
    )
}

/// SIGKILL, then reap; returns CLOCK_MONOTONIC ns just before the signal.
pub fn kill9(p: &mut Proc) -> u64 {
    let t = monotonic_ns();
    p.signal(nix::sys::signal::Signal::SIGKILL);
    let _ = p.child.wait();
    t
}

/// The prefix's iceoryx2 nodes as (alive, dead, other).
pub fn node_states(prefix: &str) -> (usize, usize, usize) {
    use iceoryx2::prelude::{CallbackProgression, Node, NodeState};
    let (_, config) = ipc_config(prefix);
    let mut n = (0, 0, 0);
    let _ = Node::<Ipc>::list(&config, |s| {
        match s {
            NodeState::Alive(_) => n.0 += 1,
            NodeState::Dead(_) => n.1 += 1,
            _ => n.2 += 1,
        }
        CallbackProgression::Continue
    });
    n
}

/// The log file's text.
pub fn log_text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

/// ms from ns.
pub fn ms(ns: u64) -> f64 {
    ns as f64 / 1e6
}
