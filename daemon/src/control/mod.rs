//! The control thread (docs/architecture.md, "daemon"): absolute deadlines at the
//! control rate; each tick receives the latest joint state and observation, takes a
//! new plan from the hand-off, steps the guidance, publishes one joint command and
//! pushes a [`TickRecord`].
//!
//! **No allocation, no lock, no log, no syscall in a tick** beyond the deadline sleep
//! and iceoryx2's receive/send: [`ControlLoop`] owns everything it touches,
//! preallocated; it talks to other threads only through wait-free structures (the
//! `triple_buffer` plan hand-off, the `rtrb` stats and event rings, atomics in
//! [`Shared`]) and iceoryx2's lock-free ports. It holds no `Mutex`. The test
//! `tests/no_alloc_tick.rs` runs real ticks under a counting allocator.

mod in_flight;
mod logic;
#[cfg(test)]
mod tests;

pub use logic::{
    ControlLogic, ControlParams, StepOutput, TICK_CLAMPED, TICK_COMMAND, TICK_HOLD,
    TICK_NEW_OBSERVATION, TICK_NEW_STATE, TICK_PLANT_CONNECTED, TICK_RESUMED, TICK_SCENE_FRESH,
    TickInput,
};

use std::sync::Arc;
use std::sync::atomic::Ordering;

use iceoryx2::prelude::*;
use pursuit_core::pipeline::PlanOutcome;
use pursuit_interface::{
    InterfaceError, JointCommand, JointState, LatestPublisher, LatestSubscriber, Observation,
    ServiceNames, publisher, subscriber,
};

use crate::shared::Shared;
use crate::stats::{TickRecord, TickSink};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::handoff;
use pursuit_rt::timing::{Periodic, Wake};

/// The control thread's state: ports, logic, sinks. Build it on the thread that
/// runs it (iceoryx2 ports are `!Send`).
#[derive(Debug)]
pub struct ControlLoop {
    logic: ControlLogic,
    state_sub: LatestSubscriber<ipc::Service, JointState>,
    obs_sub: LatestSubscriber<ipc::Service, Observation>,
    cmd_pub: LatestPublisher<ipc::Service, JointCommand>,
    plans: handoff::Reader<PlanOutcome>,
    sink: TickSink,
    shared: Arc<Shared>,
    tick: u64,
    prev_woke_ns: Option<u64>,
    last_output: StepOutput,
    // Dropped last, after its ports.
    _node: Node<ipc::Service>,
}

impl ControlLoop {
    /// Opens the ports on `node` under `names`.
    pub fn new(
        node: Node<ipc::Service>,
        names: &ServiceNames,
        logic: ControlLogic,
        plans: handoff::Reader<PlanOutcome>,
        sink: TickSink,
        shared: Arc<Shared>,
    ) -> Result<Self, InterfaceError> {
        Ok(Self {
            state_sub: subscriber(&node, names)?,
            obs_sub: subscriber(&node, names)?,
            cmd_pub: publisher(&node, names)?,
            logic,
            plans,
            sink,
            shared,
            tick: 0,
            prev_woke_ns: None,
            last_output: StepOutput::default(),
            _node: node,
        })
    }

    /// The logic (phase, guidance).
    pub fn logic(&self) -> &ControlLogic {
        &self.logic
    }

    /// What the last tick decided.
    pub fn last_output(&self) -> &StepOutput {
        &self.last_output
    }

    /// Ticks run.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// One tick after the wake-up `wake`. Allocation-free, lock-free.
    pub fn tick(&mut self, wake: &Wake) {
        let hold_requested = self.shared.hold_requested.load(Ordering::Relaxed);
        // Every sample drained is validated (and counted if bad), oldest first; the
        // newest valid one wins. Each is checked against the clock read when it is
        // taken (docs/interface.md asks the same of a plant): with one reading per
        // tick, a sample stamped while a long drain or a preemption delayed us would
        // look further ahead than the 1 ms future tolerance and be refused as
        // `stamp_in_future` although it is genuine (tests/fault_hostile.rs saw one).
        let mut pre = StepOutput::default();
        let logic = &mut self.logic;
        let r = self
            .state_sub
            .for_each_new(|m| logic.offer_state(monotonic_ns(), m, &mut pre));
        if let Err(e) = r {
            self.logic.io_error(&e);
        }
        let logic = &mut self.logic;
        let r = self
            .obs_sub
            .for_each_new(|m| logic.offer_observation(monotonic_ns(), m, &mut pre));
        if let Err(e) = r {
            self.logic.io_error(&e);
        }
        let now = monotonic_ns();
        let plan = self.plans.take_new();
        let out = self.logic.decide(
            &TickInput {
                now_ns: now,
                state: None,
                observation: None,
                plan,
                hold_requested,
            },
            pre,
        );
        let mut rec = TickRecord::new(self.tick);
        if let Some(mut cmd) = out.command {
            cmd.header.stamp_ns = monotonic_ns();
            if let Err(e) = self.cmd_pub.send(&cmd) {
                self.logic.io_error(&e);
            }
            rec.obs_to_cmd_ns = TickRecord::opt(
                out.new_obs_stamp_ns
                    .map(|s| cmd.header.stamp_ns.saturating_sub(s)),
            );
        }
        let done = monotonic_ns();
        rec.wake_lateness_ns = wake.lateness_ns;
        rec.tick_compute_ns = done.saturating_sub(wake.woke_ns);
        rec.period_ns = TickRecord::opt(self.prev_woke_ns.map(|p| wake.woke_ns.saturating_sub(p)));
        rec.obs_age_ns = TickRecord::opt(out.obs_age_ns);
        rec.cmd_to_state_ns = TickRecord::opt(out.cmd_to_state_ns);
        rec.missed = wake.missed;
        rec.flags = out.flags;
        self.sink.push(rec);
        self.prev_woke_ns = Some(wake.woke_ns);
        self.last_output = out;
        self.tick += 1;
        self.shared.ticks.fetch_add(1, Ordering::Relaxed);
        if wake.missed > 0 {
            self.shared
                .missed_deadlines
                .fetch_add(wake.missed, Ordering::Relaxed);
        }
    }

    /// Ticks on `periodic`'s deadlines until a stop is requested.
    pub fn run(&mut self, periodic: &mut Periodic) {
        while !self.shared.stopping() {
            let wake = periodic.wait();
            if self.shared.stopping() {
                break;
            }
            self.tick(&wake);
        }
    }

    /// Publishes the final `HOLD` command (if a plant was ever seen); returns it.
    pub fn send_final_hold(&mut self) -> Option<JointCommand> {
        let cmd = self.logic.final_hold(monotonic_ns())?;
        if let Err(e) = self.cmd_pub.send(&cmd) {
            self.logic.io_error(&e);
        }
        Some(cmd)
    }
}
