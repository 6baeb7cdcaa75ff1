//! Plant → daemon: [`JointState`], service `{prefix}/joint_state`, default 1 kHz.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::Header;
use crate::message::impl_message;
use crate::reject::Rejection;
use crate::validate::{self, ValidationParams, check_header};
use crate::{MAX_JOINTS, Topic};

/// `flags`: commands stopped arriving for longer than the plant's watchdog (default
/// 10 ms); the plant holds its position at zero velocity.
pub const JOINT_STATE_HOLDING_WATCHDOG: u32 = 1 << 0;
/// `flags`: the plant holds because the last command asked it to (`COMMAND_HOLD`).
pub const JOINT_STATE_HOLDING_REQUESTED: u32 = 1 << 1;
/// `flags`: the last applied command had a target position outside the joint limits
/// and was clamped.
pub const JOINT_STATE_POSITION_CLAMPED: u32 = 1 << 2;
/// `flags`: the last applied command had a velocity above `velocity_max` and was
/// clamped.
pub const JOINT_STATE_VELOCITY_CLAMPED: u32 = 1 << 3;
/// `flags`: the most recent command received was refused (wrong version, wrong joint
/// count, NaN, out of range); the plant kept the previous one.
pub const JOINT_STATE_COMMAND_REFUSED: u32 = 1 << 4;
/// Every defined `JointState::flags` bit.
pub const JOINT_STATE_KNOWN_FLAGS: u32 = JOINT_STATE_HOLDING_WATCHDOG
    | JOINT_STATE_HOLDING_REQUESTED
    | JOINT_STATE_POSITION_CLAMPED
    | JOINT_STATE_VELOCITY_CLAMPED
    | JOINT_STATE_COMMAND_REFUSED;

/// The arm's measured state, its joint count and its limits. 544 bytes, align 8.
///
/// Entries at and above `joint_count` in every array should be 0 and are ignored.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::JointState")]
pub struct JointState {
    /// Offset 0.
    pub header: Header,
    /// Offset 24. Joints in use, `1..=MAX_JOINTS`.
    pub joint_count: u32,
    /// Offset 28. `JOINT_STATE_*` bits.
    pub flags: u32,
    /// Offset 32. `header.sequence` of the last command applied; 0 = none yet.
    pub last_command_sequence: u64,
    /// Offset 40. `header.stamp_ns` of that command (echoed, for the round trip), ns.
    pub last_command_stamp_ns: u64,
    /// Offset 48. Commands refused since the plant started.
    pub commands_refused: u64,
    /// Offset 56. Times the command watchdog started a hold since the plant started.
    pub watchdog_holds: u64,
    /// Offset 64. Measured joint angles, rad.
    pub position_rad: [f64; MAX_JOINTS],
    /// Offset 160. Measured joint velocities, rad/s.
    pub velocity_rad_s: [f64; MAX_JOINTS],
    /// Offset 256. Lower joint limits, rad.
    pub position_min_rad: [f64; MAX_JOINTS],
    /// Offset 352. Upper joint limits, rad.
    pub position_max_rad: [f64; MAX_JOINTS],
    /// Offset 448. Joint speed limits (|velocity| bound, > 0), rad/s.
    pub velocity_max_rad_s: [f64; MAX_JOINTS],
}

pin_layout!(
    /// Size of [`JointState`] in bytes.
    JOINT_STATE_SIZE: JointState = 544, fields 24 + 4 + 4 + 4 * 8 + 5 * MAX_JOINTS * 8
);

impl Default for JointState {
    fn default() -> Self {
        Self {
            header: Header::default(),
            joint_count: 0,
            flags: 0,
            last_command_sequence: 0,
            last_command_stamp_ns: 0,
            commands_refused: 0,
            watchdog_holds: 0,
            position_rad: [0.0; MAX_JOINTS],
            velocity_rad_s: [0.0; MAX_JOINTS],
            position_min_rad: [0.0; MAX_JOINTS],
            position_max_rad: [0.0; MAX_JOINTS],
            velocity_max_rad_s: [0.0; MAX_JOINTS],
        }
    }
}

impl_message!(JointState, Topic::JointState, JOINT_STATE_SIZE, |r| {
    Self {
        header: Header::read(r),
        joint_count: r.u32(),
        flags: r.u32(),
        last_command_sequence: r.u64(),
        last_command_stamp_ns: r.u64(),
        commands_refused: r.u64(),
        watchdog_holds: r.u64(),
        position_rad: r.f64s(),
        velocity_rad_s: r.f64s(),
        position_min_rad: r.f64s(),
        position_max_rad: r.f64s(),
        velocity_max_rad_s: r.f64s(),
    }
});

/// Limits of one joint, as the plant reports them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointLimit {
    /// Lower limit, rad.
    pub min_rad: f64,
    /// Upper limit, rad (> `min_rad`).
    pub max_rad: f64,
    /// Speed limit, rad/s (> 0).
    pub max_velocity_rad_s: f64,
}

impl JointLimit {
    /// Joint `i`'s limits from the wire, `[min, max, max_velocity]`, checked as
    /// `JointState` and `PlantDescription` both require: each finite, the angles
    /// within `max_angle` and the speed within `max_speed` (`bounds`), `min < max`
    /// and `max_velocity > 0`. `src` is the sender, for the rejection.
    pub(crate) fn validated(
        i: usize,
        [min, max, vmax]: [f64; 3],
        (max_angle, max_speed): (f64, f64),
        src: u32,
    ) -> Result<Self, Rejection> {
        let min = validate::symmetric("position_min_rad", i, min, max_angle, src)?;
        let max = validate::symmetric("position_max_rad", i, max, max_angle, src)?;
        let vmax = validate::symmetric("velocity_max_rad_s", i, vmax, max_speed, src)?;
        if min >= max || vmax <= 0.0 {
            return Err(Rejection::InconsistentLimits {
                index: i,
                min,
                max,
                max_velocity: vmax,
                source_id: src,
            });
        }
        Ok(Self {
            min_rad: min,
            max_rad: max,
            max_velocity_rad_s: vmax,
        })
    }
}

/// The command a state refers to (for the command-to-state round trip).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandEcho {
    /// `header.sequence` of the command.
    pub sequence: u64,
    /// `header.stamp_ns` of the command, ns.
    pub stamp_ns: u64,
}

/// A [`JointState`] that passed validation. Entries at and above `joint_count` are 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidJointState {
    /// Header of the message.
    pub header: Header,
    /// Joints in use, `1..=MAX_JOINTS`.
    pub joint_count: usize,
    /// `JOINT_STATE_*` bits (only defined ones).
    pub flags: u32,
    /// Last command applied, if any.
    pub last_command: Option<CommandEcho>,
    /// Commands refused since the plant started.
    pub commands_refused: u64,
    /// Watchdog holds since the plant started.
    pub watchdog_holds: u64,
    /// Joint angles, rad.
    pub position_rad: [f64; MAX_JOINTS],
    /// Joint velocities, rad/s.
    pub velocity_rad_s: [f64; MAX_JOINTS],
    /// Joint limits.
    pub limits: [JointLimit; MAX_JOINTS],
}

impl JointState {
    /// Checks header, joint count (and, when given, that it equals `expected_joints`),
    /// flags, and every used position, velocity and limit: finite, |angle| <=
    /// `max_abs_angle_rad`, |velocity| <= `max_abs_joint_velocity_rad_s`,
    /// `min < max`, `max_velocity > 0`, and a last-command stamp not in the future.
    /// Positions outside the plant's own limits are accepted (a plant may overshoot);
    /// the daemon clamps what it commands.
    pub fn validate(
        &self,
        now_ns: u64,
        p: &ValidationParams,
        expected_joints: Option<usize>,
    ) -> Result<ValidJointState, Rejection> {
        check_header(&self.header, now_ns, p)?;
        let src = self.header.source_id;
        let n = validate::joint_count(self.joint_count, expected_joints, src)?;
        let flags = validate::flags("flags", self.flags, JOINT_STATE_KNOWN_FLAGS, src)?;
        let mut out = ValidJointState {
            header: self.header,
            joint_count: n,
            flags,
            last_command: None,
            commands_refused: self.commands_refused,
            watchdog_holds: self.watchdog_holds,
            position_rad: [0.0; MAX_JOINTS],
            velocity_rad_s: [0.0; MAX_JOINTS],
            limits: [JointLimit::default(); MAX_JOINTS],
        };
        let (angle, speed) = (p.max_abs_angle_rad, p.max_abs_joint_velocity_rad_s);
        for i in 0..n {
            out.position_rad[i] =
                validate::symmetric("position_rad", i, self.position_rad[i], angle, src)?;
            out.velocity_rad_s[i] =
                validate::symmetric("velocity_rad_s", i, self.velocity_rad_s[i], speed, src)?;
            out.limits[i] = JointLimit::validated(
                i,
                [
                    self.position_min_rad[i],
                    self.position_max_rad[i],
                    self.velocity_max_rad_s[i],
                ],
                (angle, speed),
                src,
            )?;
        }
        if self.last_command_sequence != 0 {
            if self.last_command_stamp_ns > now_ns.saturating_add(p.max_future_ns) {
                return Err(Rejection::StampInFuture {
                    stamp_ns: self.last_command_stamp_ns,
                    now_ns,
                    tolerance_ns: p.max_future_ns,
                    source_id: src,
                });
            }
            out.last_command = Some(CommandEcho {
                sequence: self.last_command_sequence,
                stamp_ns: self.last_command_stamp_ns,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Message;
    use crate::reject::{RejectReason, reason_of};
    use std::mem::offset_of;

    const NOW: u64 = 5_000_000_000;

    pub(crate) fn good() -> JointState {
        let mut m = JointState {
            header: Header::new(7, 42, NOW - 1_000),
            joint_count: 6,
            last_command_sequence: 41,
            last_command_stamp_ns: NOW - 2_000,
            ..JointState::default()
        };
        for i in 0..6 {
            m.position_rad[i] = 0.1 * i as f64;
            m.velocity_rad_s[i] = -0.2 * i as f64;
            m.position_min_rad[i] = -2.0;
            m.position_max_rad[i] = 2.0;
            m.velocity_max_rad_s[i] = 1.5;
        }
        m
    }

    fn reason(m: &JointState) -> Option<RejectReason> {
        reason_of(m.validate(NOW, &ValidationParams::default(), Some(6)))
    }

    #[test]
    fn layout_matches_the_specification() {
        assert_eq!(offset_of!(JointState, header), 0);
        assert_eq!(offset_of!(JointState, joint_count), 24);
        assert_eq!(offset_of!(JointState, flags), 28);
        assert_eq!(offset_of!(JointState, last_command_sequence), 32);
        assert_eq!(offset_of!(JointState, last_command_stamp_ns), 40);
        assert_eq!(offset_of!(JointState, commands_refused), 48);
        assert_eq!(offset_of!(JointState, watchdog_holds), 56);
        assert_eq!(offset_of!(JointState, position_rad), 64);
        assert_eq!(offset_of!(JointState, velocity_rad_s), 160);
        assert_eq!(offset_of!(JointState, position_min_rad), 256);
        assert_eq!(offset_of!(JointState, position_max_rad), 352);
        assert_eq!(offset_of!(JointState, velocity_max_rad_s), 448);
        assert_eq!(size_of::<JointState>(), 544);
    }

    #[test]
    fn good_state_passes_and_unused_entries_are_zeroed() {
        let mut m = good();
        m.position_rad[9] = f64::NAN; // beyond joint_count: ignored
        let v = m
            .validate(NOW, &ValidationParams::default(), Some(6))
            .expect("good state");
        assert_eq!(v.joint_count, 6);
        assert_eq!(v.position_rad[..6], m.position_rad[..6]);
        assert_eq!(v.position_rad[9], 0.0);
        assert_eq!(v.limits[3].max_velocity_rad_s, 1.5);
        assert_eq!(
            v.last_command,
            Some(CommandEcho {
                sequence: 41,
                stamp_ns: NOW - 2_000
            })
        );
        m.last_command_sequence = 0;
        m.last_command_stamp_ns = u64::MAX; // ignored when there is no command
        let v = m.validate(NOW, &ValidationParams::default(), None);
        assert_eq!(v.map(|v| v.last_command), Ok(None));
    }

    #[test]
    fn each_bad_field_is_refused_with_its_reason() {
        let cases: &[crate::validate::Spoil<JointState>] = &[
            (|m| m.joint_count = 0, RejectReason::JointCount),
            (|m| m.joint_count = 13, RejectReason::JointCount),
            (|m| m.joint_count = 5, RejectReason::JointCountMismatch),
            (|m| m.flags = 1 << 31, RejectReason::UnknownFlags),
            (|m| m.position_rad[2] = f64::NAN, RejectReason::NotFinite),
            (|m| m.velocity_rad_s[5] = 1e3, RejectReason::OutOfRange),
            (
                |m| m.position_max_rad[1] = f64::INFINITY,
                RejectReason::NotFinite,
            ),
            (
                |m| m.position_min_rad[0] = 3.0,
                RejectReason::InconsistentLimits,
            ),
            (
                |m| m.velocity_max_rad_s[4] = 0.0,
                RejectReason::InconsistentLimits,
            ),
            (
                |m| m.last_command_stamp_ns = NOW + 10_000_000,
                RejectReason::StampInFuture,
            ),
        ];
        crate::validate::assert_refusals(good, |m| &mut m.header, reason, NOW, cases);
    }

    #[test]
    fn from_bytes_rejects_wrong_lengths() {
        assert!(JointState::from_bytes(&[0u8; JOINT_STATE_SIZE - 1]).is_none());
        assert!(JointState::from_bytes(&[0u8; JOINT_STATE_SIZE + 1]).is_none());
        let zero = JointState::from_bytes(&[0u8; JOINT_STATE_SIZE]).expect("right length");
        assert_eq!(zero.header.protocol_version, 0);
    }
}
