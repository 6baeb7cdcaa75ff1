//! The simulated arm, pure: no clock, no I/O. Time comes in as `now_ns`
//! (`CLOCK_MONOTONIC`) and the step `dt` (s). After construction nothing allocates.
//!
//! Per period the arm thread calls [`ArmSim::offer`] with the newest command received
//! (if any), then [`ArmSim::step`], then publishes [`ArmSim::state`].
//!
//! What a command does (docs/interface.md 3.2):
//! - it is validated with the interface's rules (version, joint count, flags, finite
//!   and in range, sequence increasing per source); a refused one is counted, flagged
//!   `COMMAND_REFUSED`, and the previous command still applies;
//! - a valid one waits `transport_delay` in a [`DelayRing`], then is applied: targets
//!   clamped to the joint limits (`POSITION_CLAMPED`), feedforward velocities to the
//!   speed limits (`VELOCITY_CLAMPED`), both counted;
//! - the joints move towards the target, at most `max_velocity * dt` per step: the
//!   ideal actuator (no lag) reaches a permitted target within the step; with a time
//!   constant `tau` the exact first-order lag `q' = (p + v tau - q) / tau` (target `p`,
//!   feedforward `v`, held over the step) is integrated, which follows a ramp with no
//!   steady-state error; positions never leave the limits;
//! - watchdog: when the newest valid command's stamp is older than `watchdog` (or
//!   none has come yet) the arm holds at zero velocity with `HOLDING_WATCHDOG`, drops
//!   the commands still in the delay line, and counts the hold (holds before the
//!   first command are not counted); a `HOLD` command holds with
//!   `HOLDING_REQUESTED`. The next valid command resumes.

use pursuit_core::scenario::Scenario;
use pursuit_interface::plant_to_daemon::{
    JOINT_STATE_COMMAND_REFUSED, JOINT_STATE_HOLDING_REQUESTED, JOINT_STATE_HOLDING_WATCHDOG,
    JOINT_STATE_POSITION_CLAMPED, JOINT_STATE_VELOCITY_CLAMPED,
};
use pursuit_interface::{
    Header, JointCommand, JointState, MAX_JOINTS, RejectReason, Rejection, SequenceTracker,
    ValidJointCommand, ValidationParams,
};

use crate::config::ArmConfig;
use crate::delay::DelayRing;

/// Everything the arm needs, with units.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmParams {
    /// Joints in use, 1..=12 (the scenario's `arm.lengths_mm` count; fig12: 6).
    pub joint_count: usize,
    /// Initial joint angles, rad.
    pub initial_rad: [f64; MAX_JOINTS],
    /// Lower joint limits, rad. Typical -2.9.
    pub min_rad: [f64; MAX_JOINTS],
    /// Upper joint limits, rad. Typical 2.9.
    pub max_rad: [f64; MAX_JOINTS],
    /// Joint speed limits, rad/s (> 0). Typical 2.0.
    pub max_velocity_rad_s: [f64; MAX_JOINTS],
    /// Command watchdog, ns. Typical 10 ms.
    pub watchdog_ns: u64,
    /// Actuator lag time constant, s; 0 = ideal. Typical 0.
    pub lag_time_constant_s: f64,
    /// Transport delay, ns. Typical 0.
    pub transport_delay_ns: u64,
    /// Capacity of the delay line, commands: `delay / period + 2`.
    pub delay_slots: usize,
    /// Validation of incoming commands (interface defaults).
    pub validation: ValidationParams,
}

/// Why arm parameters were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmParamsError {
    /// Joint count outside 1..=12.
    #[error("the arm has {got} joints; the interface carries 1 to {MAX_JOINTS}")]
    JointCount {
        /// Joints asked for.
        got: usize,
    },
    /// A limit pair `min >= max`, a speed limit <= 0, or an initial angle outside them.
    #[error(
        "joint {index}: initial {initial} rad, limits [{min}, {max}] rad, speed limit {max_velocity} rad/s are not consistent"
    )]
    Limits {
        /// Joint index.
        index: usize,
        /// Initial angle, rad.
        initial: f64,
        /// Lower limit, rad.
        min: f64,
        /// Upper limit, rad.
        max: f64,
        /// Speed limit, rad/s.
        max_velocity: f64,
    },
}

impl ArmParams {
    /// The scenario's true arm with the plant's rate, watchdog, lag and delay.
    pub fn from_scenario(s: &Scenario, cfg: &ArmConfig) -> Result<Self, ArmParamsError> {
        let a = &s.arm;
        let n = a.lengths_mm.len();
        if n == 0 || n > MAX_JOINTS || a.initial_rad.len() != n {
            return Err(ArmParamsError::JointCount { got: n });
        }
        let mut p = Self {
            joint_count: n,
            initial_rad: [0.0; MAX_JOINTS],
            min_rad: [0.0; MAX_JOINTS],
            max_rad: [0.0; MAX_JOINTS],
            max_velocity_rad_s: [0.0; MAX_JOINTS],
            watchdog_ns: ms_to_ns(cfg.watchdog_ms),
            lag_time_constant_s: cfg.lag_time_constant_ms / 1000.0,
            transport_delay_ns: ms_to_ns(cfg.transport_delay_ms),
            delay_slots: (cfg.transport_delay_ms * cfg.rate_hz / 1000.0).ceil() as usize + 2,
            validation: ValidationParams::default(),
        };
        for i in 0..n {
            p.initial_rad[i] = a.initial_rad[i];
            p.min_rad[i] = a.joint_min_rad;
            p.max_rad[i] = a.joint_max_rad;
            p.max_velocity_rad_s[i] = a.max_velocity_rad_s;
        }
        p.check()?;
        Ok(p)
    }

    /// Checks joint count and limits.
    pub fn check(&self) -> Result<(), ArmParamsError> {
        if !(1..=MAX_JOINTS).contains(&self.joint_count) {
            return Err(ArmParamsError::JointCount {
                got: self.joint_count,
            });
        }
        for i in 0..self.joint_count {
            let (q, lo, hi, v) = (
                self.initial_rad[i],
                self.min_rad[i],
                self.max_rad[i],
                self.max_velocity_rad_s[i],
            );
            let ok = lo.is_finite()
                && hi.is_finite()
                && lo < hi
                && v.is_finite()
                && v > 0.0
                && q.is_finite()
                && (lo..=hi).contains(&q);
            if !ok {
                return Err(ArmParamsError::Limits {
                    index: i,
                    initial: q,
                    min: lo,
                    max: hi,
                    max_velocity: v,
                });
            }
        }
        Ok(())
    }
}

fn ms_to_ns(ms: f64) -> u64 {
    (ms * 1.0e6).round().max(0.0) as u64
}

/// Counters since start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ArmCounters {
    /// Valid commands accepted.
    pub accepted: u64,
    /// Commands refused (any reason).
    pub refused: u64,
    /// Refusals by reason code (docs/interface.md section 4).
    pub refused_by_reason: [u64; 16],
    /// Applied commands whose target position was clamped to the joint limits.
    pub position_clamped: u64,
    /// Applied commands whose feedforward velocity was clamped to the speed limits.
    pub velocity_clamped: u64,
    /// Watchdog holds started after commands had been followed.
    pub watchdog_holds: u64,
    /// Commands dropped from a full delay line (expected 0).
    pub delay_overflows: u64,
}

/// What the arm follows.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    /// Nothing: watchdog hold (or no command yet).
    None,
    /// A `HOLD` command.
    Hold,
    /// Clamped target positions and feedforward velocities.
    Move {
        position_rad: [f64; MAX_JOINTS],
        velocity_rad_s: [f64; MAX_JOINTS],
    },
}

/// The simulated arm's state and dynamics.
#[derive(Debug, Clone)]
pub struct ArmSim {
    p: ArmParams,
    q: [f64; MAX_JOINTS],
    v: [f64; MAX_JOINTS],
    tracker: SequenceTracker,
    ring: DelayRing,
    target: Target,
    /// Stamp of the newest valid command received, ns.
    newest_stamp_ns: Option<u64>,
    /// Echo of the last applied command (sequence, stamp).
    applied: Option<(u64, u64)>,
    watchdog_holding: bool,
    position_clamped: bool,
    velocity_clamped: bool,
    last_refused: bool,
    counters: ArmCounters,
}

impl ArmSim {
    /// The arm at `p.initial_rad`, at rest, holding (no command yet).
    pub fn new(p: ArmParams) -> Self {
        Self {
            q: p.initial_rad,
            v: [0.0; MAX_JOINTS],
            tracker: SequenceTracker::new(),
            ring: DelayRing::new(p.delay_slots),
            target: Target::None,
            newest_stamp_ns: None,
            applied: None,
            watchdog_holding: true,
            position_clamped: false,
            velocity_clamped: false,
            last_refused: false,
            counters: ArmCounters::default(),
            p,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ArmParams {
        &self.p
    }

    /// Joint angles, rad (entries at and above the joint count are 0).
    pub fn position(&self) -> &[f64; MAX_JOINTS] {
        &self.q
    }

    /// Joint velocities over the last step, rad/s.
    pub fn velocity(&self) -> &[f64; MAX_JOINTS] {
        &self.v
    }

    /// Counters since start.
    pub fn counters(&self) -> &ArmCounters {
        &self.counters
    }

    /// `JOINT_STATE_*` flags now.
    pub fn flags(&self) -> u32 {
        let mut f = 0;
        if self.watchdog_holding {
            f |= JOINT_STATE_HOLDING_WATCHDOG;
        } else if self.target == Target::Hold {
            f |= JOINT_STATE_HOLDING_REQUESTED;
        }
        if self.position_clamped {
            f |= JOINT_STATE_POSITION_CLAMPED;
        }
        if self.velocity_clamped {
            f |= JOINT_STATE_VELOCITY_CLAMPED;
        }
        if self.last_refused {
            f |= JOINT_STATE_COMMAND_REFUSED;
        }
        f
    }

    /// Takes a received command: validates it (at `now_ns`) and queues it for
    /// `transport_delay`. A refusal is counted and returned (the caller may log the
    /// first of each reason); the previous command keeps applying.
    pub fn offer(&mut self, now_ns: u64, raw: &JointCommand) -> Result<(), Rejection> {
        let checked = raw
            .validate(now_ns, &self.p.validation, Some(self.p.joint_count))
            .and_then(|c| self.tracker.accept(&c.header).map(|_| c));
        match checked {
            Ok(c) => {
                self.last_refused = false;
                self.counters.accepted += 1;
                self.newest_stamp_ns = Some(c.header.stamp_ns);
                let before = self.ring.dropped();
                self.ring
                    .push(now_ns.saturating_add(self.p.transport_delay_ns), c);
                self.counters.delay_overflows += self.ring.dropped() - before;
                Ok(())
            }
            Err(e) => {
                self.last_refused = true;
                self.counters.refused += 1;
                let code = reason_code(e.reason());
                self.counters.refused_by_reason[code] += 1;
                Err(e)
            }
        }
    }

    /// Advances the arm by `dt` s to `now_ns`: watchdog, release of due commands,
    /// motion towards the target.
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
            self.target = Target::None;
            self.position_clamped = false;
            self.velocity_clamped = false;
            self.v = [0.0; MAX_JOINTS];
            return;
        }
        if let Some(c) = self.ring.pop_due(now_ns) {
            self.apply(&c);
            self.watchdog_holding = false;
        }
        match self.target {
            Target::None | Target::Hold => self.v = [0.0; MAX_JOINTS],
            Target::Move {
                position_rad,
                velocity_rad_s,
            } => self.move_towards(&position_rad, &velocity_rad_s, dt),
        }
    }

    /// Holds still from now on (shutdown): zero velocity, `HOLDING_WATCHDOG`, pending
    /// commands dropped.
    pub fn stop(&mut self) {
        self.ring.clear();
        self.target = Target::None;
        self.newest_stamp_ns = None;
        self.watchdog_holding = true;
        self.v = [0.0; MAX_JOINTS];
    }

    fn apply(&mut self, c: &ValidJointCommand) {
        self.applied = Some((c.header.sequence, c.header.stamp_ns));
        if c.hold {
            self.target = Target::Hold;
            self.position_clamped = false;
            self.velocity_clamped = false;
            return;
        }
        let mut pos = [0.0; MAX_JOINTS];
        let mut vel = [0.0; MAX_JOINTS];
        let (mut pc, mut vc) = (false, false);
        for i in 0..self.p.joint_count {
            let (lo, hi, vmax) = (
                self.p.min_rad[i],
                self.p.max_rad[i],
                self.p.max_velocity_rad_s[i],
            );
            pos[i] = c.position_rad[i].clamp(lo, hi);
            vel[i] = c.velocity_rad_s[i].clamp(-vmax, vmax);
            pc |= pos[i] != c.position_rad[i];
            vc |= vel[i] != c.velocity_rad_s[i];
        }
        self.position_clamped = pc;
        self.velocity_clamped = vc;
        self.counters.position_clamped += u64::from(pc);
        self.counters.velocity_clamped += u64::from(vc);
        self.target = Target::Move {
            position_rad: pos,
            velocity_rad_s: vel,
        };
    }

    fn move_towards(&mut self, p: &[f64; MAX_JOINTS], v: &[f64; MAX_JOINTS], dt: f64) {
        if !(dt.is_finite() && dt > 0.0) {
            self.v = [0.0; MAX_JOINTS];
            return;
        }
        let tau = self.p.lag_time_constant_s;
        let decay = if tau > 0.0 { (-dt / tau).exp() } else { 0.0 };
        for i in 0..self.p.joint_count {
            let (lo, hi) = (self.p.min_rad[i], self.p.max_rad[i]);
            let q = self.q[i];
            let goal = if tau > 0.0 {
                // Exact solution of q' = (p + v tau - q) / tau over dt.
                let p_eff = p[i] + v[i] * tau;
                p_eff + (q - p_eff) * decay
            } else {
                p[i]
            };
            let max_step = self.p.max_velocity_rad_s[i] * dt;
            let next = (q + (goal - q).clamp(-max_step, max_step)).clamp(lo, hi);
            self.v[i] = (next - q) / dt;
            self.q[i] = next;
        }
    }

    /// The joint state to publish, with `header` (source, sequence, stamp).
    pub fn state(&self, header: Header) -> JointState {
        let n = self.p.joint_count;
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
        s.position_rad[..n].copy_from_slice(&self.q[..n]);
        s.velocity_rad_s[..n].copy_from_slice(&self.v[..n]);
        s.position_min_rad[..n].copy_from_slice(&self.p.min_rad[..n]);
        s.position_max_rad[..n].copy_from_slice(&self.p.max_rad[..n]);
        s.velocity_max_rad_s[..n].copy_from_slice(&self.p.max_velocity_rad_s[..n]);
        s
    }
}

/// The reason's code (its index in `DaemonStatus::rejected`), always < 16.
pub fn reason_code(r: RejectReason) -> usize {
    (r as usize).min(15)
}

#[cfg(test)]
mod tests;
