//! The [`Plant`] trait: the one thing a plant for a new arm writes. Everything the
//! interface asks of a plant around it (validation, sequences, the watchdog, holding,
//! clamping to the limits, the echo, flags and counters) is [`crate::Guarded`]'s;
//! ports, timing and logging are [`crate::PlantLoop`]'s.

use pursuit_interface::MAX_JOINTS;

/// A plant's joints and their limits, fixed for its life; reported in every joint
/// state (`docs/interface.md` 3.1), so the daemon learns them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Joints in use, 1..=[`MAX_JOINTS`].
    pub joint_count: usize,
    /// Lower joint limits, rad.
    pub min_rad: [f64; MAX_JOINTS],
    /// Upper joint limits, rad.
    pub max_rad: [f64; MAX_JOINTS],
    /// Joint speed limits, rad/s (> 0).
    pub max_velocity_rad_s: [f64; MAX_JOINTS],
}

/// Why [`Limits`] (or a plant's initial angles) were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitsError {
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

impl Limits {
    /// `joint_count` joints, all with the same limits.
    pub fn uniform(
        joint_count: usize,
        min_rad: f64,
        max_rad: f64,
        max_velocity_rad_s: f64,
    ) -> Result<Self, LimitsError> {
        if !(1..=MAX_JOINTS).contains(&joint_count) {
            return Err(LimitsError::JointCount { got: joint_count });
        }
        let mut l = Self {
            joint_count,
            min_rad: [0.0; MAX_JOINTS],
            max_rad: [0.0; MAX_JOINTS],
            max_velocity_rad_s: [0.0; MAX_JOINTS],
        };
        l.min_rad[..joint_count].fill(min_rad);
        l.max_rad[..joint_count].fill(max_rad);
        l.max_velocity_rad_s[..joint_count].fill(max_velocity_rad_s);
        Ok(l)
    }

    /// Checks the joint count, every limit pair and speed limit, and that `initial`
    /// (the angles the plant starts at) lies within the limits.
    pub fn check(&self, initial: &[f64; MAX_JOINTS]) -> Result<(), LimitsError> {
        if !(1..=MAX_JOINTS).contains(&self.joint_count) {
            return Err(LimitsError::JointCount {
                got: self.joint_count,
            });
        }
        for i in 0..self.joint_count {
            let (q, lo, hi, v) = (
                initial[i],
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
                return Err(LimitsError::Limits {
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

/// What a plant follows. A plant starts holding still at its initial angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// Hold the current position at zero velocity (a `HOLD` command, the command
    /// watchdog, or the plant stopping).
    Hold,
    /// Move towards `position_rad` with `velocity_rad_s` as feedforward, both already
    /// clamped to the [`Limits`] (entries at and above the joint count are 0).
    Move {
        /// Target joint angles, rad.
        position_rad: [f64; MAX_JOINTS],
        /// Velocity feedforward, rad/s.
        velocity_rad_s: [f64; MAX_JOINTS],
    },
}

/// An arm, real or simulated, as the plant side of the interface sees it.
///
/// Called from one thread at the plant's rate: [`Plant::command`] when a new target
/// takes effect (validated, in sequence, within the watchdog, after any transport
/// delay, clamped), then [`Plant::step`] once per period, then [`Plant::position`]
/// and [`Plant::velocity`] for the joint state. A plant for a real arm sends the
/// target to its driver in `command` and reads its encoders in `step`. Nothing here
/// may block for long, allocate or log per period.
pub trait Plant {
    /// The plant's name in its description (`docs/interface.md` 3.7): 1 to 32 bytes
    /// of UTF-8 (longer names are cut), e.g. `"sim-plant arm8"`.
    fn name(&self) -> &str;

    /// Link lengths `l_1 .. l_n` of the planar arm, mm (fixed; entries at and above
    /// the joint count are ignored). Published in the description, so the daemon
    /// builds its arm model from them.
    fn link_lengths_mm(&self) -> &[f64; MAX_JOINTS];

    /// The joints and their limits (fixed).
    fn limits(&self) -> &Limits;

    /// A new target takes effect now.
    fn command(&mut self, target: &Target);

    /// Advances to `now_ns` (`CLOCK_MONOTONIC`), `dt_s` seconds after the previous
    /// step (0 on the first): moves towards the target, or holds.
    fn step(&mut self, now_ns: u64, dt_s: f64);

    /// Joint angles now, rad (entries at and above the joint count are ignored).
    fn position(&self) -> &[f64; MAX_JOINTS];

    /// Joint velocities over the last step, rad/s (0 while holding).
    fn velocity(&self) -> &[f64; MAX_JOINTS];

    /// The plant stops (its loop ends): hold still for good. A driver would brake
    /// here. Default: [`Target::Hold`].
    fn stop(&mut self) {
        self.command(&Target::Hold);
    }
}
