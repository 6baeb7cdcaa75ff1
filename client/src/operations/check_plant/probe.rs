//! The checker's end of the contract: a JointState subscriber, a JointCommand
//! publisher (source id = our pid, sequence from 1) and a DaemonStatus subscriber, and
//! a loop that sends commands at 1 kHz while recording every joint state it sees.

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use iceoryx2::prelude::{Node, ipc};
use pursuit_interface::{
    DaemonStatus, Header, JointCommand, JointState, LatestPublisher, LatestSubscriber,
    PlantDescription, ServiceNames, ValidationParams, iceoryx2_config, open_node, publisher,
    subscriber,
};

use crate::link::iceoryx2_config_file;
use pursuit_rt::clock::monotonic_ns;

/// Period of the checker's command stream, ns (the daemon's default rate, 1 kHz).
pub const COMMAND_PERIOD_NS: u64 = 1_000_000;
/// Pause between two polls of the joint-state subscriber (well under a 1 kHz period).
pub const POLL_PAUSE: Duration = Duration::from_micros(50);

/// A joint state and when the checker received it.
#[derive(Debug, Clone, Copy)]
pub struct Got {
    /// The raw message, as published.
    pub state: JointState,
    /// Receive time, `CLOCK_MONOTONIC` ns.
    pub at_ns: u64,
}

/// The checker's ports under one prefix.
#[derive(Debug)]
pub struct Probe {
    _node: Node<ipc::Service>,
    states: LatestSubscriber<ipc::Service, JointState>,
    commands: LatestPublisher<ipc::Service, JointCommand>,
    status: LatestSubscriber<ipc::Service, DaemonStatus>,
    descriptions: LatestSubscriber<ipc::Service, PlantDescription>,
    pid: u32,
    sequence: u64,
    /// `(sequence, stamp_ns)` of every command sent, in order.
    pub sent: Vec<(u64, u64)>,
    /// The newest joint state seen.
    pub last: Option<Got>,
}

impl Probe {
    /// Opens the node `pursuit-check-plant` and its ports under `prefix`.
    pub fn open(prefix: &str) -> Result<Self> {
        let names = ServiceNames::new(prefix).context("--prefix")?;
        let file = iceoryx2_config_file();
        let config = iceoryx2_config(&names, file.as_deref())?;
        let node = open_node::<ipc::Service>(&config, "pursuit-check-plant")?;
        node.try_cleanup_dead_nodes();
        Ok(Self {
            states: subscriber(&node, &names)?,
            commands: publisher(&node, &names)?,
            status: subscriber(&node, &names)?,
            descriptions: subscriber(&node, &names)?,
            _node: node,
            pid: std::process::id(),
            sequence: 0,
            sent: Vec::new(),
            last: None,
        })
    }

    /// The pid of a daemon publishing a valid (fresh) status within `wait`, if any.
    pub fn live_daemon(&self, wait: Duration) -> Result<Option<u32>> {
        let t0 = Instant::now();
        while t0.elapsed() < wait {
            if let Some(r) = self.status.latest()? {
                if let Ok(s) = r
                    .message
                    .validate(monotonic_ns(), &ValidationParams::default())
                {
                    return Ok(Some(s.pid));
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Ok(None)
    }

    /// Every plant description that arrives within `window`, with its receive time
    /// (the one iceoryx2 keeps as history first, if any). Keeps polling the joint
    /// states meanwhile, so the next clause starts from a fresh one.
    pub fn descriptions(&mut self, window: Duration) -> Result<Vec<(PlantDescription, u64)>> {
        let mut out = Vec::new();
        let t0 = Instant::now();
        while t0.elapsed() < window {
            self.descriptions
                .for_each_new(|d| out.push((*d, monotonic_ns())))?;
            self.poll()?;
            std::thread::sleep(POLL_PAUSE);
        }
        Ok(out)
    }

    /// The newest joint state, if a new one arrived.
    pub fn poll(&mut self) -> Result<Option<Got>> {
        let got = self.states.latest()?.map(|r| Got {
            state: r.message,
            at_ns: monotonic_ns(),
        });
        if got.is_some() {
            self.last = got;
        }
        Ok(got)
    }

    /// A command of this protocol version for `joint_count` joints, the next sequence
    /// and stamped now; not sent.
    pub fn command(
        &mut self,
        joint_count: u32,
        position: &[f64],
        velocity: &[f64],
    ) -> JointCommand {
        self.sequence += 1;
        let mut c = JointCommand {
            header: Header::new(self.pid, self.sequence, monotonic_ns()),
            joint_count,
            ..JointCommand::default()
        };
        c.position_rad[..position.len()].copy_from_slice(position);
        c.velocity_rad_s[..velocity.len()].copy_from_slice(velocity);
        c
    }

    /// Sends `c` and remembers its sequence and stamp.
    pub fn send(&mut self, c: &JointCommand) -> Result<()> {
        self.commands.send(c)?;
        self.sent.push((c.header.sequence, c.header.stamp_ns));
        Ok(())
    }

    /// For up to `duration`: every [`COMMAND_PERIOD_NS`] asks `command` (given the
    /// probe and the newest state) for a command to send (`None`: send nothing), and
    /// records every joint state; stops early when `done` returns true for a state.
    pub fn drive(
        &mut self,
        duration: Duration,
        mut command: impl FnMut(&mut Probe) -> Option<JointCommand>,
        mut done: impl FnMut(&Got) -> bool,
    ) -> Result<Vec<Got>> {
        let mut seen = Vec::new();
        let t0 = Instant::now();
        let mut next_ns = monotonic_ns();
        while t0.elapsed() < duration {
            if monotonic_ns() >= next_ns {
                next_ns += COMMAND_PERIOD_NS;
                if let Some(c) = command(self) {
                    self.send(&c)?;
                }
            }
            if let Some(g) = self.poll()? {
                seen.push(g);
                if done(&g) {
                    break;
                }
            }
            std::thread::sleep(POLL_PAUSE);
        }
        Ok(seen)
    }

    /// Records joint states for `duration` without commanding.
    pub fn listen(&mut self, duration: Duration) -> Result<Vec<Got>> {
        self.drive(duration, |_| None, |_| false)
    }
}
