//! Scene → client: [`GroundTruth`] with its [`Evaluation`], service
//! `{prefix}/ground_truth`, at the observation rate (default 50 Hz).
//!
//! The scene knows the true object and obstacles and subscribes to the arm's
//! `JointState`, so it evaluates the run (clearance, collisions, grasp) itself; the
//! daemon never sees this message.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::Header;
use crate::message::impl_message;
use crate::reject::Rejection;
use crate::scene_to_daemon::{check_circle, check_obstacle_count, check_pose};
use crate::validate::{self, ValidationParams, check_header};
use crate::{MAX_OBSERVED_OBSTACLES, Topic};

/// `GroundTruth::flags`: the object exists (`object_pose`, `object_velocity` hold it).
pub const TRUTH_OBJECT_PRESENT: u32 = 1 << 0;
/// `GroundTruth::flags`: the scenario has ended (duration elapsed or grasped).
pub const TRUTH_SCENARIO_FINISHED: u32 = 1 << 1;
/// Every defined `GroundTruth::flags` bit.
pub const TRUTH_KNOWN_FLAGS: u32 = TRUTH_OBJECT_PRESENT | TRUTH_SCENARIO_FINISHED;
/// `TrueObstacle::flags`: the entry is an obstacle (else it is ignored).
pub const TRUE_OBSTACLE_VALID: u32 = 1 << 0;
/// Every defined `TrueObstacle::flags` bit.
pub const TRUE_OBSTACLE_KNOWN_FLAGS: u32 = TRUE_OBSTACLE_VALID;

/// `Evaluation::flags`: a joint state has been evaluated (the end-effector fields and
/// `joint_state_*` are meaningful).
pub const EVAL_ARM_KNOWN: u32 = 1 << 0;
/// `Evaluation::flags`: at least one obstacle exists (the clearance fields are
/// meaningful).
pub const EVAL_CLEARANCE_VALID: u32 = 1 << 1;
/// `Evaluation::flags`: the object has been grasped (`grasp_stamp_ns` is set).
pub const EVAL_GRASPED: u32 = 1 << 2;
/// `Evaluation::flags`: the arm touches an obstacle now.
pub const EVAL_IN_COLLISION: u32 = 1 << 3;
/// Every defined `Evaluation::flags` bit.
pub const EVAL_KNOWN_FLAGS: u32 =
    EVAL_ARM_KNOWN | EVAL_CLEARANCE_VALID | EVAL_GRASPED | EVAL_IN_COLLISION;

/// One true obstacle with its velocity. 48 bytes, align 8.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::TrueObstacle")]
pub struct TrueObstacle {
    /// Offset 0. Centre x, mm.
    pub x_mm: f64,
    /// Offset 8. Centre y, mm.
    pub y_mm: f64,
    /// Offset 16. Radius, mm, > 0.
    pub radius_mm: f64,
    /// Offset 24. Centre velocity x, mm/s.
    pub vx_mm_s: f64,
    /// Offset 32. Centre velocity y, mm/s.
    pub vy_mm_s: f64,
    /// Offset 40. Identity, the same as in `Observation`.
    pub id: u32,
    /// Offset 44. `TRUE_OBSTACLE_*` bits.
    pub flags: u32,
}

pin_layout!(
    /// Size of [`TrueObstacle`] in bytes.
    TRUE_OBSTACLE_SIZE: TrueObstacle = 48, fields 5 * 8 + 4 + 4
);

/// How the run goes, judged by the scene against the true geometry. 80 bytes, align 8.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::Evaluation")]
pub struct Evaluation {
    /// Offset 0. `header.sequence` of the `JointState` evaluated.
    pub joint_state_sequence: u64,
    /// Offset 8. `header.stamp_ns` of that `JointState`, ns.
    pub joint_state_stamp_ns: u64,
    /// Offset 16. When the scenario started, `CLOCK_MONOTONIC` ns.
    pub scenario_start_ns: u64,
    /// Offset 24. When the grasp happened, `CLOCK_MONOTONIC` ns; 0 until then.
    pub grasp_stamp_ns: u64,
    /// Offset 32. Smallest arm-to-obstacle surface distance so far, mm (< 0: overlap).
    pub min_clearance_mm: f64,
    /// Offset 40. Arm-to-obstacle surface distance now, mm.
    pub clearance_mm: f64,
    /// Offset 48. Distance from end effector to object, mm (>= 0).
    pub ee_position_error_mm: f64,
    /// Offset 56. |wrapped end-effector orientation minus object psi|, rad, in [0, pi].
    pub ee_orientation_error_rad: f64,
    /// Offset 64. Collisions begun so far (each contact counts once until it ends).
    pub collisions: u64,
    /// Offset 72. `EVAL_*` bits.
    pub flags: u32,
    /// Offset 76. Obstacles in contact with the arm now.
    pub contacts: u32,
}

pin_layout!(
    /// Size of [`Evaluation`] in bytes.
    EVALUATION_SIZE: Evaluation = 80, fields 9 * 8 + 4 + 4
);

/// The true scene and its evaluation. 1696 bytes, align 8.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::GroundTruth")]
pub struct GroundTruth {
    /// Offset 0.
    pub header: Header,
    /// Offset 24. `TRUTH_*` bits.
    pub flags: u32,
    /// Offset 28. Entries of `obstacles` in use, `0..=MAX_OBSERVED_OBSTACLES`.
    pub obstacle_count: u32,
    /// Offset 32. True object pose: x mm, y mm, psi rad.
    pub object_pose: [f64; 3],
    /// Offset 56. True object velocity: mm/s, mm/s, rad/s.
    pub object_velocity: [f64; 3],
    /// Offset 80. True obstacles; the first `obstacle_count` are read.
    pub obstacles: [TrueObstacle; MAX_OBSERVED_OBSTACLES],
    /// Offset 1616. Evaluation against the arm's joint state.
    pub evaluation: Evaluation,
}

pin_layout!(
    /// Size of [`GroundTruth`] in bytes.
    GROUND_TRUTH_SIZE: GroundTruth = 1696, fields 24 + 4 + 4 + 6 * 8 + MAX_OBSERVED_OBSTACLES * TRUE_OBSTACLE_SIZE + EVALUATION_SIZE
);

impl Default for GroundTruth {
    fn default() -> Self {
        Self {
            header: Header::default(),
            flags: 0,
            obstacle_count: 0,
            object_pose: [0.0; 3],
            object_velocity: [0.0; 3],
            obstacles: [TrueObstacle::default(); MAX_OBSERVED_OBSTACLES],
            evaluation: Evaluation::default(),
        }
    }
}

impl_message!(GroundTruth, Topic::GroundTruth, GROUND_TRUTH_SIZE, |r| {
    let mut m = Self {
        header: Header::read(r),
        flags: r.u32(),
        obstacle_count: r.u32(),
        object_pose: r.f64s(),
        object_velocity: r.f64s(),
        ..Self::default()
    };
    for o in &mut m.obstacles {
        *o = TrueObstacle {
            x_mm: r.f64(),
            y_mm: r.f64(),
            radius_mm: r.f64(),
            vx_mm_s: r.f64(),
            vy_mm_s: r.f64(),
            id: r.u32(),
            flags: r.u32(),
        };
    }
    m.evaluation = Evaluation {
        joint_state_sequence: r.u64(),
        joint_state_stamp_ns: r.u64(),
        scenario_start_ns: r.u64(),
        grasp_stamp_ns: r.u64(),
        min_clearance_mm: r.f64(),
        clearance_mm: r.f64(),
        ee_position_error_mm: r.f64(),
        ee_orientation_error_rad: r.f64(),
        collisions: r.u64(),
        flags: r.u32(),
        contacts: r.u32(),
    };
    m
});

impl GroundTruth {
    /// Checks header, flags, the object pose and velocity when present, the obstacle
    /// count, every valid obstacle among the first `obstacle_count` (as in
    /// `Observation`, plus |velocity| <= `max_abs_speed_mm_s`), and the evaluation
    /// fields its flags declare meaningful. Returns the message itself: the client
    /// only displays it.
    pub fn validate(&self, now_ns: u64, p: &ValidationParams) -> Result<&Self, Rejection> {
        check_header(&self.header, now_ns, p)?;
        let src = self.header.source_id;
        let flags = validate::flags("flags", self.flags, TRUTH_KNOWN_FLAGS, src)?;
        let count = check_obstacle_count(self.obstacle_count, src)?;
        if flags & TRUTH_OBJECT_PRESENT != 0 {
            check_pose("object_pose", &self.object_pose, p, src)?;
            let v = &self.object_velocity;
            validate::symmetric("object_velocity", 0, v[0], p.max_abs_speed_mm_s, src)?;
            validate::symmetric("object_velocity", 1, v[1], p.max_abs_speed_mm_s, src)?;
            validate::symmetric(
                "object_velocity",
                2,
                v[2],
                p.max_abs_joint_velocity_rad_s,
                src,
            )?;
        }
        for (i, o) in self.obstacles.iter().take(count).enumerate() {
            let f = validate::flags("obstacles.flags", o.flags, TRUE_OBSTACLE_KNOWN_FLAGS, src)?;
            if f & TRUE_OBSTACLE_VALID == 0 {
                continue;
            }
            check_circle(
                i,
                (o.x_mm, o.y_mm, o.radius_mm),
                p,
                src,
                ["obstacles.x_mm", "obstacles.y_mm", "obstacles.radius_mm"],
            )?;
            validate::symmetric("obstacles.vx_mm_s", i, o.vx_mm_s, p.max_abs_speed_mm_s, src)?;
            validate::symmetric("obstacles.vy_mm_s", i, o.vy_mm_s, p.max_abs_speed_mm_s, src)?;
        }
        self.evaluation.check(p, src)?;
        Ok(self)
    }
}

impl Evaluation {
    fn check(&self, p: &ValidationParams, src: u32) -> Result<(), Rejection> {
        let flags = validate::flags("evaluation.flags", self.flags, EVAL_KNOWN_FLAGS, src)?;
        let reach = 2.0 * p.max_abs_coordinate_mm;
        if flags & EVAL_ARM_KNOWN != 0 {
            let e = self.ee_position_error_mm;
            validate::within("evaluation.ee_position_error_mm", 0, e, 0.0..=reach, src)?;
            let o = self.ee_orientation_error_rad;
            let pi = core::f64::consts::PI;
            validate::within("evaluation.ee_orientation_error_rad", 0, o, 0.0..=pi, src)?;
        }
        if flags & EVAL_CLEARANCE_VALID != 0 {
            validate::symmetric(
                "evaluation.min_clearance_mm",
                0,
                self.min_clearance_mm,
                reach,
                src,
            )?;
            validate::symmetric("evaluation.clearance_mm", 0, self.clearance_mm, reach, src)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reject::{RejectReason, reason_of};
    use std::mem::offset_of;

    const NOW: u64 = 5_000_000_000;

    fn good() -> GroundTruth {
        let mut m = GroundTruth {
            header: Header::new(9, 100, NOW),
            flags: TRUTH_OBJECT_PRESENT,
            obstacle_count: 2,
            object_pose: [300.0, 200.0, 1.0],
            object_velocity: [63.0, 0.0, 0.1],
            ..GroundTruth::default()
        };
        for i in 0..2 {
            m.obstacles[i] = TrueObstacle {
                x_mm: 100.0,
                y_mm: 100.0 * i as f64,
                radius_mm: 30.0,
                vx_mm_s: 8.0,
                vy_mm_s: 0.0,
                id: i as u32,
                flags: TRUE_OBSTACLE_VALID,
            };
        }
        m.evaluation = Evaluation {
            joint_state_sequence: 5,
            joint_state_stamp_ns: NOW - 1_000,
            scenario_start_ns: NOW - 1_000_000_000,
            min_clearance_mm: 12.0,
            clearance_mm: 40.0,
            ee_position_error_mm: 150.0,
            ee_orientation_error_rad: 0.3,
            flags: EVAL_ARM_KNOWN | EVAL_CLEARANCE_VALID,
            ..Evaluation::default()
        };
        m
    }

    fn reason(m: &GroundTruth) -> Option<RejectReason> {
        reason_of(m.validate(NOW, &ValidationParams::default()))
    }

    #[test]
    fn layout_matches_the_specification() {
        assert_eq!(offset_of!(GroundTruth, flags), 24);
        assert_eq!(offset_of!(GroundTruth, obstacle_count), 28);
        assert_eq!(offset_of!(GroundTruth, object_pose), 32);
        assert_eq!(offset_of!(GroundTruth, object_velocity), 56);
        assert_eq!(offset_of!(GroundTruth, obstacles), 80);
        assert_eq!(offset_of!(GroundTruth, evaluation), 1616);
        assert_eq!(offset_of!(TrueObstacle, vx_mm_s), 24);
        assert_eq!(offset_of!(TrueObstacle, id), 40);
        assert_eq!(offset_of!(TrueObstacle, flags), 44);
        assert_eq!(offset_of!(Evaluation, grasp_stamp_ns), 24);
        assert_eq!(offset_of!(Evaluation, min_clearance_mm), 32);
        assert_eq!(offset_of!(Evaluation, ee_orientation_error_rad), 56);
        assert_eq!(offset_of!(Evaluation, collisions), 64);
        assert_eq!(offset_of!(Evaluation, flags), 72);
        assert_eq!(offset_of!(Evaluation, contacts), 76);
        assert_eq!(size_of::<GroundTruth>(), 1696);
    }

    #[test]
    fn fields_not_declared_meaningful_are_ignored() {
        let mut m = good();
        m.flags = 0;
        m.object_pose = [f64::NAN; 3];
        m.evaluation.flags = 0;
        m.evaluation.clearance_mm = f64::NAN;
        m.evaluation.ee_position_error_mm = -1.0;
        assert_eq!(reason(&m), None);
    }

    #[test]
    fn each_bad_field_is_refused_with_its_reason() {
        let cases: &[crate::validate::Spoil<GroundTruth>] = &[
            (|m| m.flags = 1 << 9, RejectReason::UnknownFlags),
            (|m| m.obstacle_count = 40, RejectReason::ObstacleCount),
            (|m| m.object_pose[1] = f64::NAN, RejectReason::NotFinite),
            (|m| m.object_velocity[0] = 1e9, RejectReason::OutOfRange),
            (
                |m| m.obstacles[1].radius_mm = -3.0,
                RejectReason::OutOfRange,
            ),
            (
                |m| m.obstacles[0].vy_mm_s = f64::NAN,
                RejectReason::NotFinite,
            ),
            (|m| m.evaluation.flags = 1 << 5, RejectReason::UnknownFlags),
            (
                |m| m.evaluation.ee_position_error_mm = -1.0,
                RejectReason::OutOfRange,
            ),
            (
                |m| m.evaluation.ee_orientation_error_rad = 4.0,
                RejectReason::OutOfRange,
            ),
            (
                |m| m.evaluation.min_clearance_mm = f64::INFINITY,
                RejectReason::NotFinite,
            ),
        ];
        crate::validate::assert_refusals(good, |m| &mut m.header, reason, NOW, cases);
    }
}
