//! Fake peers for the `pursuit run/status/stop` tests: a daemon publishing
//! `DaemonStatus` (and obeying `ControlRequest` Stop), a scene publishing
//! `GroundTruth` and a plant publishing `JointState`, each on its own thread, under a
//! prefix of the test's own (`pursuitcli_test_<pid>_<n>`), whose shared memory is
//! removed when the [`Prefix`] drops.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use iceoryx2::prelude::ipc;
use pursuit_interface::daemon_to_client::{STATUS_PLANT_CONNECTED, STATUS_SCENE_CONNECTED};
use pursuit_interface::scene_to_client::{
    EVAL_ARM_KNOWN, EVAL_CLEARANCE_VALID, EVAL_GRASPED, TRUE_OBSTACLE_VALID, TRUTH_OBJECT_PRESENT,
    TRUTH_SCENARIO_FINISHED, TrueObstacle,
};
use pursuit_interface::*;
use pursuit_rt::clock::monotonic_ns;

static NEXT: AtomicUsize = AtomicUsize::new(0);

/// A prefix of this test alone; its /dev/shm files are removed on drop.
pub struct Prefix {
    pub name: String,
    pub names: ServiceNames,
}

impl Prefix {
    pub fn new() -> Self {
        let n = NEXT.fetch_add(1, Ordering::SeqCst);
        let name = format!("pursuitcli_test_{}_{n}", std::process::id());
        let names = ServiceNames::new(&name).expect("valid test prefix");
        Self { name, names }
    }
}

impl Drop for Prefix {
    fn drop(&mut self) {
        // Every fake and every CLI process of this prefix is gone by now.
        let _ = transport::remove_shm_files(&self.names);
    }
}

/// Runs the `pursuit` binary.
pub fn pursuit(args: &[&str]) -> Output {
    pursuit_env(args, &[])
}

/// Runs the `pursuit` binary with extra environment variables.
pub fn pursuit_env(args: &[&str], env: &[(&str, &Path)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pursuit"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run pursuit")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A temporary directory of this test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let n = NEXT.fetch_add(1, Ordering::SeqCst);
    let d = std::env::temp_dir().join(format!("pursuitcli-{tag}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn node(names: &ServiceNames, name: &str) -> iceoryx2::prelude::Node<ipc::Service> {
    let config = iceoryx2_config(names, None).expect("config");
    open_node::<ipc::Service>(&config, name).expect("node")
}

/// A running fake peer; `finish` stops it and returns what it saw.
pub struct Fake<T> {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<T>>,
}

impl<T> Fake<T> {
    pub fn finish(mut self) -> T {
        self.stop.store(true, Ordering::SeqCst);
        self.handle
            .take()
            .expect("joined once")
            .join()
            .expect("fake peer thread")
    }
}

impl<T> Drop for Fake<T> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// The status the fake daemon publishes by default: tracking on C2 with counters and
/// latencies that the tests look for.
pub fn status_template() -> DaemonStatus {
    let mut s = DaemonStatus {
        phase: Phase::Tracking as u32,
        flags: STATUS_PLANT_CONNECTED | STATUS_SCENE_CONNECTED,
        pid: std::process::id(),
        path: 2,
        path_obstacle_id: 1,
        joint_count: 6,
        rate_hz: 1000.0,
        ticks: 4242,
        missed_deadlines: 3,
        plant_losses: 1,
        ..DaemonStatus::default()
    };
    s.rejected[RejectReason::NotFinite.index()] = 5;
    s.rejected[RejectReason::StampTooOld.index()] = 2;
    for (i, m) in LatencyMetric::ALL.iter().enumerate() {
        let base = 1000 * (i as u64 + 1);
        s.latency[*m as usize] = LatencySummary {
            count: 100,
            p50_ns: base,
            p99_ns: 2 * base,
            p999_ns: 3 * base,
            max_ns: 4 * base,
        };
    }
    s
}

/// What the fake daemon saw.
#[derive(Debug, Default)]
pub struct DaemonSaw {
    pub stop_requests: usize,
    pub published: u64,
}

/// A fake daemon: publishes `status(elapsed_s)` at 10 Hz; on a valid Stop request it
/// stops publishing when `obey_stop`.
pub fn fake_daemon(
    names: &ServiceNames,
    obey_stop: bool,
    status: impl Fn(f64) -> DaemonStatus + Send + 'static,
) -> Fake<DaemonSaw> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let names = names.clone();
    let handle = std::thread::spawn(move || {
        let node = node(&names, "fake-daemon");
        let publ = publisher::<_, DaemonStatus>(&node, &names).expect("status publisher");
        let control = subscriber::<_, ControlRequest>(&node, &names).expect("control subscriber");
        let mut saw = DaemonSaw::default();
        let start = monotonic_ns();
        let mut stopped = false;
        while !flag.load(Ordering::SeqCst) {
            let now = monotonic_ns();
            if let Some(r) = control.latest().expect("receive control")
                && r.message.validate(now, &ValidationParams::default()) == Ok(ControlCommand::Stop)
            {
                saw.stop_requests += 1;
                stopped |= obey_stop;
            }
            if !stopped {
                saw.published += 1;
                let mut s = status((now - start) as f64 / 1e9);
                s.header = Header::new(std::process::id(), saw.published, now);
                publ.send(&s).expect("send status");
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        saw
    });
    Fake {
        stop,
        handle: Some(handle),
    }
}

/// A fake scene and plant: `JointState` (6 joints) and `GroundTruth` at 100 Hz; the
/// error shrinks linearly and the object is grasped at `t_grasp_s` scene time
/// (`None`: never), when the scenario counts as finished, as `sim-plant` flags it.
pub fn fake_scene(names: &ServiceNames, t_grasp_s: Option<f64>) -> Fake<u64> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let names = names.clone();
    let handle = std::thread::spawn(move || {
        let node = node(&names, "fake-scene");
        let truth_pub = publisher::<_, GroundTruth>(&node, &names).expect("truth publisher");
        let joint_pub = publisher::<_, JointState>(&node, &names).expect("joint publisher");
        let start = monotonic_ns();
        let mut seq = 0u64;
        while !flag.load(Ordering::SeqCst) {
            seq += 1;
            let now = monotonic_ns();
            let t = (now - start) as f64 / 1e9;
            let mut js = JointState {
                header: Header::new(std::process::id(), seq, now),
                joint_count: 6,
                ..JointState::default()
            };
            for i in 0..6 {
                js.position_rad[i] = 0.3 + 0.05 * t;
                js.position_min_rad[i] = -2.9;
                js.position_max_rad[i] = 2.9;
                js.velocity_max_rad_s[i] = 2.0;
            }
            joint_pub.send(&js).expect("send joint state");
            let grasped = t_grasp_s.is_some_and(|tg| t >= tg);
            let mut g = GroundTruth {
                header: Header::new(std::process::id(), seq, now),
                flags: TRUTH_OBJECT_PRESENT | if grasped { TRUTH_SCENARIO_FINISHED } else { 0 },
                obstacle_count: 2,
                object_pose: [300.0 + 10.0 * t, 200.0 - 5.0 * t, -0.9],
                object_velocity: [10.0, -5.0, 0.0],
                ..GroundTruth::default()
            };
            for k in 0..2 {
                g.obstacles[k] = TrueObstacle {
                    x_mm: 100.0 + 150.0 * k as f64 + 8.0 * t,
                    y_mm: 400.0,
                    radius_mm: 15.0,
                    vx_mm_s: 8.0,
                    vy_mm_s: 0.0,
                    id: k as u32,
                    flags: TRUE_OBSTACLE_VALID,
                };
            }
            g.evaluation = Evaluation {
                joint_state_sequence: seq,
                joint_state_stamp_ns: now,
                scenario_start_ns: start,
                grasp_stamp_ns: match t_grasp_s {
                    Some(tg) if grasped => start + (tg * 1e9) as u64,
                    _ => 0,
                },
                min_clearance_mm: 11.5,
                clearance_mm: 20.0 + t,
                ee_position_error_mm: (100.0 * (1.0 - t / 2.0)).max(0.5),
                ee_orientation_error_rad: 0.01,
                collisions: 0,
                flags: EVAL_ARM_KNOWN
                    | EVAL_CLEARANCE_VALID
                    | if grasped { EVAL_GRASPED } else { 0 },
                contacts: 0,
            };
            truth_pub.send(&g).expect("send ground truth");
            std::thread::sleep(Duration::from_millis(10));
        }
        seq
    });
    Fake {
        stop,
        handle: Some(handle),
    }
}

/// Writes an executable shell script `dir/name`.
pub fn script(dir: &Path, name: &str, body: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let path = dir.join(name);
    std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).expect("write script");
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    path
}

/// A fake child that records its arguments in `<name>.args`, then waits; on SIGINT
/// it writes `tick_compute.hgrm` and `summary.json` into its `--stats-dir` (if
/// given), as the daemon does, and exits 0. With
/// `ignore_sigint` it ignores SIGINT instead.
pub fn fake_child(dir: &Path, name: &str, ignore_sigint: bool) -> PathBuf {
    let on_int = if ignore_sigint {
        "trap '' INT".to_string()
    } else {
        format!(
            "trap 'if [ -n \"$stats\" ]; then mkdir -p \"$stats\"; echo fake > \"$stats/tick_compute.hgrm\"; echo \"{{\\\"fake\\\": true}}\" > \"$stats/summary.json\"; fi; echo \"fake {name} stopping\" >&2; exit 0' INT"
        )
    };
    script(
        dir,
        name,
        &format!(
            "echo \"$@\" > \"$(dirname \"$0\")/{name}.args\"\n\
             stats=\"\"\n\
             while [ $# -gt 0 ]; do if [ \"$1\" = \"--stats-dir\" ]; then stats=\"$2\"; fi; shift; done\n\
             echo \"fake {name} up\" >&2\n\
             {on_int}\n\
             while :; do sleep 0.05; done"
        ),
    )
}
