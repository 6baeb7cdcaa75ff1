//! The arm thread: its own iceoryx2 node and ports, a [`Periodic`] at `arm.rate_hz`,
//! one [`ArmSim`] step and one `JointState` per period.
//!
//! Per period: wake at the deadline, take the newest `JointCommand` (latest value,
//! never a queue), read the clock (`now`, `CLOCK_MONOTONIC` ns), offer the command,
//! step the arm by the time since the previous period's `now`, publish the state
//! stamped `now`. Nothing here
//! allocates or logs per period; the first refusal of each reason and the first IPC
//! error are logged once.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;

use iceoryx2::prelude::{Config, ipc};
use pursuit_interface::{Header, JointCommand, JointState, ServiceNames, transport};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::rt::{RtConfig, RtReport};
use pursuit_rt::timing::Periodic;

use crate::arm::{ArmCounters, ArmParams, ArmSim};
use crate::run::{Ready, RunError};

/// iceoryx2 node name of the arm half.
pub const ARM_NODE: &str = "sim-plant-arm";

/// What the arm half did.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmReport {
    /// Periods run (joint states published, including the first and the last).
    pub states: u64,
    /// Deadlines skipped because a wake-up came a whole period late.
    pub missed_deadlines: u64,
    /// Command counters.
    pub counters: ArmCounters,
    /// Failed sends and receives.
    pub ipc_errors: u64,
    /// The real-time setup of the arm thread.
    pub rt: RtReport,
}

/// Everything the arm thread needs.
#[derive(Debug, Clone)]
pub struct ArmHalf {
    /// The arm.
    pub params: ArmParams,
    /// Rate, Hz.
    pub rate_hz: f64,
    /// Real-time setup for this thread.
    pub rt: RtConfig,
    /// iceoryx2 config (prefix set).
    pub config: Config,
    /// Service names.
    pub names: ServiceNames,
}

fn interface<T>(r: Result<T, transport::InterfaceError>) -> Result<T, RunError> {
    r.map_err(|source| RunError::Interface {
        half: "arm",
        source,
    })
}

impl ArmHalf {
    /// Runs until `stop`; reports set-up success or failure on `ready` first.
    pub fn run(
        self,
        stop: &Arc<AtomicBool>,
        ready: &Sender<Result<Ready, RunError>>,
    ) -> Option<ArmReport> {
        let setup = (|| {
            let node = interface(transport::open_node::<ipc::Service>(&self.config, ARM_NODE))?;
            node.try_cleanup_dead_nodes();
            let commands = interface(transport::subscriber::<_, JointCommand>(&node, &self.names))?;
            let states = interface(transport::publisher::<_, JointState>(&node, &self.names))?;
            let periodic = Periodic::new(self.rate_hz).map_err(|source| RunError::Rate {
                half: "arm",
                source,
            })?;
            Ok((node, commands, states, periodic))
        })();
        let (node, commands, states, mut periodic) = match setup {
            Ok(s) => s,
            Err(e) => {
                let _ = ready.send(Err(e));
                return None;
            }
        };
        let rt = pursuit_rt::rt::apply(&self.rt);
        let _ = ready.send(Ok(Ready::Arm { rt: rt.clone() }));

        let pid = std::process::id();
        let mut arm = ArmSim::new(self.params);
        let mut report = ArmReport {
            states: 0,
            missed_deadlines: 0,
            counters: ArmCounters::default(),
            ipc_errors: 0,
            rt,
        };
        let mut logged = [false; 16];
        let send = |report: &mut ArmReport, state: &JointState| {
            if let Err(e) = states.send(state) {
                report.ipc_errors += 1;
                if report.ipc_errors == 1 {
                    tracing::warn!("arm: {e} (further IPC errors are counted, not logged)");
                }
            }
            report.states += 1;
        };
        let mut last_ns = monotonic_ns();
        arm.step(last_ns, 0.0);
        send(&mut report, &arm.state(Header::new(pid, 1, last_ns)));
        periodic.start_at(last_ns + periodic.period_ns());
        while !stop.load(Ordering::Relaxed) {
            let wake = periodic.wait();
            report.missed_deadlines += wake.missed;
            // Every drained command is offered, oldest first: with a second (bad)
            // publisher on the service, keeping only the newest sample would let it
            // hide the daemon's valid command. `now` is read before the drain; a
            // command stamped during it leads by microseconds (1 ms tolerance).
            let now = monotonic_ns();
            let received = commands.for_each_new(|m| {
                if let Err(e) = arm.offer(now, m) {
                    let code = crate::arm::reason_code(e.reason());
                    if !logged[code] {
                        logged[code] = true;
                        tracing::warn!(
                            "arm: command refused: {e} (first of this kind; further ones are counted)"
                        );
                    }
                }
            });
            if let Err(e) = received {
                report.ipc_errors += 1;
                if report.ipc_errors == 1 {
                    tracing::warn!("arm: {e} (further IPC errors are counted, not logged)");
                }
            }
            let dt = now.saturating_sub(last_ns) as f64 / 1e9;
            last_ns = now;
            arm.step(now, dt);
            let state = arm.state(Header::new(pid, report.states + 1, now));
            send(&mut report, &state);
        }
        // Hold still and say so in a last state.
        arm.stop();
        let now = monotonic_ns();
        let state = arm.state(Header::new(pid, report.states + 1, now));
        send(&mut report, &state);
        report.counters = *arm.counters();
        node.try_cleanup_dead_nodes();
        drop(commands);
        drop(states);
        drop(node);
        Some(report)
    }
}
