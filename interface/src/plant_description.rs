//! Plant → daemon: [`PlantDescription`], service `{prefix}/plant_description`, at
//! least every 100 ms (and once before the plant's first joint state).
//!
//! What the arm is: its name, joint count, link lengths, joint limits and speed
//! limits; the protocol version is the header's. The daemon builds its arm model from
//! it (`docs/interface.md` 3.7), so the same daemon controls a 6-joint or an 8-joint
//! plant without being told.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::Header;
use crate::message::impl_message;
use crate::plant_to_daemon::JointLimit;
use crate::reject::Rejection;
use crate::validate::{self, ValidationParams, check_header};
use crate::{MAX_JOINTS, Topic};

/// Bytes of [`PlantDescription::name`] (UTF-8, NUL-padded; all 32 may be used).
pub const PLANT_NAME_BYTES: usize = 32;
/// Shortest link accepted, mm.
pub const MIN_LINK_LENGTH_MM: f64 = 1.0;
/// Longest link accepted, mm (10 m).
pub const MAX_LINK_LENGTH_MM: f64 = 1.0e4;
/// How often a plant republishes its description, at least (a receiver refuses
/// descriptions older than `max_age_ns`, 500 ms, like every message).
pub const DESCRIPTION_PERIOD_NS: u64 = 100_000_000;
/// Every defined `PlantDescription::flags` bit (none yet; must be 0).
pub const DESCRIPTION_KNOWN_FLAGS: u32 = 0;

/// What a plant is. 448 bytes, align 8.
///
/// Entries at and above `joint_count` in every array should be 0 and are ignored.
/// The limits are the same the plant reports in every `JointState`.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::PlantDescription")]
pub struct PlantDescription {
    /// Offset 0. `stamp_ns`: when it was sent; `source_id`: the plant's (same as in
    /// its joint states).
    pub header: Header,
    /// Offset 24. Joints (and links) of the arm, `1..=MAX_JOINTS`.
    pub joint_count: u32,
    /// Offset 28. Reserved, 0.
    pub flags: u32,
    /// Offset 32. The plant's name, UTF-8 up to the first NUL, 1 to 32 bytes.
    pub name: [u8; PLANT_NAME_BYTES],
    /// Offset 64. Link lengths `l_1 .. l_n` of the planar arm, mm (`docs/interface.md`
    /// 1.1: joint 1 at the origin, each joint angle relative to the previous link).
    pub link_length_mm: [f64; MAX_JOINTS],
    /// Offset 160. Lower joint limits, rad.
    pub position_min_rad: [f64; MAX_JOINTS],
    /// Offset 256. Upper joint limits, rad.
    pub position_max_rad: [f64; MAX_JOINTS],
    /// Offset 352. Joint speed limits (|velocity| bound, > 0), rad/s.
    pub velocity_max_rad_s: [f64; MAX_JOINTS],
}

pin_layout!(
    /// Size of [`PlantDescription`] in bytes.
    PLANT_DESCRIPTION_SIZE: PlantDescription = 448,
    fields 24 + 4 + 4 + PLANT_NAME_BYTES + 4 * MAX_JOINTS * 8
);

impl Default for PlantDescription {
    fn default() -> Self {
        Self {
            header: Header::default(),
            joint_count: 0,
            flags: 0,
            name: [0; PLANT_NAME_BYTES],
            link_length_mm: [0.0; MAX_JOINTS],
            position_min_rad: [0.0; MAX_JOINTS],
            position_max_rad: [0.0; MAX_JOINTS],
            velocity_max_rad_s: [0.0; MAX_JOINTS],
        }
    }
}

impl_message!(
    PlantDescription,
    Topic::PlantDescription,
    PLANT_DESCRIPTION_SIZE,
    |r| {
        Self {
            header: Header::read(r),
            joint_count: r.u32(),
            flags: r.u32(),
            name: r.bytes(),
            link_length_mm: r.f64s(),
            position_min_rad: r.f64s(),
            position_max_rad: r.f64s(),
            velocity_max_rad_s: r.f64s(),
        }
    }
);

impl PlantDescription {
    /// Writes `name` into [`Self::name`], cut at [`PLANT_NAME_BYTES`] on a character
    /// boundary, NUL-padded.
    pub fn set_name(&mut self, name: &str) {
        let mut end = name.len().min(PLANT_NAME_BYTES);
        while !name.is_char_boundary(end) {
            end -= 1;
        }
        self.name = [0; PLANT_NAME_BYTES];
        self.name[..end].copy_from_slice(&name.as_bytes()[..end]);
    }

    /// Checks header, joint count, flags, the name (1 to 32 bytes of UTF-8 before the
    /// first NUL), every used link length (finite, in
    /// [`MIN_LINK_LENGTH_MM`]`..=`[`MAX_LINK_LENGTH_MM`]) and limit (as in
    /// `JointState`: finite, |angle| <= `max_abs_angle_rad`, `min < max`,
    /// `0 < max_velocity <= max_abs_joint_velocity_rad_s`).
    pub fn validate(
        &self,
        now_ns: u64,
        p: &ValidationParams,
    ) -> Result<ValidPlantDescription, Rejection> {
        check_header(&self.header, now_ns, p)?;
        let src = self.header.source_id;
        let n = validate::joint_count(self.joint_count, None, src)?;
        validate::flags("flags", self.flags, DESCRIPTION_KNOWN_FLAGS, src)?;
        let name_len = self
            .name
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(PLANT_NAME_BYTES);
        if let Err(e) = core::str::from_utf8(&self.name[..name_len]) {
            return Err(Rejection::InvalidText {
                field: "name",
                valid_up_to: e.valid_up_to(),
                source_id: src,
            });
        }
        if name_len == 0 {
            return Err(Rejection::OutOfRange {
                field: "name (bytes before the first NUL)",
                index: 0,
                value: 0.0,
                min: 1.0,
                max: PLANT_NAME_BYTES as f64,
                source_id: src,
            });
        }
        let mut out = ValidPlantDescription {
            header: self.header,
            joint_count: n,
            name: self.name,
            name_len,
            link_length_mm: [0.0; MAX_JOINTS],
            limits: [JointLimit::default(); MAX_JOINTS],
        };
        let (angle, speed) = (p.max_abs_angle_rad, p.max_abs_joint_velocity_rad_s);
        for i in 0..n {
            out.link_length_mm[i] = validate::within(
                "link_length_mm",
                i,
                self.link_length_mm[i],
                MIN_LINK_LENGTH_MM..=MAX_LINK_LENGTH_MM,
                src,
            )?;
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
        Ok(out)
    }
}

/// A [`PlantDescription`] that passed validation. Entries at and above `joint_count`
/// are 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidPlantDescription {
    /// Header of the message.
    pub header: Header,
    /// Joints in use, `1..=MAX_JOINTS`.
    pub joint_count: usize,
    name: [u8; PLANT_NAME_BYTES],
    name_len: usize,
    /// Link lengths, mm.
    pub link_length_mm: [f64; MAX_JOINTS],
    /// Joint limits.
    pub limits: [JointLimit; MAX_JOINTS],
}

impl ValidPlantDescription {
    /// The plant's name.
    pub fn name(&self) -> &str {
        core::str::from_utf8(&self.name[..self.name_len]).unwrap_or("?")
    }

    /// The arm's reach: the sum of its link lengths, mm.
    pub fn reach_mm(&self) -> f64 {
        self.link_length_mm[..self.joint_count].iter().sum()
    }

    /// Whether `self` and `other` describe the same arm (name, joints, lengths and
    /// limits; the header aside).
    pub fn same_arm(&self, other: &Self) -> bool {
        self.name() == other.name()
            && self.joint_count == other.joint_count
            && self.link_length_mm == other.link_length_mm
            && self.limits == other.limits
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Message;
    use crate::reject::{RejectReason, reason_of};
    use std::mem::offset_of;

    const NOW: u64 = 5_000_000_000;

    fn good() -> PlantDescription {
        let mut m = PlantDescription {
            header: Header::new(7, 3, NOW - 1_000),
            joint_count: 6,
            ..PlantDescription::default()
        };
        m.set_name("test arm");
        for i in 0..6 {
            m.link_length_mm[i] = 150.0;
            m.position_min_rad[i] = -2.9;
            m.position_max_rad[i] = 2.9;
            m.velocity_max_rad_s[i] = 2.0;
        }
        m
    }

    fn reason(m: &PlantDescription) -> Option<RejectReason> {
        reason_of(m.validate(NOW, &ValidationParams::default()))
    }

    #[test]
    fn layout_matches_the_specification() {
        assert_eq!(offset_of!(PlantDescription, header), 0);
        assert_eq!(offset_of!(PlantDescription, joint_count), 24);
        assert_eq!(offset_of!(PlantDescription, flags), 28);
        assert_eq!(offset_of!(PlantDescription, name), 32);
        assert_eq!(offset_of!(PlantDescription, link_length_mm), 64);
        assert_eq!(offset_of!(PlantDescription, position_min_rad), 160);
        assert_eq!(offset_of!(PlantDescription, position_max_rad), 256);
        assert_eq!(offset_of!(PlantDescription, velocity_max_rad_s), 352);
        assert_eq!(size_of::<PlantDescription>(), 448);
    }

    #[test]
    fn good_description_passes_with_its_name_and_reach() {
        let mut m = good();
        m.link_length_mm[9] = f64::NAN; // beyond joint_count: ignored
        let v = m
            .validate(NOW, &ValidationParams::default())
            .expect("good description");
        assert_eq!(v.name(), "test arm");
        assert_eq!(v.joint_count, 6);
        assert_eq!(v.reach_mm(), 900.0);
        assert_eq!(v.link_length_mm[9], 0.0);
        assert_eq!(v.limits[5].max_rad, 2.9);
        assert!(v.same_arm(&v));
        let mut long = good();
        long.set_name(&"é".repeat(20)); // 40 bytes: cut at 32, on a boundary
        let v = long
            .validate(NOW, &ValidationParams::default())
            .expect("cut");
        assert_eq!(v.name(), "é".repeat(16));
    }

    #[test]
    fn each_bad_field_is_refused_with_its_reason() {
        let cases: &[crate::validate::Spoil<PlantDescription>] = &[
            (|m| m.joint_count = 0, RejectReason::JointCount),
            (|m| m.joint_count = 13, RejectReason::JointCount),
            (|m| m.flags = 1, RejectReason::UnknownFlags),
            (|m| m.name = [0; PLANT_NAME_BYTES], RejectReason::OutOfRange),
            (|m| m.name[0] = 0xff, RejectReason::InvalidText),
            (|m| m.link_length_mm[2] = f64::NAN, RejectReason::NotFinite),
            (|m| m.link_length_mm[2] = 0.0, RejectReason::OutOfRange),
            (|m| m.link_length_mm[5] = 2e4, RejectReason::OutOfRange),
            (
                |m| m.position_min_rad[1] = 3.0,
                RejectReason::InconsistentLimits,
            ),
            (
                |m| m.velocity_max_rad_s[0] = 0.0,
                RejectReason::InconsistentLimits,
            ),
            (|m| m.position_max_rad[4] = 20.0, RejectReason::OutOfRange),
        ];
        crate::validate::assert_refusals(good, |m| &mut m.header, reason, NOW, cases);
    }

    #[test]
    fn from_bytes_rejects_wrong_lengths() {
        assert!(PlantDescription::from_bytes(&[0u8; PLANT_DESCRIPTION_SIZE - 1]).is_none());
        let m = good();
        let zero = PlantDescription::from_bytes(&[0u8; PLANT_DESCRIPTION_SIZE]).expect("size");
        assert_eq!(zero.joint_count, 0);
        assert!(m.validate(NOW, &ValidationParams::default()).is_ok());
    }
}
