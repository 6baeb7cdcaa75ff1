//! Helpers for the daemon's integration tests: a prefix per test, a fake plant and a
//! fake scene publishing through the real interface, and the daemon as a process.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use iceoryx2::prelude::*;
use pursuit_core::scenario::builtin;
use pursuit_core::scene::Scene;
use pursuit_interface::daemon_to_plant::COMMAND_HOLD;
use pursuit_interface::{
    Header, JointCommand, JointState, Observation, ServiceNames, iceoryx2_config, open_node,
    publisher, subscriber, transport,
};
use pursuit_rt::clock::monotonic_ns;

/// Joint limits the fake plant reports.
pub const JOINT_MIN: f64 = -2.9;
/// Joint limits the fake plant reports.
pub const JOINT_MAX: f64 = 2.9;
/// Speed limit the fake plant reports, rad/s.
pub const VMAX: f64 = 1.5;

/// A prefix of its own (`pursuitd_test_<pid>_<n>`), its iceoryx2 config, a temp
/// directory; removes the prefix's /dev/shm files and the directory on drop.
pub struct TestPrefix {
    pub prefix: String,
    pub names: ServiceNames,
    pub config: Config,
    pub dir: PathBuf,
}

impl TestPrefix {
    pub fn new(n: u32) -> Self {
        let prefix = format!("pursuitd_test_{}_{n}", std::process::id());
        let names = ServiceNames::new(&prefix).expect("valid prefix");
        let config = iceoryx2_config(&names, None).expect("iceoryx2 config");
        let dir = std::env::temp_dir().join(&prefix);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        Self {
            prefix,
            names,
            config,
            dir,
        }
    }

    pub fn shm_files(&self) -> Vec<String> {
        transport::shm_files(&self.names)
    }

    /// fig12 with the planner's `prediction` and `observe_s` changed, as a file.
    pub fn scenario_file(&self, prediction: bool, observe_s: f64) -> PathBuf {
        let text = builtin::text("fig12").expect("fig12");
        let text = text
            .replace("prediction = true", &format!("prediction = {prediction}"))
            .replace("observe_s = 6.0", &format!("observe_s = {observe_s:?}"));
        let path = self.dir.join("scenario.toml");
        std::fs::write(&path, text).expect("write scenario");
        path
    }
}

impl Drop for TestPrefix {
    fn drop(&mut self) {
        let _ = transport::remove_shm_files(&self.names);
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// fig12's initial joint angles.
pub fn fig12_initial() -> [f64; 6] {
    [0.8, -0.3, 0.6, 0.5, 0.5, 0.8]
}

/// A joint state of the fake plant.
pub fn joint_state(
    source: u32,
    seq: u64,
    stamp: u64,
    q: &[f64; 6],
    echo: (u64, u64),
) -> JointState {
    let mut m = JointState {
        header: Header::new(source, seq, stamp),
        joint_count: 6,
        last_command_sequence: echo.0,
        last_command_stamp_ns: echo.1,
        ..JointState::default()
    };
    for i in 0..6 {
        m.position_rad[i] = q[i];
        m.position_min_rad[i] = JOINT_MIN;
        m.position_max_rad[i] = JOINT_MAX;
        m.velocity_max_rad_s[i] = VMAX;
    }
    m
}

/// A noise-free observation of `scene` at scene time `t`, stamped `stamp`.
pub fn observation(scene: &Scene, t: f64, source: u32, seq: u64, stamp: u64) -> Observation {
    pursuitd::scenario::ideal_observation(scene, t, Header::new(source, seq, stamp), 10)
}

/// Whether a command is finite and within the fake plant's limits.
pub fn command_ok(c: &JointCommand) -> bool {
    c.joint_count == 6
        && (0..6).all(|i| {
            let (p, v) = (c.position_rad[i], c.velocity_rad_s[i]);
            p.is_finite()
                && v.is_finite()
                && (JOINT_MIN..=JOINT_MAX).contains(&p)
                && v.abs() <= VMAX
        })
}

/// Controls of the fake plant thread.
#[derive(Default)]
pub struct PlantCtl {
    pub stop: AtomicBool,
    /// Publish no joint state while set.
    pub paused: AtomicBool,
    /// Jump to these angles (a new plant elsewhere), with a new source id.
    pub teleport: Mutex<Option<[f64; 6]>>,
    pub source_id: AtomicU32,
    pub commands: AtomicU64,
    pub bad_commands: AtomicU64,
    pub states: AtomicU64,
    pub position: Mutex<[f64; 6]>,
}

/// An ideal plant at 1 kHz: reaches each command at once, echoes it.
pub fn spawn_plant(config: Config, names: ServiceNames, ctl: Arc<PlantCtl>) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let node = open_node::<ipc::Service>(&config, "test-plant").expect("plant node");
        let state_pub = publisher::<_, JointState>(&node, &names).expect("state publisher");
        let cmd_sub = subscriber::<_, JointCommand>(&node, &names).expect("command subscriber");
        let mut q = fig12_initial();
        let mut seq = 0;
        let mut echo = (0, 0);
        ctl.source_id
            .store(1000 + std::process::id() % 1000, Ordering::SeqCst);
        while !ctl.stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_micros(900));
            if let Ok(Some(r)) = cmd_sub.latest() {
                let c = r.message;
                ctl.commands.fetch_add(1, Ordering::SeqCst);
                if !command_ok(&c) {
                    ctl.bad_commands.fetch_add(1, Ordering::SeqCst);
                } else if c.flags & COMMAND_HOLD == 0 {
                    q.copy_from_slice(&c.position_rad[..6]);
                }
                echo = (c.header.sequence, c.header.stamp_ns);
            }
            if let Some(t) = ctl.teleport.lock().expect("lock").take() {
                q = t;
                seq = 0;
                ctl.source_id.fetch_add(1, Ordering::SeqCst);
            }
            *ctl.position.lock().expect("lock") = q;
            if ctl.paused.load(Ordering::SeqCst) {
                continue;
            }
            seq += 1;
            let src = ctl.source_id.load(Ordering::SeqCst);
            let m = joint_state(src, seq, monotonic_ns(), &q, echo);
            state_pub.send(&m).expect("send state");
            ctl.states.fetch_add(1, Ordering::SeqCst);
        }
    })
}

/// A scene publishing noise-free fig12 observations at 50 Hz until `stop`.
/// A test plant and a test scene on their own threads under one prefix.
pub struct Peers {
    /// The plant's controls.
    pub plant: Arc<PlantCtl>,
    scene_stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

impl Peers {
    /// Starts the plant ([`spawn_plant`]) and the scene ([`spawn_scene`]).
    pub fn start(config: &Config, names: &ServiceNames) -> Self {
        let plant = Arc::new(PlantCtl::default());
        let scene_stop = Arc::new(AtomicBool::new(false));
        let threads = vec![
            spawn_plant(config.clone(), names.clone(), plant.clone()),
            spawn_scene(config.clone(), names.clone(), scene_stop.clone()),
        ];
        Self {
            plant,
            scene_stop,
            threads,
        }
    }

    /// Stops both and joins their threads.
    pub fn stop(self) {
        self.plant.stop.store(true, Ordering::SeqCst);
        self.scene_stop.store(true, Ordering::SeqCst);
        for t in self.threads {
            t.join().expect("peer thread");
        }
    }
}

pub fn spawn_scene(config: Config, names: ServiceNames, stop: Arc<AtomicBool>) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let node = open_node::<ipc::Service>(&config, "test-scene").expect("scene node");
        let obs_pub = publisher::<_, Observation>(&node, &names).expect("observation publisher");
        let scenario = pursuitd::scenario::load_scenario("fig12", &[]).expect("fig12");
        let scene = scenario.scene();
        let start = monotonic_ns();
        let mut seq = 0;
        while !stop.load(Ordering::SeqCst) {
            let now = monotonic_ns();
            seq += 1;
            let t = (now - start) as f64 * 1e-9;
            let m = observation(&scene, t, 4242, seq, now);
            obs_pub.send(&m).expect("send observation");
            std::thread::sleep(Duration::from_millis(20));
        }
    })
}

/// `pursuitd` under `prefix` with `args`, stderr into a file in the test directory.
pub fn spawn_daemon(p: &TestPrefix, args: &[&str]) -> Child {
    let log = std::fs::File::create(p.dir.join("pursuitd.log")).expect("log file");
    Command::new(env!("CARGO_BIN_EXE_pursuitd"))
        .arg("--prefix")
        .arg(&p.prefix)
        .args(args)
        .env("RUST_LOG", "info")
        .stdout(Stdio::null())
        .stderr(Stdio::from(log))
        .spawn()
        .expect("start pursuitd")
}

/// The daemon's log so far.
pub fn daemon_log(p: &TestPrefix) -> String {
    std::fs::read_to_string(p.dir.join("pursuitd.log")).unwrap_or_default()
}

/// Sends `signal` (e.g. "INT") to `pid` with kill(1).
pub fn signal(pid: u32, signal: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(pid.to_string())
        .status()
        .expect("run kill");
    assert!(ok.success(), "kill -{signal} {pid}");
}

/// Waits up to `timeout` for `child` to exit.
pub fn wait_exit(child: &mut Child, timeout: Duration) -> Option<std::process::ExitStatus> {
    let end = std::time::Instant::now() + timeout;
    while std::time::Instant::now() < end {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

/// Kills `child` if still running (test clean-up on failure).
pub struct KillOnDrop(pub Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}
