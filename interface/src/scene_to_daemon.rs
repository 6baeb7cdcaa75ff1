//! Scene → daemon: [`Observation`], service `{prefix}/observation`, default 50 Hz.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::Header;
use crate::message::impl_message;
use crate::reject::Rejection;
use crate::validate::{self, ValidationParams, check_header};
use crate::wire::Reader;
use crate::{MAX_OBSERVED_OBSTACLES, Topic};

/// `Observation::flags`: `object_pose` holds a measurement (else the object was not
/// seen this frame and the pose is ignored).
pub const OBSERVATION_OBJECT_VALID: u32 = 1 << 0;
/// Every defined `Observation::flags` bit.
pub const OBSERVATION_KNOWN_FLAGS: u32 = OBSERVATION_OBJECT_VALID;
/// `ObservedObstacle::flags`: this entry holds a measurement (else it is ignored).
pub const OBSTACLE_VALID: u32 = 1 << 0;
/// Every defined `ObservedObstacle::flags` bit.
pub const OBSTACLE_KNOWN_FLAGS: u32 = OBSTACLE_VALID;

/// One measured circular obstacle. 32 bytes, align 8.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::ObservedObstacle")]
pub struct ObservedObstacle {
    /// Offset 0. Centre x, mm, base frame.
    pub x_mm: f64,
    /// Offset 8. Centre y, mm, base frame.
    pub y_mm: f64,
    /// Offset 16. Radius, mm, > 0.
    pub radius_mm: f64,
    /// Offset 24. Track identity, stable across observations of the same obstacle (the
    /// daemon estimates obstacle motion per id).
    pub id: u32,
    /// Offset 28. `OBSTACLE_*` bits.
    pub flags: u32,
}

pin_layout!(
    /// Size of [`ObservedObstacle`] in bytes.
    OBSERVED_OBSTACLE_SIZE: ObservedObstacle = 32, fields 3 * 8 + 4 + 4
);

/// A (noisy) measurement of the object's pose and the obstacles. 1080 bytes, align 8.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::Observation")]
pub struct Observation {
    /// Offset 0. `stamp_ns` is when the measurement was taken.
    pub header: Header,
    /// Offset 24. `OBSERVATION_*` bits.
    pub flags: u32,
    /// Offset 28. Entries of `obstacles` in use, `0..=MAX_OBSERVED_OBSTACLES`.
    pub obstacle_count: u32,
    /// Offset 32. Object pose: x mm, y mm, psi rad (orientation in the base frame).
    pub object_pose: [f64; 3],
    /// Offset 56. Obstacles; the first `obstacle_count` are read.
    pub obstacles: [ObservedObstacle; MAX_OBSERVED_OBSTACLES],
}

pin_layout!(
    /// Size of [`Observation`] in bytes.
    OBSERVATION_SIZE: Observation = 1080, fields 24 + 4 + 4 + 3 * 8 + MAX_OBSERVED_OBSTACLES * OBSERVED_OBSTACLE_SIZE
);

impl Default for Observation {
    fn default() -> Self {
        Self {
            header: Header::default(),
            flags: 0,
            obstacle_count: 0,
            object_pose: [0.0; 3],
            obstacles: [ObservedObstacle::default(); MAX_OBSERVED_OBSTACLES],
        }
    }
}

impl ObservedObstacle {
    pub(crate) fn read(r: &mut Reader<'_>) -> Self {
        Self {
            x_mm: r.f64(),
            y_mm: r.f64(),
            radius_mm: r.f64(),
            id: r.u32(),
            flags: r.u32(),
        }
    }
}

impl_message!(Observation, Topic::Observation, OBSERVATION_SIZE, |r| {
    let mut m = Self {
        header: Header::read(r),
        flags: r.u32(),
        obstacle_count: r.u32(),
        object_pose: r.f64s(),
        ..Self::default()
    };
    for o in &mut m.obstacles {
        *o = ObservedObstacle::read(r);
    }
    m
});

/// A validated obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ValidObstacle {
    /// Track identity.
    pub id: u32,
    /// Centre x, mm.
    pub x_mm: f64,
    /// Centre y, mm.
    pub y_mm: f64,
    /// Radius, mm.
    pub radius_mm: f64,
}

/// An [`Observation`] that passed validation. Valid obstacles are packed into the
/// first `obstacle_count` entries (in message order); the rest are default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidObservation {
    /// Header of the message.
    pub header: Header,
    /// Object pose `[x mm, y mm, psi rad]`, if the object was seen.
    pub object_pose: Option<[f64; 3]>,
    /// Valid obstacles in `obstacles`.
    pub obstacle_count: usize,
    /// Packed valid obstacles.
    pub obstacles: [ValidObstacle; MAX_OBSERVED_OBSTACLES],
}

/// Checks one obstacle's centre (|x|, |y| <= `max_abs_coordinate_mm`) and radius
/// (`0 < r <= max_radius_mm`); `field_*` name the fields in messages.
pub(crate) fn check_circle(
    index: usize,
    (x, y, r): (f64, f64, f64),
    p: &ValidationParams,
    src: u32,
    fields: [&'static str; 3],
) -> Result<(f64, f64, f64), Rejection> {
    let c = p.max_abs_coordinate_mm;
    let x = validate::symmetric(fields[0], index, x, c, src)?;
    let y = validate::symmetric(fields[1], index, y, c, src)?;
    let r = validate::within(fields[2], index, r, 0.0..=p.max_radius_mm, src)?;
    if r == 0.0 {
        return Err(Rejection::OutOfRange {
            field: fields[2],
            index,
            value: r,
            min: f64::MIN_POSITIVE,
            max: p.max_radius_mm,
            source_id: src,
        });
    }
    Ok((x, y, r))
}

/// Checks a pose `[x mm, y mm, psi rad]`.
pub(crate) fn check_pose(
    field: &'static str,
    pose: &[f64; 3],
    p: &ValidationParams,
    src: u32,
) -> Result<[f64; 3], Rejection> {
    Ok([
        validate::symmetric(field, 0, pose[0], p.max_abs_coordinate_mm, src)?,
        validate::symmetric(field, 1, pose[1], p.max_abs_coordinate_mm, src)?,
        validate::symmetric(field, 2, pose[2], p.max_abs_angle_rad, src)?,
    ])
}

/// Checks `obstacle_count` against the array size.
pub(crate) fn check_obstacle_count(got: u32, src: u32) -> Result<usize, Rejection> {
    let max = MAX_OBSERVED_OBSTACLES as u32;
    if got > max {
        return Err(Rejection::ObstacleCount {
            got,
            max,
            source_id: src,
        });
    }
    Ok(got as usize)
}

impl Observation {
    /// Checks header, flags, the object pose when valid (|x|, |y| <=
    /// `max_abs_coordinate_mm`, |psi| <= `max_abs_angle_rad`), `obstacle_count`, and
    /// every valid obstacle among the first `obstacle_count` (centre as above,
    /// `0 < radius <= max_radius_mm`, known flags). Invalid obstacles are skipped.
    pub fn validate(
        &self,
        now_ns: u64,
        p: &ValidationParams,
    ) -> Result<ValidObservation, Rejection> {
        check_header(&self.header, now_ns, p)?;
        let src = self.header.source_id;
        let flags = validate::flags("flags", self.flags, OBSERVATION_KNOWN_FLAGS, src)?;
        let count = check_obstacle_count(self.obstacle_count, src)?;
        let mut out = ValidObservation {
            header: self.header,
            object_pose: None,
            obstacle_count: 0,
            obstacles: [ValidObstacle::default(); MAX_OBSERVED_OBSTACLES],
        };
        if flags & OBSERVATION_OBJECT_VALID != 0 {
            out.object_pose = Some(check_pose("object_pose", &self.object_pose, p, src)?);
        }
        for (i, o) in self.obstacles.iter().take(count).enumerate() {
            let f = validate::flags("obstacles.flags", o.flags, OBSTACLE_KNOWN_FLAGS, src)?;
            if f & OBSTACLE_VALID == 0 {
                continue;
            }
            let (x, y, r) = check_circle(
                i,
                (o.x_mm, o.y_mm, o.radius_mm),
                p,
                src,
                ["obstacles.x_mm", "obstacles.y_mm", "obstacles.radius_mm"],
            )?;
            out.obstacles[out.obstacle_count] = ValidObstacle {
                id: o.id,
                x_mm: x,
                y_mm: y,
                radius_mm: r,
            };
            out.obstacle_count += 1;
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

    fn good() -> Observation {
        let mut m = Observation {
            header: Header::new(9, 100, NOW - 3_000_000),
            flags: OBSERVATION_OBJECT_VALID,
            obstacle_count: 3,
            object_pose: [350.0, -120.0, 2.07],
            ..Observation::default()
        };
        for i in 0..3 {
            m.obstacles[i] = ObservedObstacle {
                x_mm: 100.0 * i as f64,
                y_mm: 50.0,
                radius_mm: 40.0,
                id: 10 + i as u32,
                flags: OBSTACLE_VALID,
            };
        }
        m
    }

    fn reason(m: &Observation) -> Option<RejectReason> {
        reason_of(m.validate(NOW, &ValidationParams::default()))
    }

    #[test]
    fn layout_matches_the_specification() {
        assert_eq!(offset_of!(Observation, header), 0);
        assert_eq!(offset_of!(Observation, flags), 24);
        assert_eq!(offset_of!(Observation, obstacle_count), 28);
        assert_eq!(offset_of!(Observation, object_pose), 32);
        assert_eq!(offset_of!(Observation, obstacles), 56);
        assert_eq!(offset_of!(ObservedObstacle, x_mm), 0);
        assert_eq!(offset_of!(ObservedObstacle, y_mm), 8);
        assert_eq!(offset_of!(ObservedObstacle, radius_mm), 16);
        assert_eq!(offset_of!(ObservedObstacle, id), 24);
        assert_eq!(offset_of!(ObservedObstacle, flags), 28);
        assert_eq!(size_of::<Observation>(), 1080);
    }

    #[test]
    fn good_observation_passes_invalid_entries_are_skipped_and_packed() {
        let mut m = good();
        m.obstacles[1].flags = 0;
        m.obstacles[1].radius_mm = f64::NAN; // ignored: not valid
        m.obstacles[7].radius_mm = -1.0; // ignored: beyond obstacle_count
        let v = m
            .validate(NOW, &ValidationParams::default())
            .expect("good observation");
        assert_eq!(v.object_pose, Some([350.0, -120.0, 2.07]));
        assert_eq!(v.obstacle_count, 2);
        assert_eq!(v.obstacles[0].id, 10);
        assert_eq!(v.obstacles[1].id, 12);
        assert_eq!(v.obstacles[1].x_mm, 200.0);

        let mut unseen = good();
        unseen.flags = 0;
        unseen.object_pose = [f64::NAN; 3];
        let v = unseen.validate(NOW, &ValidationParams::default());
        assert_eq!(v.map(|v| v.object_pose), Ok(None));
    }

    #[test]
    fn each_bad_field_is_refused_with_its_reason() {
        let cases: &[crate::validate::Spoil<Observation>] = &[
            (|m| m.flags = 0b11, RejectReason::UnknownFlags),
            (|m| m.obstacle_count = 33, RejectReason::ObstacleCount),
            (|m| m.object_pose[0] = f64::NAN, RejectReason::NotFinite),
            (|m| m.object_pose[2] = 20.0, RejectReason::OutOfRange),
            (|m| m.obstacles[2].flags = 0x80, RejectReason::UnknownFlags),
            (|m| m.obstacles[0].y_mm = 2.0e5, RejectReason::OutOfRange),
            (|m| m.obstacles[1].radius_mm = 0.0, RejectReason::OutOfRange),
            (
                |m| m.obstacles[1].radius_mm = f64::INFINITY,
                RejectReason::NotFinite,
            ),
        ];
        crate::validate::assert_refusals(good, |m| &mut m.header, reason, NOW, cases);
    }

    #[test]
    fn rejection_names_the_obstacle() {
        let mut m = good();
        m.obstacles[2].radius_mm = -5.0;
        let e = m
            .validate(NOW, &ValidationParams::default())
            .expect_err("negative radius");
        assert!(
            matches!(
                e,
                Rejection::OutOfRange {
                    field: "obstacles.radius_mm",
                    index: 2,
                    ..
                }
            ),
            "{e:?}"
        );
    }
}
