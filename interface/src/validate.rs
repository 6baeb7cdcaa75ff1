//! Validation shared by every message: the limits, the header check, and small
//! helpers that turn a raw field into a checked value or a [`Rejection`].
//!
//! Validation never reads a clock: the caller passes `now_ns` (`CLOCK_MONOTONIC`).
//! It never allocates and never panics, whatever the bytes (the proptests feed it
//! arbitrary ones).

use std::ops::RangeInclusive;

use crate::header::Header;
use crate::header::PROTOCOL_VERSION;
use crate::reject::Rejection;

/// Ranges a receiver accepts. Values outside are refused, never clamped: a plant or
/// scene that sends them is broken and its message is not trusted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidationParams {
    /// How far `stamp_ns` may lead the receiver's clock, ns. Publishers and receivers
    /// share one `CLOCK_MONOTONIC`, so a lead is only reading-order jitter. Typical 1 ms.
    pub max_future_ns: u64,
    /// How old `stamp_ns` may be at validation, ns. Refuses a dead publisher's last
    /// sample, which iceoryx2 hands to a new subscriber as history. Typical 500 ms.
    pub max_age_ns: u64,
    /// Largest |angle| accepted for joint positions, joint limits and the object's
    /// orientation psi, rad. Angles need not be wrapped; 4 pi (two turns) by default.
    pub max_abs_angle_rad: f64,
    /// Largest |joint velocity| and joint velocity limit accepted, rad/s. Typical 50.
    pub max_abs_joint_velocity_rad_s: f64,
    /// Largest |x| or |y| accepted for object and obstacle positions, mm. Typical 1e5
    /// (100 m: far beyond any reach, small enough to keep the geometry well-conditioned).
    pub max_abs_coordinate_mm: f64,
    /// Largest obstacle radius accepted, mm (radii must also be > 0). Typical 1e4.
    pub max_radius_mm: f64,
    /// Largest |linear velocity| accepted in ground truth, mm/s. Typical 1e5.
    pub max_abs_speed_mm_s: f64,
}

impl Default for ValidationParams {
    fn default() -> Self {
        Self {
            max_future_ns: 1_000_000,
            max_age_ns: 500_000_000,
            max_abs_angle_rad: 4.0 * core::f64::consts::PI,
            max_abs_joint_velocity_rad_s: 50.0,
            max_abs_coordinate_mm: 1.0e5,
            max_radius_mm: 1.0e4,
            max_abs_speed_mm_s: 1.0e5,
        }
    }
}

/// Checks the protocol version and the stamp against `now_ns`.
pub fn check_header(h: &Header, now_ns: u64, p: &ValidationParams) -> Result<(), Rejection> {
    let source_id = h.source_id;
    if h.protocol_version != PROTOCOL_VERSION {
        return Err(Rejection::ProtocolVersion {
            got: h.protocol_version,
            expected: PROTOCOL_VERSION,
            source_id,
        });
    }
    if h.stamp_ns > now_ns.saturating_add(p.max_future_ns) {
        return Err(Rejection::StampInFuture {
            stamp_ns: h.stamp_ns,
            now_ns,
            tolerance_ns: p.max_future_ns,
            source_id,
        });
    }
    if now_ns.saturating_sub(h.stamp_ns) > p.max_age_ns {
        return Err(Rejection::StampTooOld {
            stamp_ns: h.stamp_ns,
            now_ns,
            max_age_ns: p.max_age_ns,
            source_id,
        });
    }
    Ok(())
}

/// `value` if it is finite and within `[-max_abs, max_abs]`.
pub(crate) fn symmetric(
    field: &'static str,
    index: usize,
    value: f64,
    max_abs: f64,
    source_id: u32,
) -> Result<f64, Rejection> {
    within(field, index, value, -max_abs..=max_abs, source_id)
}

/// `value` if it is finite and within `range`.
pub(crate) fn within(
    field: &'static str,
    index: usize,
    value: f64,
    range: RangeInclusive<f64>,
    source_id: u32,
) -> Result<f64, Rejection> {
    if !value.is_finite() {
        return Err(Rejection::NotFinite {
            field,
            index,
            value,
            source_id,
        });
    }
    if !range.contains(&value) {
        let (min, max) = range.into_inner();
        return Err(Rejection::OutOfRange {
            field,
            index,
            value,
            min,
            max,
            source_id,
        });
    }
    Ok(value)
}

/// `value` if it sets no bit outside `known`.
pub(crate) fn flags(
    field: &'static str,
    value: u32,
    known: u32,
    source_id: u32,
) -> Result<u32, Rejection> {
    if value & !known != 0 {
        return Err(Rejection::UnknownFlags {
            field,
            value,
            known,
            source_id,
        });
    }
    Ok(value)
}

/// `joint_count` as a `usize` if it is in `1..=MAX_JOINTS` and, when given, equals
/// `expected`.
pub(crate) fn joint_count(
    got: u32,
    expected: Option<usize>,
    source_id: u32,
) -> Result<usize, Rejection> {
    let max = crate::MAX_JOINTS as u32;
    if got == 0 || got > max {
        return Err(Rejection::JointCount {
            got,
            min: 1,
            max,
            source_id,
        });
    }
    if let Some(e) = expected
        && e != got as usize
    {
        return Err(Rejection::JointCountMismatch {
            got,
            expected: u32::try_from(e).unwrap_or(u32::MAX),
            source_id,
        });
    }
    Ok(got as usize)
}

/// Test table entry: a way to spoil a good message, and the reason it must cause.
#[cfg(test)]
pub(crate) type Spoil<T> = (fn(&mut T), crate::reject::RejectReason);

/// For the message tests: `reason` (the message's validation at `now`, default
/// parameters) accepts `good()`, and refuses for its reason a copy of it spoiled by
/// each of `cases`, and by each header case every message shares: another protocol
/// version, a stamp too far ahead, a stamp too old (through `header`).
#[cfg(test)]
pub(crate) fn assert_refusals<T>(
    good: impl Fn() -> T,
    header: fn(&mut T) -> &mut Header,
    reason: impl Fn(&T) -> Option<crate::reject::RejectReason>,
    now: u64,
    cases: &[Spoil<T>],
) {
    use crate::reject::RejectReason as R;
    let p = ValidationParams::default();
    assert_eq!(reason(&good()), None, "the good message is refused");
    let header_cases = [
        (
            Header {
                protocol_version: PROTOCOL_VERSION + 1,
                ..*header(&mut good())
            },
            R::ProtocolVersion,
        ),
        (
            Header {
                stamp_ns: now + p.max_future_ns + 1_000_000,
                ..*header(&mut good())
            },
            R::StampInFuture,
        ),
        (
            Header {
                stamp_ns: now - p.max_age_ns - 1_000_000,
                ..*header(&mut good())
            },
            R::StampTooOld,
        ),
    ];
    for (h, want) in header_cases {
        let mut m = good();
        *header(&mut m) = h;
        assert_eq!(reason(&m), Some(want), "header {h:?}");
    }
    for (i, (spoil, want)) in cases.iter().enumerate() {
        let mut m = good();
        spoil(&mut m);
        assert_eq!(reason(&m), Some(*want), "case {i}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reject::RejectReason;

    const NOW: u64 = 10_000_000_000;

    #[test]
    fn header_accepts_current_version_and_fresh_stamp() {
        let p = ValidationParams::default();
        assert_eq!(check_header(&Header::new(7, 1, NOW), NOW, &p), Ok(()));
        // Exactly at the tolerances is still fine.
        let lead = Header::new(7, 1, NOW + p.max_future_ns);
        assert_eq!(check_header(&lead, NOW, &p), Ok(()));
        let old = Header::new(7, 1, NOW - p.max_age_ns);
        assert_eq!(check_header(&old, NOW, &p), Ok(()));
    }

    #[test]
    fn header_refusals_carry_their_reason() {
        let p = ValidationParams::default();
        let mut h = Header::new(7, 1, NOW);
        h.protocol_version = 0;
        let e = check_header(&h, NOW, &p).expect_err("version 0");
        assert_eq!(
            e.to_string(),
            "protocol version 0 from source 7, expected 2"
        );

        let future = Header::new(7, 1, NOW + p.max_future_ns + 1);
        let e = check_header(&future, NOW, &p).expect_err("future");
        assert_eq!(e.reason(), RejectReason::StampInFuture);

        let old = Header::new(7, 1, NOW - p.max_age_ns - 1);
        let e = check_header(&old, NOW, &p).expect_err("old");
        assert_eq!(e.reason(), RejectReason::StampTooOld);

        // Extreme values do not overflow.
        let far = Header::new(7, 1, u64::MAX);
        assert_eq!(
            check_header(&far, u64::MAX - 1, &p).map_err(|e| e.reason()),
            Ok(())
        );
        assert!(check_header(&Header::new(7, 1, 0), u64::MAX, &p).is_err());
    }

    #[test]
    fn range_helpers() {
        assert_eq!(within("x", 0, 1.0, 0.0..=2.0, 1), Ok(1.0));
        assert_eq!(
            within("x", 3, f64::NAN, 0.0..=2.0, 1).map_err(|e| e.reason()),
            Err(RejectReason::NotFinite)
        );
        assert_eq!(
            symmetric("x", 0, -2.5, 2.0, 1).map_err(|e| e.reason()),
            Err(RejectReason::OutOfRange)
        );
        assert_eq!(
            flags("f", 0b100, 0b011, 1).map_err(|e| e.reason()),
            Err(RejectReason::UnknownFlags)
        );
        assert_eq!(joint_count(6, Some(6), 1), Ok(6));
        assert_eq!(
            joint_count(0, None, 1).map_err(|e| e.reason()),
            Err(RejectReason::JointCount)
        );
        assert_eq!(
            joint_count(13, None, 1).map_err(|e| e.reason()),
            Err(RejectReason::JointCount)
        );
        assert_eq!(
            joint_count(5, Some(6), 1).map_err(|e| e.reason()),
            Err(RejectReason::JointCountMismatch)
        );
    }
}
