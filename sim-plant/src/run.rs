//! Starting both halves, waiting for the stop, shutting down cleanly.
//!
//! Each half runs on its own thread with its own iceoryx2 node (`sim-plant-arm`,
//! `sim-plant-scene`) and ports, created on that thread (`ipc::Service` ports are
//! `!Send`). Both report set-up success before [`run`] logs the start-up facts; a
//! failure in either stops both and is returned. On stop (the flag, set by the
//! binary's SIGINT/SIGTERM handler or by `--duration`) the arm publishes a last,
//! holding state, both threads drop their ports and nodes, and
//! [`cleanup::last_one_out`] removes the prefix's last shared-memory files if no
//! other node uses the prefix (the policy every process shares).
//!
//! Every message sim-plant publishes carries `source_id` = its process id.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use pursuit_core::arm::ArmModel;
use pursuit_core::scenario::Scenario;
use pursuit_interface::cleanup::{self, Tidy};
use pursuit_interface::{ServiceNames, transport};
use pursuit_rt::cpus::{ProcessLayout, Role};
use pursuit_rt::rt::{RtConfig, RtReport};

use crate::arm::ArmParams;
use crate::arm_half::{ArmHalf, ArmReport};
use crate::config::PlantConfig;
use crate::scene::SceneSim;
use crate::scene_half::{SceneHalf, SceneReport};
pub use crate::startup::{Ready, RunError};

/// What to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The plant config (prefix already overridden by `--prefix`).
    pub config: PlantConfig,
    /// The scenario.
    pub scenario: Scenario,
    /// Run the arm half.
    pub arm: bool,
    /// Run the scene half.
    pub scene: bool,
    /// Stop after this long (from the end of start-up); `None`: until the stop flag.
    pub duration: Option<Duration>,
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The arm half, if it ran.
    pub arm: Option<ArmReport>,
    /// The scene half, if it ran.
    pub scene: Option<SceneReport>,
    /// Shared-memory tidying at exit.
    pub tidy: Tidy,
}

type Handle<R> = std::thread::JoinHandle<Option<R>>;

fn spawn<R: Send + 'static>(
    half: &'static str,
    stop: &Arc<AtomicBool>,
    tx: &mpsc::Sender<Result<Ready, RunError>>,
    body: impl FnOnce(&Arc<AtomicBool>, &mpsc::Sender<Result<Ready, RunError>>) -> Option<R>
    + Send
    + 'static,
) -> Result<Handle<R>, RunError> {
    let (stop, tx) = (Arc::clone(stop), tx.clone());
    std::thread::Builder::new()
        .name(format!("sim-plant-{half}"))
        .spawn(move || body(&stop, &tx))
        .map_err(|e| RunError::Thread {
            half,
            reason: e.to_string(),
        })
}

fn join<R>(half: &'static str, h: Option<Handle<R>>) -> Result<Option<R>, RunError> {
    match h {
        None => Ok(None),
        Some(h) => h.join().map_err(|_| RunError::Thread {
            half,
            reason: "panicked".into(),
        }),
    }
}

/// The halves `opts` asks for, built from the scenario and the config.
fn halves(
    opts: &RunOptions,
    ice: &iceoryx2::prelude::Config,
    names: &ServiceNames,
    arm_rt: RtConfig,
) -> Result<(Option<ArmHalf>, Option<SceneHalf>), RunError> {
    let (cfg, s) = (&opts.config, &opts.scenario);
    let arm = opts
        .arm
        .then(|| ArmParams::from_scenario(s, &cfg.arm))
        .transpose()?
        .map(|params| ArmHalf {
            params,
            rate_hz: cfg.arm.rate_hz,
            rt: arm_rt,
            config: ice.clone(),
            names: names.clone(),
        });
    let scene = if opts.scene {
        Some(SceneHalf {
            true_arm: ArmModel::new(&s.arm.lengths_mm).map_err(RunError::TrueArm)?,
            grasp_position_mm: s.grasp.position_mm,
            grasp_attitude_rad: s.grasp.attitude_rad,
            sim: SceneSim::from_scenario(s)?,
            rate_hz: scene_rate(opts),
            config: ice.clone(),
            names: names.clone(),
        })
    } else {
        None
    };
    Ok((arm, scene))
}

/// The scene's rate: the config's, else the scenario's sensor rate, Hz.
fn scene_rate(opts: &RunOptions) -> f64 {
    opts.config
        .scene
        .rate_hz
        .unwrap_or(opts.scenario.sensor.rate_hz)
}

/// The halves' threads, and what they reported at start-up.
struct Running {
    arm: Option<Handle<ArmReport>>,
    scene: Option<Handle<SceneReport>>,
    rt: Option<RtReport>,
    start_ns: Option<u64>,
}

impl Running {
    /// Spawns the halves and waits until each has reported its start-up; on a
    /// failure stops and joins what started and returns the first error.
    fn start(
        arm: Option<ArmHalf>,
        scene: Option<SceneHalf>,
        stop: &Arc<AtomicBool>,
    ) -> Result<Self, RunError> {
        let (tx, rx) = mpsc::channel();
        let mut me = Self {
            arm: None,
            scene: None,
            rt: None,
            start_ns: None,
        };
        let mut failure = None;
        if let Some(a) = arm {
            match spawn("arm", stop, &tx, move |stop, tx| a.run(stop, tx)) {
                Ok(h) => me.arm = Some(h),
                Err(e) => failure = Some(e),
            }
        }
        if let (Some(sc), None) = (scene, &failure) {
            match spawn("scene", stop, &tx, move |stop, tx| sc.run(stop, tx)) {
                Ok(h) => me.scene = Some(h),
                Err(e) => failure = Some(e),
            }
        }
        drop(tx);
        let expected = usize::from(me.arm.is_some()) + usize::from(me.scene.is_some());
        for _ in 0..expected {
            if failure.is_some() {
                break;
            }
            match rx.recv() {
                Ok(Ok(Ready::Arm { rt })) => me.rt = Some(rt),
                Ok(Ok(Ready::Scene { start_ns })) => me.start_ns = Some(start_ns),
                Ok(Err(e)) => failure = Some(e),
                Err(_) => {
                    failure = Some(RunError::Thread {
                        half: "arm or scene",
                        reason: "ended before start-up finished".into(),
                    })
                }
            }
        }
        match failure {
            None => Ok(me),
            Some(e) => {
                stop.store(true, Ordering::Relaxed);
                let _ = me.join();
                Err(e)
            }
        }
    }

    /// Joins both halves.
    fn join(self) -> Result<(Option<ArmReport>, Option<SceneReport>), RunError> {
        let arm = join("arm", self.arm);
        let scene = join("scene", self.scene);
        Ok((arm?, scene?))
    }
}

/// Runs the halves asked for until `stop` is set (or the duration passes).
pub fn run(opts: RunOptions, stop: &Arc<AtomicBool>) -> Result<RunReport, RunError> {
    if !opts.arm && !opts.scene {
        return Err(RunError::NothingToRun);
    }
    let cfg = &opts.config;
    let names = ServiceNames::new(&cfg.prefix)?;
    let ice =
        transport::iceoryx2_config(&names, cfg.iceoryx2_config.as_deref()).map_err(|source| {
            RunError::Interface {
                half: "config",
                source,
            }
        })?;
    let rt = cfg.rt_settings();
    // Before any thread: they inherit it.
    let layout = ProcessLayout::of(Role::Peer, &rt);
    let (arm, scene) = halves(&opts, &ice, &names, layout.pin(&rt.thread_config(None)))?;
    let running = match Running::start(arm, scene, stop) {
        Ok(r) => r,
        Err(e) => {
            let _ = cleanup::last_one_out(&ice, &names);
            return Err(e);
        }
    };
    log_start(
        &opts,
        scene_rate(&opts),
        running.rt.as_ref(),
        running.start_ns,
    );
    let deadline = opts.duration.map(|d| Instant::now() + d);
    while !stop.load(Ordering::Relaxed) {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            tracing::info!("duration reached, stopping");
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    stop.store(true, Ordering::Relaxed);
    let joined = running.join();
    drop(layout);
    let tidy = cleanup::last_one_out(&ice, &names);
    let (arm, scene) = joined?;
    let report = RunReport { arm, scene, tidy };
    log_end(&report);
    Ok(report)
}

fn log_start(opts: &RunOptions, scene_rate: f64, rt: Option<&RtReport>, start_ns: Option<u64>) {
    let c = &opts.config;
    let s = &opts.scenario;
    tracing::info!(
        "sim-plant pid {} prefix {:?}, scenario {} ({} joints, {} obstacles)",
        std::process::id(),
        c.prefix,
        s.name,
        s.arm.lengths_mm.len(),
        s.obstacles.len()
    );
    match rt {
        Some(rt) => tracing::info!(
            "arm: {} Hz, watchdog {} ms, lag {} ms, transport delay {} ms; rt: {rt}",
            c.arm.rate_hz,
            c.arm.watchdog_ms,
            c.arm.lag_time_constant_ms,
            c.arm.transport_delay_ms
        ),
        None => tracing::info!("arm: off (--no-arm)"),
    }
    match start_ns {
        Some(t0) => tracing::info!(
            "scene: {scene_rate} Hz, noise {} mm / {} rad, seed {}; scene time 0 = CLOCK_MONOTONIC {t0} ns",
            s.sensor.noise_mm,
            s.sensor.noise_rad,
            s.sensor.seed
        ),
        None => tracing::info!("scene: off (--no-scene)"),
    }
}

fn log_end(r: &RunReport) {
    if let Some(a) = &r.arm {
        let c = &a.counters;
        tracing::info!(
            "arm: {} states, {} missed deadlines, commands {} accepted / {} refused, clamped {} position / {} velocity, {} watchdog holds, {} IPC errors",
            a.states,
            a.missed_deadlines,
            c.accepted,
            c.refused,
            c.position_clamped,
            c.velocity_clamped,
            c.watchdog_holds,
            a.ipc_errors
        );
    }
    if let Some(s) = &r.scene {
        let e = &s.summary;
        let grasp = e
            .t_grasp_s
            .map_or_else(|| "no grasp".to_owned(), |t| format!("grasp at {t:.3} s"));
        tracing::info!(
            "scene: {} observations to t = {:.3} s, {} missed deadlines; {grasp}, min clearance {:.1} mm, min end-effector to obstacle centre {:.1} mm, {} collisions, {} joint states refused",
            s.observations,
            s.end_t_s,
            s.missed_deadlines,
            e.min_clearance_mm,
            e.min_ee_obstacle_mm,
            e.collisions,
            e.refused
        );
    }
    tracing::info!("shared memory: {}", r.tidy);
}
