//! The simulated arm, pure: no clock, no I/O. Time comes in as `now_ns`
//! (`CLOCK_MONOTONIC`) and the step `dt` (s). After construction nothing allocates.
//!
//! [`SimArm`] is the dynamics, a [`pursuit_plant::Plant`]; [`ArmSim`] is it behind
//! the plant's duties of the interface ([`pursuit_plant::Guarded`]). Per period the
//! arm thread ([`crate::arm_half`], a [`pursuit_plant::PlantLoop`]) calls
//! [`ArmSim::offer`] with every command received, then [`ArmSim::step`], then
//! publishes [`ArmSim::state`].
//!
//! What a command does (docs/interface.md 3.2; the motion is [`SimArm`]'s, the rest
//! the plant library's):
//! - it is validated with the interface's rules (version, joint count, flags, finite
//!   and in range, sequence increasing per source); a refused one is counted, flagged
//!   `COMMAND_REFUSED`, and the previous command still applies;
//! - a valid one waits `transport_delay` in a [`pursuit_plant::delay::DelayRing`],
//!   then is applied: targets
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
use pursuit_interface::{
    Header, JointCommand, JointState, MAX_JOINTS, Rejection, ValidationParams,
};
use pursuit_plant::{GuardParams, Guarded, Limits, Plant, Target};

use crate::config::ArmConfig;

/// Why arm parameters were refused.
pub type ArmParamsError = pursuit_plant::LimitsError;

/// The arm's counters since start (the plant library's).
pub type ArmCounters = pursuit_plant::Counters;

/// Everything the arm needs, with units.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmParams {
    /// The name in the plant's description: `sim-plant {scenario}`.
    pub name: String,
    /// Joints in use, 1..=12 (the scenario's `arm.lengths_mm` count; fig12: 6).
    pub joint_count: usize,
    /// Link lengths, mm (the scenario's `arm.lengths_mm`).
    pub lengths_mm: [f64; MAX_JOINTS],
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

impl ArmParams {
    /// The scenario's true arm with the plant's rate, watchdog, lag and delay.
    pub fn from_scenario(s: &Scenario, cfg: &ArmConfig) -> Result<Self, ArmParamsError> {
        let a = &s.arm;
        let n = a.lengths_mm.len();
        if n == 0 || n > MAX_JOINTS || a.initial_rad.len() != n {
            return Err(ArmParamsError::JointCount { got: n });
        }
        let guard = GuardParams::new(cfg.watchdog_ms, cfg.transport_delay_ms, cfg.rate_hz);
        let limits = Limits::uniform(n, a.joint_min_rad, a.joint_max_rad, a.max_velocity_rad_s)?;
        let mut p = Self {
            name: format!("sim-plant {}", s.name),
            joint_count: n,
            lengths_mm: [0.0; MAX_JOINTS],
            initial_rad: [0.0; MAX_JOINTS],
            min_rad: limits.min_rad,
            max_rad: limits.max_rad,
            max_velocity_rad_s: limits.max_velocity_rad_s,
            watchdog_ns: guard.watchdog_ns,
            lag_time_constant_s: cfg.lag_time_constant_ms / 1000.0,
            transport_delay_ns: guard.transport_delay_ns,
            delay_slots: guard.delay_slots,
            validation: guard.validation,
        };
        p.initial_rad[..n].copy_from_slice(&a.initial_rad);
        p.lengths_mm[..n].copy_from_slice(&a.lengths_mm);
        p.check()?;
        Ok(p)
    }

    /// The joints and their limits.
    pub fn limits(&self) -> Limits {
        Limits {
            joint_count: self.joint_count,
            min_rad: self.min_rad,
            max_rad: self.max_rad,
            max_velocity_rad_s: self.max_velocity_rad_s,
        }
    }

    /// The plant library's part: watchdog, delay, validation.
    pub fn guard(&self) -> GuardParams {
        GuardParams {
            watchdog_ns: self.watchdog_ns,
            transport_delay_ns: self.transport_delay_ns,
            delay_slots: self.delay_slots,
            validation: self.validation,
        }
    }

    /// Checks joint count and limits.
    pub fn check(&self) -> Result<(), ArmParamsError> {
        self.limits().check(&self.initial_rad)
    }
}

/// The simulated arm's dynamics: the joints move towards the target, at most
/// `max_velocity * dt` per step; the ideal actuator (no lag) reaches a permitted
/// target within the step; with a time constant `tau` the exact first-order lag
/// `q' = (p + v tau - q) / tau` (target `p`, feedforward `v`, held over the step) is
/// integrated, which follows a ramp with no steady-state error; positions never
/// leave the limits.
#[derive(Debug, Clone)]
pub struct SimArm {
    name: String,
    lengths_mm: [f64; MAX_JOINTS],
    limits: Limits,
    lag_time_constant_s: f64,
    q: [f64; MAX_JOINTS],
    v: [f64; MAX_JOINTS],
    target: Target,
}

impl SimArm {
    /// The arm of `p` at its initial angles, at rest, holding.
    pub fn new(p: &ArmParams) -> Self {
        Self {
            name: p.name.clone(),
            lengths_mm: p.lengths_mm,
            limits: p.limits(),
            lag_time_constant_s: p.lag_time_constant_s,
            q: p.initial_rad,
            v: [0.0; MAX_JOINTS],
            target: Target::Hold,
        }
    }

    fn move_towards(&mut self, p: &[f64; MAX_JOINTS], v: &[f64; MAX_JOINTS], dt: f64) {
        if !(dt.is_finite() && dt > 0.0) {
            self.v = [0.0; MAX_JOINTS];
            return;
        }
        let tau = self.lag_time_constant_s;
        let decay = if tau > 0.0 { (-dt / tau).exp() } else { 0.0 };
        let l = &self.limits;
        for i in 0..l.joint_count {
            let (lo, hi) = (l.min_rad[i], l.max_rad[i]);
            let q = self.q[i];
            let goal = if tau > 0.0 {
                // Exact solution of q' = (p + v tau - q) / tau over dt.
                let p_eff = p[i] + v[i] * tau;
                p_eff + (q - p_eff) * decay
            } else {
                p[i]
            };
            let max_step = l.max_velocity_rad_s[i] * dt;
            let next = (q + (goal - q).clamp(-max_step, max_step)).clamp(lo, hi);
            self.v[i] = (next - q) / dt;
            self.q[i] = next;
        }
    }
}

impl Plant for SimArm {
    fn name(&self) -> &str {
        &self.name
    }

    fn link_lengths_mm(&self) -> &[f64; MAX_JOINTS] {
        &self.lengths_mm
    }

    fn limits(&self) -> &Limits {
        &self.limits
    }

    fn command(&mut self, target: &Target) {
        self.target = *target;
    }

    fn step(&mut self, _now_ns: u64, dt_s: f64) {
        match self.target {
            Target::Hold => self.v = [0.0; MAX_JOINTS],
            Target::Move {
                position_rad,
                velocity_rad_s,
            } => self.move_towards(&position_rad, &velocity_rad_s, dt_s),
        }
    }

    fn position(&self) -> &[f64; MAX_JOINTS] {
        &self.q
    }

    fn velocity(&self) -> &[f64; MAX_JOINTS] {
        &self.v
    }

    fn stop(&mut self) {
        self.target = Target::Hold;
        self.v = [0.0; MAX_JOINTS];
    }
}

/// The simulated arm behind the interface's rules: [`SimArm`] in a
/// [`pursuit_plant::Guarded`].
#[derive(Debug, Clone)]
pub struct ArmSim {
    p: ArmParams,
    inner: Guarded<SimArm>,
}

impl ArmSim {
    /// The arm at `p.initial_rad`, at rest, holding (no command yet).
    pub fn new(p: ArmParams) -> Self {
        Self {
            inner: Guarded::new(SimArm::new(&p), p.guard()),
            p,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ArmParams {
        &self.p
    }

    /// Joint angles, rad (entries at and above the joint count are 0).
    pub fn position(&self) -> &[f64; MAX_JOINTS] {
        self.inner.plant().position()
    }

    /// Joint velocities over the last step, rad/s.
    pub fn velocity(&self) -> &[f64; MAX_JOINTS] {
        self.inner.plant().velocity()
    }

    /// Counters since start.
    pub fn counters(&self) -> &ArmCounters {
        self.inner.counters()
    }

    /// `JOINT_STATE_*` flags now.
    pub fn flags(&self) -> u32 {
        self.inner.flags()
    }

    /// Takes a received command ([`Guarded::offer`]).
    pub fn offer(&mut self, now_ns: u64, raw: &JointCommand) -> Result<(), Rejection> {
        self.inner.offer(now_ns, raw)
    }

    /// Advances the arm by `dt` s to `now_ns` ([`Guarded::step`]).
    pub fn step(&mut self, now_ns: u64, dt: f64) {
        self.inner.step(now_ns, dt);
    }

    /// Holds still from now on ([`Guarded::stop`]).
    pub fn stop(&mut self) {
        self.inner.stop();
    }

    /// The joint state to publish, with `header` (source, sequence, stamp).
    pub fn state(&self, header: Header) -> JointState {
        self.inner.state(header)
    }

    /// The arm for a [`pursuit_plant::PlantLoop`].
    pub fn into_guarded(self) -> Guarded<SimArm> {
        self.inner
    }
}

#[cfg(test)]
mod tests;
