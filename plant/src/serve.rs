//! [`PlantLoop`]: a [`Guarded`] plant served over iceoryx2 on the calling thread, its
//! own node and ports, a [`Periodic`] at the plant's rate, one step and one
//! `JointState` per period.
//!
//! Per period: wake at the deadline, read the clock (`now`), offer every command
//! received since the last period (oldest first: with a second, bad publisher on
//! the service, keeping only the newest sample would let it hide the daemon's valid
//! command; `now` is read before the drain, and a command stamped during it leads by
//! microseconds, well inside the 1 ms tolerance), step by the time since the
//! previous period's `now`, publish the state stamped `now`. Nothing here allocates
//! or logs per period: the first refusal of each reason and the first IPC error are
//! logged once, the rest counted. On stop the plant holds and says so in a last
//! state; dead nodes of the prefix are reclaimed at start and at the end.
//!
//! The plant's description (`docs/interface.md` 3.7) is checked at start (a plant
//! whose own name, lengths or limits would be refused does not start), published
//! before the first state and again every [`DESCRIPTION_PERIOD_NS`], so a daemon
//! started later, or a restarted one, finds a fresh one.

use std::sync::atomic::{AtomicBool, Ordering};

use iceoryx2::prelude::{Config, ipc};
use pursuit_interface::cleanup::reclaim_with;
use pursuit_interface::plant_description::DESCRIPTION_PERIOD_NS;
use pursuit_interface::reject::FirstOfKind;
use pursuit_interface::transport::{self, InterfaceError};
use pursuit_interface::{
    Header, JointCommand, JointState, PlantDescription, Rejection, ServiceNames, ValidationParams,
};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::rt::{self, RtConfig, RtReport};
use pursuit_rt::timing::{Periodic, TimingError};

use crate::guard::{Counters, Guarded};
use crate::plant::Plant;

/// Why a plant loop could not start.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The iceoryx2 node, service or a port.
    #[error("{0}")]
    Interface(InterfaceError),
    /// The rate the periodic sleeper refused.
    #[error("rate: {0}")]
    Rate(TimingError),
    /// The plant's own description would be refused by a receiver.
    #[error("the plant's description is not valid: {0}")]
    Description(Rejection),
}

/// What a plant loop did.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantReport {
    /// Periods run (joint states published, the first and the last included).
    pub states: u64,
    /// Deadlines skipped because a wake-up came a whole period late.
    pub missed_deadlines: u64,
    /// Command counters.
    pub counters: Counters,
    /// Failed sends and receives.
    pub ipc_errors: u64,
    /// The real-time setup of the loop's thread.
    pub rt: RtReport,
}

/// Everything a plant loop needs besides the plant.
#[derive(Debug, Clone)]
pub struct LoopConfig {
    /// iceoryx2 config (prefix set: `pursuit_interface::iceoryx2_config`).
    pub iceoryx2: Config,
    /// Service names.
    pub names: ServiceNames,
    /// Node name (e.g. `sim-plant-arm`).
    pub node_name: String,
    /// Joint-state rate, Hz (1 kHz documented).
    pub rate_hz: f64,
    /// Real-time setup of the loop's thread, applied after its ports are open.
    pub rt: RtConfig,
}

/// A plant and the loop that serves it.
#[derive(Debug)]
pub struct PlantLoop<P> {
    plant: Guarded<P>,
    config: LoopConfig,
}

/// Counts an IPC error; logs the first.
fn ipc_error(node: &str, errors: &mut u64, e: &InterfaceError) {
    *errors += 1;
    if *errors == 1 {
        tracing::warn!("{node}: {e} (further IPC errors are counted, not logged)");
    }
}

impl<P: Plant> PlantLoop<P> {
    /// `plant` served with `config`.
    pub fn new(plant: Guarded<P>, config: LoopConfig) -> Self {
        Self { plant, config }
    }

    /// Runs on the calling thread until `stop`: opens the node and ports, applies
    /// the real-time setup, calls `ready` with what that achieved, then serves. Only
    /// the set-up can fail (afterwards IPC errors are counted in the report).
    pub fn run(
        self,
        stop: &AtomicBool,
        ready: impl FnOnce(&RtReport),
    ) -> Result<PlantReport, PlantError> {
        let Self {
            plant: mut arm,
            config: c,
        } = self;
        let node = transport::open_node::<ipc::Service>(&c.iceoryx2, &c.node_name)
            .map_err(PlantError::Interface)?;
        reclaim_with(&node);
        let commands = transport::subscriber::<_, JointCommand>(&node, &c.names)
            .map_err(PlantError::Interface)?;
        let states = transport::publisher::<_, JointState>(&node, &c.names)
            .map_err(PlantError::Interface)?;
        let descriptions = transport::publisher::<_, PlantDescription>(&node, &c.names)
            .map_err(PlantError::Interface)?;
        let mut description = arm.description(Header::new(std::process::id(), 1, monotonic_ns()));
        description
            .validate(description.header.stamp_ns, &ValidationParams::default())
            .map_err(PlantError::Description)?;
        let mut periodic = Periodic::new(c.rate_hz).map_err(PlantError::Rate)?;
        let rt = rt::apply(&c.rt);
        ready(&rt);

        let pid = std::process::id();
        let mut report = PlantReport {
            states: 0,
            missed_deadlines: 0,
            counters: Counters::default(),
            ipc_errors: 0,
            rt,
        };
        let mut logged = FirstOfKind::new();
        let node_name = c.node_name.as_str();
        let send = |report: &mut PlantReport, state: &JointState| {
            if let Err(e) = states.send(state) {
                ipc_error(node_name, &mut report.ipc_errors, &e);
            }
            report.states += 1;
        };
        let mut last_ns = monotonic_ns();
        let mut describe = |report: &mut PlantReport, now: u64| {
            description.header.sequence += 1;
            description.header.stamp_ns = now;
            if let Err(e) = descriptions.send(&description) {
                ipc_error(node_name, &mut report.ipc_errors, &e);
            }
        };
        describe(&mut report, last_ns);
        let mut described_ns = last_ns;
        arm.step(last_ns, 0.0);
        send(&mut report, &arm.state(Header::new(pid, 1, last_ns)));
        periodic.start_at(last_ns + periodic.period_ns());
        while !stop.load(Ordering::Relaxed) {
            let wake = periodic.wait();
            report.missed_deadlines += wake.missed;
            let now = monotonic_ns();
            let received = commands.for_each_new(|m| {
                if let Err(e) = arm.offer(now, m)
                    && logged.first(e.reason())
                {
                    tracing::warn!(
                        "{node_name}: command refused: {e} (first of this kind; further ones are counted)"
                    );
                }
            });
            if let Err(e) = received {
                ipc_error(node_name, &mut report.ipc_errors, &e);
            }
            let dt = now.saturating_sub(last_ns) as f64 / 1e9;
            last_ns = now;
            arm.step(now, dt);
            let state = arm.state(Header::new(pid, report.states + 1, now));
            send(&mut report, &state);
            if now.saturating_sub(described_ns) >= DESCRIPTION_PERIOD_NS {
                describe(&mut report, now);
                described_ns = now;
            }
        }
        // Hold still and say so in a last state.
        arm.stop();
        let state = arm.state(Header::new(pid, report.states + 1, monotonic_ns()));
        send(&mut report, &state);
        report.counters = *arm.counters();
        reclaim_with(&node);
        drop(commands);
        drop(states);
        drop(descriptions);
        drop(node);
        Ok(report)
    }
}
