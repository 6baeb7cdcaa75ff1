//! [`Guarded`]: a [`Plant`] behind the plant's duties of `docs/interface.md` 3.2,
//! pure (no clock, no I/O: time comes in as `now_ns`) and allocation-free after
//! construction.
//!
//! - **Validate** every command with the interface's rules (version, joint count,
//!   flags, finite and in range, sequence increasing per source); a refused one is
//!   counted by reason and flagged `COMMAND_REFUSED`, and the previous command still
//!   applies.
//! - A valid one waits `transport_delay` (0 for a real arm; a simulated delay line,
//!   [`DelayRing`]), then takes effect: targets clamped to the joint limits
//!   (`POSITION_CLAMPED`), feedforward velocities to the speed limits
//!   (`VELOCITY_CLAMPED`), both counted; `HOLD` holds (`HOLDING_REQUESTED`). The
//!   next joint state **echoes** its sequence and stamp.
//! - **One commander at a time**: the source of the newest valid command commands
//!   the plant; a valid command from another source while that one's newest command
//!   is younger than the watchdog is refused (`second_commander`, counted and
//!   flagged like every refusal). Once the commander has been silent for a watchdog
//!   period another source may take over (a restarted daemon).
//! - **Watchdog**: when the newest valid command's stamp is older than `watchdog`
//!   (or none has come yet) the plant holds at zero velocity with
//!   `HOLDING_WATCHDOG`, the commands still in the delay line are dropped, and the
//!   hold is counted (holds before the first command are not). The next valid,
//!   fresh command resumes.

use pursuit_interface::plant_to_daemon::{
    JOINT_STATE_COMMAND_REFUSED, JOINT_STATE_HOLDING_REQUESTED, JOINT_STATE_HOLDING_WATCHDOG,
    JOINT_STATE_POSITION_CLAMPED, JOINT_STATE_VELOCITY_CLAMPED,
};
use pursuit_interface::reject::REJECT_COUNTER_SLOTS;
use pursuit_interface::{
    Header, JointCommand, JointState, MAX_JOINTS, PlantDescription, Rejection, SequenceTracker,
    ValidJointCommand, ValidationParams, bits,
};

use crate::delay::DelayRing;
use crate::plant::{Plant, Target};

/// The contract's parameters, with units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardParams {
    /// Command watchdog, ns. Documented default 10 ms.
    pub watchdog_ns: u64,
    /// Transport delay from receiving a command to its taking effect, ns. 0 for a
    /// real arm.
    pub transport_delay_ns: u64,
    /// Capacity of the delay line, commands: `delay / period + 2` never overflows.
    pub delay_slots: usize,
    /// Acceptance ranges of incoming commands (the interface's defaults).
    pub validation: ValidationParams,
}

impl GuardParams {
    /// The documented defaults (10 ms watchdog, no delay) at a plant rate of
    /// `rate_hz`.
    pub fn new(watchdog_ms: f64, transport_delay_ms: f64, rate_hz: f64) -> Self {
        Self {
            watchdog_ns: ms_to_ns(watchdog_ms),
            transport_delay_ns: ms_to_ns(transport_delay_ms),
            delay_slots: (transport_delay_ms * rate_hz / 1000.0).ceil().max(0.0) as usize + 2,
            validation: ValidationParams::default(),
        }
    }
}

impl Default for GuardParams {
    fn default() -> Self {
        Self::new(DEFAULT_WATCHDOG_MS, 0.0, 1000.0)
    }
}

/// The documented command watchdog (`docs/interface.md` 3.2 (3)), ms.
pub const DEFAULT_WATCHDOG_MS: f64 = 10.0;

/// Milliseconds to nanoseconds (negative: 0).
pub fn ms_to_ns(ms: f64) -> u64 {
    (ms * 1.0e6).round().max(0.0) as u64
}

/// Counters since start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    /// Valid commands accepted.
    pub accepted: u64,
    /// Commands refused (any reason).
    pub refused: u64,
    /// Refusals by reason, indexed by `RejectReason::index` (docs/interface.md 4).
    pub refused_by_reason: [u64; REJECT_COUNTER_SLOTS],
    /// Commands that took effect with their target position clamped to the limits.
    pub position_clamped: u64,
    /// Commands that took effect with their feedforward clamped to the speed limits.
    pub velocity_clamped: u64,
    /// Watchdog holds started after commands had been followed.
    pub watchdog_holds: u64,
    /// Commands dropped from a full delay line (expected 0).
    pub delay_overflows: u64,
}

/// What the plant follows, as the contract sees it (for the flags).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Following {
    /// Nothing: watchdog hold (or no command yet).
    Nothing,
    /// A `HOLD` command.
    Hold,
    /// A target.
    Target,
}

/// A plant behind the interface's rules (see the module docs).
#[derive(Debug, Clone)]
pub struct Guarded<P> {
    plant: P,
    p: GuardParams,
    tracker: SequenceTracker,
    ring: DelayRing,
    following: Following,
    /// Stamp of the newest valid command received, ns.
    newest_stamp_ns: Option<u64>,
    /// Source id of the newest valid command (the commander).
    commander: Option<u32>,
    /// Echo of the last command that took effect (sequence, stamp).
    applied: Option<(u64, u64)>,
    watchdog_holding: bool,
    position_clamped: bool,
    velocity_clamped: bool,
    last_refused: bool,
    counters: Counters,
}

impl<P: Plant> Guarded<P> {
    /// `plant` (holding still at its initial angles) behind the rules `p`.
    pub fn new(plant: P, p: GuardParams) -> Self {
        Self {
            plant,
            tracker: SequenceTracker::new(),
            ring: DelayRing::new(p.delay_slots),
            following: Following::Nothing,
            newest_stamp_ns: None,
            commander: None,
            applied: None,
            watchdog_holding: true,
            position_clamped: false,
            velocity_clamped: false,
            last_refused: false,
            counters: Counters::default(),
            p,
        }
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The parameters.
    pub fn params(&self) -> &GuardParams {
        &self.p
    }

    /// Counters since start.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// `JOINT_STATE_*` flags now.
    pub fn flags(&self) -> u32 {
        let requested = self.following == Following::Hold;
        bits(&[
            (self.watchdog_holding, JOINT_STATE_HOLDING_WATCHDOG),
            (
                !self.watchdog_holding && requested,
                JOINT_STATE_HOLDING_REQUESTED,
            ),
            (self.position_clamped, JOINT_STATE_POSITION_CLAMPED),
            (self.velocity_clamped, JOINT_STATE_VELOCITY_CLAMPED),
            (self.last_refused, JOINT_STATE_COMMAND_REFUSED),
        ])
    }

    /// Takes a received command: validates it (at `now_ns`) and queues it for the
    /// transport delay. A refusal is counted and returned (the caller may log the
    /// first of each reason); the previous command keeps applying.
    pub fn offer(&mut self, now_ns: u64, raw: &JointCommand) -> Result<(), Rejection> {
        let joints = self.plant.limits().joint_count;
        let checked = raw
            .validate(now_ns, &self.p.validation, Some(joints))
            .and_then(|c| self.one_commander(now_ns, c.header.source_id).map(|()| c))
            .and_then(|c| self.tracker.accept(&c.header).map(|_| c));
        match checked {
            Ok(c) => {
                self.last_refused = false;
                self.counters.accepted += 1;
                self.newest_stamp_ns = Some(c.header.stamp_ns);
                self.commander = Some(c.header.source_id);
                let before = self.ring.dropped();
                self.ring
                    .push(now_ns.saturating_add(self.p.transport_delay_ns), c);
                self.counters.delay_overflows += self.ring.dropped() - before;
                Ok(())
            }
            Err(e) => {
                self.last_refused = true;
                self.counters.refused += 1;
                self.counters.refused_by_reason[e.reason().index()] += 1;
                Err(e)
            }
        }
    }

    /// The source commanding the plant (of the newest valid command), if any.
    pub fn commander(&self) -> Option<u32> {
        self.commander
    }

    /// Refuses `source_id` while another source commands (see the module docs).
    fn one_commander(&self, now_ns: u64, source_id: u32) -> Result<(), Rejection> {
        match (self.commander, self.newest_stamp_ns) {
            (Some(commander), Some(stamp))
                if commander != source_id && now_ns.saturating_sub(stamp) <= self.p.watchdog_ns =>
            {
                Err(Rejection::SecondCommander {
                    source_id,
                    commander,
                    watchdog_ns: self.p.watchdog_ns,
                })
            }
            _ => Ok(()),
        }
    }

    /// Advances the plant by `dt` s to `now_ns`: the watchdog, the release of due
    /// commands, then [`Plant::step`].
    pub fn step(&mut self, now_ns: u64, dt: f64) {
        let fresh = self
            .newest_stamp_ns
            .is_some_and(|s| now_ns.saturating_sub(s) <= self.p.watchdog_ns);
        if !fresh {
            if !self.watchdog_holding {
                self.watchdog_holding = true;
                self.counters.watchdog_holds += 1;
            }
            self.ring.clear();
            self.hold_for_watchdog();
        } else if let Some(c) = self.ring.pop_due(now_ns) {
            self.take_effect(&c);
            self.watchdog_holding = false;
        }
        self.plant.step(now_ns, dt);
    }

    /// Holds still from now on (shutdown): `HOLDING_WATCHDOG`, pending commands
    /// dropped, [`Plant::stop`].
    pub fn stop(&mut self) {
        self.ring.clear();
        self.following = Following::Nothing;
        self.newest_stamp_ns = None;
        self.watchdog_holding = true;
        self.plant.stop();
    }

    fn hold_for_watchdog(&mut self) {
        if self.following != Following::Nothing {
            self.plant.command(&Target::Hold);
        }
        self.following = Following::Nothing;
        self.position_clamped = false;
        self.velocity_clamped = false;
    }

    fn take_effect(&mut self, c: &ValidJointCommand) {
        self.applied = Some((c.header.sequence, c.header.stamp_ns));
        if c.hold {
            self.following = Following::Hold;
            self.position_clamped = false;
            self.velocity_clamped = false;
            self.plant.command(&Target::Hold);
            return;
        }
        let l = *self.plant.limits();
        let mut position_rad = [0.0; MAX_JOINTS];
        let mut velocity_rad_s = [0.0; MAX_JOINTS];
        let (mut pc, mut vc) = (false, false);
        for i in 0..l.joint_count {
            let vmax = l.max_velocity_rad_s[i];
            position_rad[i] = c.position_rad[i].clamp(l.min_rad[i], l.max_rad[i]);
            velocity_rad_s[i] = c.velocity_rad_s[i].clamp(-vmax, vmax);
            pc |= position_rad[i] != c.position_rad[i];
            vc |= velocity_rad_s[i] != c.velocity_rad_s[i];
        }
        self.position_clamped = pc;
        self.velocity_clamped = vc;
        self.counters.position_clamped += u64::from(pc);
        self.counters.velocity_clamped += u64::from(vc);
        self.following = Following::Target;
        self.plant.command(&Target::Move {
            position_rad,
            velocity_rad_s,
        });
    }

    /// The plant's description to publish, with `header` (source, sequence, stamp):
    /// its name, joints, link lengths and limits.
    pub fn description(&self, header: Header) -> PlantDescription {
        let l = self.plant.limits();
        let n = l.joint_count.min(MAX_JOINTS);
        let mut d = PlantDescription {
            header,
            joint_count: n as u32,
            ..PlantDescription::default()
        };
        d.set_name(self.plant.name());
        d.link_length_mm[..n].copy_from_slice(&self.plant.link_lengths_mm()[..n]);
        d.position_min_rad[..n].copy_from_slice(&l.min_rad[..n]);
        d.position_max_rad[..n].copy_from_slice(&l.max_rad[..n]);
        d.velocity_max_rad_s[..n].copy_from_slice(&l.max_velocity_rad_s[..n]);
        d
    }

    /// The joint state to publish, with `header` (source, sequence, stamp).
    pub fn state(&self, header: Header) -> JointState {
        let l = self.plant.limits();
        let n = l.joint_count;
        let mut s = JointState {
            header,
            joint_count: n as u32,
            flags: self.flags(),
            commands_refused: self.counters.refused,
            watchdog_holds: self.counters.watchdog_holds,
            ..JointState::default()
        };
        if let Some((seq, stamp)) = self.applied {
            s.last_command_sequence = seq;
            s.last_command_stamp_ns = stamp;
        }
        s.position_rad[..n].copy_from_slice(&self.plant.position()[..n]);
        s.velocity_rad_s[..n].copy_from_slice(&self.plant.velocity()[..n]);
        s.position_min_rad[..n].copy_from_slice(&l.min_rad[..n]);
        s.position_max_rad[..n].copy_from_slice(&l.max_rad[..n]);
        s.velocity_max_rad_s[..n].copy_from_slice(&l.max_velocity_rad_s[..n]);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::Limits;
    use pursuit_interface::RejectReason;

    /// Reaches any target at once; records what it was told.
    struct Ideal {
        limits: Limits,
        q: [f64; MAX_JOINTS],
        v: [f64; MAX_JOINTS],
        commands: Vec<Target>,
    }

    impl Plant for Ideal {
        fn name(&self) -> &str {
            "ideal"
        }
        fn link_lengths_mm(&self) -> &[f64; MAX_JOINTS] {
            &[100.0; MAX_JOINTS]
        }
        fn limits(&self) -> &Limits {
            &self.limits
        }
        fn command(&mut self, target: &Target) {
            if let Target::Move { position_rad, .. } = target {
                self.q = *position_rad;
            }
            self.commands.push(*target);
        }
        fn step(&mut self, _now_ns: u64, _dt_s: f64) {}
        fn position(&self) -> &[f64; MAX_JOINTS] {
            &self.q
        }
        fn velocity(&self) -> &[f64; MAX_JOINTS] {
            &self.v
        }
    }

    const MS: u64 = 1_000_000;
    const T0: u64 = 1_000 * MS;

    fn guarded() -> Guarded<Ideal> {
        let limits = Limits::uniform(2, -1.0, 1.0, 2.0).expect("limits");
        let plant = Ideal {
            limits,
            q: [0.0; MAX_JOINTS],
            v: [0.0; MAX_JOINTS],
            commands: Vec::new(),
        };
        Guarded::new(plant, GuardParams::default())
    }

    fn cmd(seq: u64, stamp: u64, q0: f64) -> JointCommand {
        let mut c = JointCommand {
            header: Header::new(7, seq, stamp),
            joint_count: 2,
            ..JointCommand::default()
        };
        c.position_rad[0] = q0;
        c
    }

    #[test]
    fn valid_commands_take_effect_clamped_and_are_echoed() {
        let mut g = guarded();
        assert_eq!(
            g.flags(),
            JOINT_STATE_HOLDING_WATCHDOG,
            "holding before any command"
        );
        g.offer(T0, &cmd(1, T0, 3.0)).expect("valid: within 4 pi");
        g.step(T0, 0.001);
        assert_eq!(g.plant().q[0], 1.0, "clamped to the upper limit");
        assert_eq!(g.flags(), JOINT_STATE_POSITION_CLAMPED);
        assert_eq!(g.counters().position_clamped, 1);
        let s = g.state(Header::new(1, 1, T0));
        assert_eq!((s.last_command_sequence, s.last_command_stamp_ns), (1, T0));
        assert_eq!(s.position_max_rad[..2], [1.0, 1.0]);
    }

    #[test]
    fn refusals_are_counted_by_reason_and_flagged() {
        let mut g = guarded();
        g.offer(T0, &cmd(1, T0, 0.5)).expect("valid");
        let e = g.offer(T0, &cmd(1, T0, 0.2)).expect_err("same sequence");
        assert_eq!(e.reason(), RejectReason::SequenceNotIncreasing);
        let e = g.offer(T0, &cmd(2, T0, f64::NAN)).expect_err("NaN");
        assert_eq!(e.reason(), RejectReason::NotFinite);
        let c = g.counters();
        assert_eq!((c.accepted, c.refused), (1, 2));
        assert_eq!(c.refused_by_reason[RejectReason::NotFinite.index()], 1);
        assert_ne!(g.flags() & JOINT_STATE_COMMAND_REFUSED, 0);
    }

    fn from(source: u32, seq: u64, stamp: u64, q0: f64) -> JointCommand {
        let mut c = cmd(seq, stamp, q0);
        c.header.source_id = source;
        c
    }

    /// Issue 12 (4): a second daemon's commands were followed alongside the first's.
    #[test]
    fn one_commander_at_a_time_and_a_silent_one_can_be_replaced() {
        let mut g = guarded();
        g.offer(T0, &from(7, 1, T0, 0.5)).expect("first commander");
        g.step(T0, 0.001);
        assert_eq!(g.commander(), Some(7));
        let t = T0 + MS;
        let e = g
            .offer(t, &from(8, 1, t, -0.5))
            .expect_err("a second commander while the first is fresh");
        assert_eq!(e.reason(), RejectReason::SecondCommander);
        assert!(e.to_string().contains("source 8 while source 7"), "{e}");
        g.step(t, 0.001);
        assert_eq!(
            g.plant().q[0],
            0.5,
            "the second one's target was not followed"
        );
        assert_ne!(g.flags() & JOINT_STATE_COMMAND_REFUSED, 0);
        assert_eq!(
            g.counters().refused_by_reason[RejectReason::SecondCommander.index()],
            1
        );
        g.offer(t, &from(7, 2, t, 0.4))
            .expect("the commander goes on");
        // The commander falls silent for longer than the watchdog: another may take
        // over (a restarted daemon).
        let later = t + 11 * MS;
        g.step(later, 0.001);
        g.offer(later, &from(8, 2, later, -0.5))
            .expect("takes over after the watchdog");
        g.step(later, 0.001);
        assert_eq!(g.commander(), Some(8));
        assert_eq!(g.plant().q[0], -0.5);
        let e = g
            .offer(later, &from(7, 3, later, 0.5))
            .expect_err("the old one is now the second");
        assert_eq!(e.reason(), RejectReason::SecondCommander);
    }

    #[test]
    fn the_watchdog_holds_once_and_a_fresh_command_resumes() {
        let mut g = guarded();
        g.offer(T0, &cmd(1, T0, 0.5)).expect("valid");
        g.step(T0, 0.001);
        for k in 1..=20 {
            g.step(T0 + k * MS, 0.001);
        }
        assert_eq!(g.flags(), JOINT_STATE_HOLDING_WATCHDOG);
        assert_eq!(g.counters().watchdog_holds, 1);
        assert_eq!(g.plant().commands.last(), Some(&Target::Hold));
        let holds = g
            .plant()
            .commands
            .iter()
            .filter(|t| **t == Target::Hold)
            .count();
        assert_eq!(holds, 1, "told to hold once, not every period");
        let now = T0 + 21 * MS;
        g.offer(now, &cmd(2, now, -0.5)).expect("valid");
        g.step(now, 0.001);
        assert_eq!(g.flags(), 0);
        assert_eq!(g.plant().q[0], -0.5);
        g.stop();
        assert_eq!(g.flags(), JOINT_STATE_HOLDING_WATCHDOG);
        assert_eq!(g.counters().watchdog_holds, 1, "a stop is no watchdog hold");
    }
}
