//! The scene thread: its own iceoryx2 node and ports, a [`Periodic`] at the sensor
//! rate, one `Observation` and one `GroundTruth` per period.
//!
//! **Scene time.** `t = (now - start) / 1e9` s, where `start` is the `CLOCK_MONOTONIC`
//! time at which the scene half published its first observation (so the first
//! observation is at `t = 0`, as in the offline simulator) and `now` is the wake-up
//! time of the period, which is also the stamp of that period's observation and
//! ground truth. `Evaluation::scenario_start_ns` carries `start`; the time to grasp
//! is `grasp_stamp_ns - scenario_start_ns`.
//!
//! Each period: take the newest `JointState` (from this process's arm or any other
//! plant on the prefix) and offer it to the [`Evaluator`], publish the noisy
//! observation at `t`, evaluate the newest state against the truth at that state's
//! own time, publish the ground truth at `t` with the evaluation.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;

use iceoryx2::prelude::{Config, Node, ipc};
use pursuit_core::arm::ArmModel;
use pursuit_interface::cleanup::reclaim_with;
use pursuit_interface::reject::FirstOfKind;
use pursuit_interface::{
    GroundTruth, Header, JointState, LatestPublisher, LatestSubscriber, Observation, ServiceNames,
    transport,
};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::timing::Periodic;

use crate::evaluate::{EvalSummary, Evaluator};
use crate::scene::SceneSim;
use crate::startup::{Ready, RunError};

/// iceoryx2 node name of the scene half.
pub const SCENE_NODE: &str = "sim-plant-scene";

/// What the scene half did.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneReport {
    /// Observations published.
    pub observations: u64,
    /// Deadlines skipped because a wake-up came a whole period late.
    pub missed_deadlines: u64,
    /// `CLOCK_MONOTONIC` ns of scene time 0.
    pub start_ns: u64,
    /// Scene time at the end, s.
    pub end_t_s: f64,
    /// The evaluation.
    pub summary: EvalSummary,
    /// Failed sends and receives.
    pub ipc_errors: u64,
}

/// Everything the scene thread needs.
#[derive(Debug, Clone)]
pub struct SceneHalf {
    /// The true arm (the scenario's `arm.lengths_mm`), for the evaluation.
    pub true_arm: ArmModel,
    /// Grasp position tolerance, mm (the scenario's `grasp.position_mm`).
    pub grasp_position_mm: f64,
    /// Grasp attitude tolerance, rad (the scenario's `grasp.attitude_rad`).
    pub grasp_attitude_rad: f64,
    /// Object, obstacles, noise.
    pub sim: SceneSim,
    /// Rate, Hz.
    pub rate_hz: f64,
    /// iceoryx2 config (prefix set).
    pub config: Config,
    /// Service names.
    pub names: ServiceNames,
}

fn interface<T>(r: Result<T, transport::InterfaceError>) -> Result<T, RunError> {
    r.map_err(|source| RunError::Interface {
        half: "scene",
        source,
    })
}

fn count_error(errors: &mut u64, e: &transport::InterfaceError) {
    *errors += 1;
    if *errors == 1 {
        tracing::warn!("scene: {e} (further IPC errors are counted, not logged)");
    }
}

/// The scene thread's node, ports and sleeper.
struct Ports {
    node: Node<ipc::Service>,
    states: LatestSubscriber<ipc::Service, JointState>,
    observations: LatestPublisher<ipc::Service, Observation>,
    truths: LatestPublisher<ipc::Service, GroundTruth>,
    periodic: Periodic,
}

impl SceneHalf {
    /// Opens the node (reclaiming dead ones) and the ports; the sleeper at the rate.
    fn open(&self) -> Result<Ports, RunError> {
        let node = interface(transport::open_node::<ipc::Service>(
            &self.config,
            SCENE_NODE,
        ))?;
        reclaim_with(&node);
        Ok(Ports {
            states: interface(transport::subscriber(&node, &self.names))?,
            observations: interface(transport::publisher(&node, &self.names))?,
            truths: interface(transport::publisher(&node, &self.names))?,
            periodic: Periodic::new(self.rate_hz).map_err(|source| RunError::Rate {
                half: "scene",
                source,
            })?,
            node,
        })
    }

    /// Runs until `stop`; reports set-up success or failure on `ready` first.
    pub fn run(
        self,
        stop: &Arc<AtomicBool>,
        ready: &Sender<Result<Ready, RunError>>,
    ) -> Option<SceneReport> {
        let setup = self.open();
        let Ports {
            node,
            states,
            observations,
            truths,
            mut periodic,
        } = match setup {
            Ok(s) => s,
            Err(e) => {
                let _ = ready.send(Err(e));
                return None;
            }
        };
        let start = monotonic_ns();
        let mut evaluator = Evaluator::new(
            self.true_arm,
            self.grasp_position_mm,
            self.grasp_attitude_rad,
            start,
        );
        let _ = ready.send(Ok(Ready::Scene { start_ns: start }));

        let pid = std::process::id();
        let mut sim = self.sim;
        let mut report = SceneReport {
            observations: 0,
            missed_deadlines: 0,
            start_ns: start,
            end_t_s: 0.0,
            summary: evaluator.summary(),
            ipc_errors: 0,
        };
        let mut logged = FirstOfKind::new();
        let mut grasp_logged = false;
        let mut seq = 0u64;
        let mut now = start;
        periodic.start_at(start + periodic.period_ns());
        loop {
            let t = now.saturating_sub(start) as f64 / 1e9;
            // Every drained state is offered (a second publisher must not hide the
            // plant's); the clock after the receive: no stamp can be ahead of it.
            let received = states.for_each_new(|m| {
                if let Err(e) = evaluator.offer_state(monotonic_ns(), m)
                    && logged.first(e.reason())
                {
                    tracing::warn!(
                        "scene: joint state refused: {e} (first of this kind; further ones are counted)"
                    );
                }
            });
            if let Err(e) = received {
                count_error(&mut report.ipc_errors, &e);
            }
            seq += 1;
            let obs = sim.observe(t, Header::new(pid, seq, now));
            if let Err(e) = observations.send(&obs) {
                count_error(&mut report.ipc_errors, &e);
            }
            report.observations += 1;
            let evaluation = evaluator.evaluate(now, sim.scene());
            let truth = sim.ground_truth(t, Header::new(pid, seq, now), evaluation);
            if let Err(e) = truths.send(&truth) {
                count_error(&mut report.ipc_errors, &e);
            }
            if !grasp_logged && let Some(tg) = evaluator.summary().t_grasp_s {
                grasp_logged = true;
                tracing::info!("scene: grasp at scene time {tg:.3} s");
            }
            report.end_t_s = t;
            if stop.load(Ordering::Relaxed) {
                break;
            }
            let wake = periodic.wait();
            report.missed_deadlines += wake.missed;
            now = wake.woke_ns;
        }
        report.summary = evaluator.summary();
        reclaim_with(&node);
        drop(states);
        drop(observations);
        drop(truths);
        drop(node);
        Some(report)
    }
}
