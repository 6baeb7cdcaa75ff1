//! Daemon → plant: [`JointCommand`], service `{prefix}/joint_command`, at the
//! daemon's control rate (default 1 kHz).

use iceoryx2::prelude::ZeroCopySend;

use crate::header::Header;
use crate::message::impl_message;
use crate::reject::Rejection;
use crate::validate::{self, ValidationParams, check_header};
use crate::{MAX_JOINTS, Topic};

/// `flags`: hold the current position at zero velocity; targets are ignored.
pub const COMMAND_HOLD: u32 = 1 << 0;
/// Every defined `JointCommand::flags` bit.
pub const COMMAND_KNOWN_FLAGS: u32 = COMMAND_HOLD;

/// Target joint positions with velocity feedforward. 224 bytes, align 8.
///
/// The plant moves each joint towards `position_rad` (clamped to its limits) with
/// `velocity_rad_s` as feedforward (clamped to its speed limits), and holds at zero
/// velocity when no valid command has arrived for its watchdog time (default 10 ms).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::JointCommand")]
pub struct JointCommand {
    /// Offset 0. `sequence` starts at 1 and increases by 1 per command.
    pub header: Header,
    /// Offset 24. Joints in use; must equal the plant's `JointState::joint_count`.
    pub joint_count: u32,
    /// Offset 28. `COMMAND_*` bits.
    pub flags: u32,
    /// Offset 32. Target joint angles, rad.
    pub position_rad: [f64; MAX_JOINTS],
    /// Offset 128. Feedforward joint velocities, rad/s.
    pub velocity_rad_s: [f64; MAX_JOINTS],
}

pin_layout!(
    /// Size of [`JointCommand`] in bytes.
    JOINT_COMMAND_SIZE: JointCommand = 224, fields 24 + 4 + 4 + 2 * MAX_JOINTS * 8
);

impl Default for JointCommand {
    fn default() -> Self {
        Self {
            header: Header::default(),
            joint_count: 0,
            flags: 0,
            position_rad: [0.0; MAX_JOINTS],
            velocity_rad_s: [0.0; MAX_JOINTS],
        }
    }
}

impl_message!(JointCommand, Topic::JointCommand, JOINT_COMMAND_SIZE, |r| {
    Self {
        header: Header::read(r),
        joint_count: r.u32(),
        flags: r.u32(),
        position_rad: r.f64s(),
        velocity_rad_s: r.f64s(),
    }
});

/// A [`JointCommand`] that passed validation. Entries at and above `joint_count`, and
/// all targets of a hold, are 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidJointCommand {
    /// Header of the message.
    pub header: Header,
    /// Joints in use.
    pub joint_count: usize,
    /// Hold in place at zero velocity.
    pub hold: bool,
    /// Target joint angles, rad (not yet clamped to the plant's limits).
    pub position_rad: [f64; MAX_JOINTS],
    /// Feedforward velocities, rad/s (not yet clamped to the plant's limits).
    pub velocity_rad_s: [f64; MAX_JOINTS],
}

impl JointCommand {
    /// Checks header, joint count (and, when given, that it equals `expected_joints`,
    /// the plant's own count), flags, and, unless it is a hold, that every used target
    /// is finite with |angle| <= `max_abs_angle_rad` and |velocity| <=
    /// `max_abs_joint_velocity_rad_s`. Clamping to the plant's limits is the plant's
    /// job, after validation.
    pub fn validate(
        &self,
        now_ns: u64,
        p: &ValidationParams,
        expected_joints: Option<usize>,
    ) -> Result<ValidJointCommand, Rejection> {
        check_header(&self.header, now_ns, p)?;
        let src = self.header.source_id;
        let n = validate::joint_count(self.joint_count, expected_joints, src)?;
        let flags = validate::flags("flags", self.flags, COMMAND_KNOWN_FLAGS, src)?;
        let mut out = ValidJointCommand {
            header: self.header,
            joint_count: n,
            hold: flags & COMMAND_HOLD != 0,
            position_rad: [0.0; MAX_JOINTS],
            velocity_rad_s: [0.0; MAX_JOINTS],
        };
        if out.hold {
            return Ok(out);
        }
        for i in 0..n {
            out.position_rad[i] = validate::symmetric(
                "position_rad",
                i,
                self.position_rad[i],
                p.max_abs_angle_rad,
                src,
            )?;
            out.velocity_rad_s[i] = validate::symmetric(
                "velocity_rad_s",
                i,
                self.velocity_rad_s[i],
                p.max_abs_joint_velocity_rad_s,
                src,
            )?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reject::{RejectReason, reason_of};
    use std::mem::offset_of;

    const NOW: u64 = 5_000_000_000;

    fn good() -> JointCommand {
        let mut m = JointCommand {
            header: Header::new(3, 1, NOW),
            joint_count: 6,
            ..JointCommand::default()
        };
        for i in 0..6 {
            m.position_rad[i] = 0.3 - 0.1 * i as f64;
            m.velocity_rad_s[i] = 0.05 * i as f64;
        }
        m
    }

    fn reason(m: &JointCommand) -> Option<RejectReason> {
        reason_of(m.validate(NOW, &ValidationParams::default(), Some(6)))
    }

    #[test]
    fn layout_matches_the_specification() {
        assert_eq!(offset_of!(JointCommand, header), 0);
        assert_eq!(offset_of!(JointCommand, joint_count), 24);
        assert_eq!(offset_of!(JointCommand, flags), 28);
        assert_eq!(offset_of!(JointCommand, position_rad), 32);
        assert_eq!(offset_of!(JointCommand, velocity_rad_s), 128);
        assert_eq!(size_of::<JointCommand>(), 224);
    }

    #[test]
    fn good_command_passes_and_hold_ignores_targets() {
        let v = good()
            .validate(NOW, &ValidationParams::default(), Some(6))
            .expect("good command");
        assert!(!v.hold);
        assert_eq!(v.position_rad[..6], good().position_rad[..6]);
        let mut hold = good();
        hold.flags = COMMAND_HOLD;
        hold.position_rad[0] = f64::NAN;
        let v = hold
            .validate(NOW, &ValidationParams::default(), Some(6))
            .expect("hold with garbage targets");
        assert!(v.hold);
        assert_eq!(v.position_rad, [0.0; MAX_JOINTS]);
    }

    #[test]
    fn each_bad_field_is_refused_with_its_reason() {
        let cases: &[crate::validate::Spoil<JointCommand>] = &[
            (|m| m.joint_count = 99, RejectReason::JointCount),
            (|m| m.joint_count = 7, RejectReason::JointCountMismatch),
            (|m| m.flags = 0b10, RejectReason::UnknownFlags),
            (
                |m| m.position_rad[5] = f64::NEG_INFINITY,
                RejectReason::NotFinite,
            ),
            (|m| m.velocity_rad_s[0] = -51.0, RejectReason::OutOfRange),
        ];
        crate::validate::assert_refusals(good, |m| &mut m.header, reason, NOW, cases);
    }
}
