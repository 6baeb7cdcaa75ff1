//! Inverse kinematics for the motion planner's goals: damped least-squares
//! iterations (eq. 4 as a solver) from a seed, kept inside the joint limits.

use crate::arm::{ArmModel, JointLimits};
use crate::dls::{Dls, DlsParams};
use crate::types::*;

/// A pose counts as reached within this distance, mm.
pub const POSITION_TOL_MM: f64 = 0.5;
/// ... and this attitude, rad.
pub const ATTITUDE_TOL_RAD: f64 = 0.005;
/// Longest step of one iteration, mm.
const MAX_STEP_MM: f64 = 60.0;
/// Largest attitude step of one iteration, rad.
const MAX_TURN_RAD: f64 = 0.3;

/// Joint angles that put the end-effector of `arm` at `target`, starting from
/// `seed`, each joint at least `margin` rad inside `limits`; `None` if
/// `iterations` do not get there.
pub fn solve(
    arm: &ArmModel,
    limits: &JointLimits,
    target: &Pose,
    seed: &Joints,
    margin: f64,
    iterations: usize,
) -> Option<Joints> {
    let p = DlsParams::default();
    let mut q = *seed;
    let n = arm.joints();
    for i in 0..n {
        q[i] = q[i].clamp(limits.min[i] + margin, limits.max[i] - margin);
    }
    for _ in 0..iterations {
        let frames = arm.frames(&q);
        let pose = frames.pose();
        let mut e = target - pose;
        e.z = wrap_angle(e.z);
        if e.xy().norm() < POSITION_TOL_MM && e.z.abs() < ATTITUDE_TOL_RAD {
            return Some(q);
        }
        let s = e.xy().norm();
        if s > MAX_STEP_MM {
            e.x *= MAX_STEP_MM / s;
            e.y *= MAX_STEP_MM / s;
        }
        e.z = e.z.clamp(-MAX_TURN_RAD, MAX_TURN_RAD);
        let dq = Dls::new(&arm.jacobian(&frames), &p).solve(&e);
        for i in 0..n {
            q[i] = (q[i] + dq[i]).clamp(limits.min[i] + margin, limits.max[i] - margin);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::joints_from;

    #[test]
    fn finds_a_pose_the_arm_can_reach_and_not_one_it_cannot() {
        let arm = ArmModel::paper();
        let limits = JointLimits::uniform(6, -2.9, 2.9, 2.0).expect("limits");
        let truth = joints_from(&[0.4, 0.3, -0.5, 0.6, 0.2, -0.3]).expect("q");
        let target = arm.pose(&truth);
        let q = solve(&arm, &limits, &target, &Joints::zeros(), 0.02, 200).expect("solved");
        let e = arm.pose(&q) - target;
        assert!(e.xy().norm() < POSITION_TOL_MM && wrap_angle(e.z).abs() < ATTITUDE_TOL_RAD);
        for i in 0..6 {
            assert!(q[i].abs() <= 2.9 - 0.02 + 1e-12);
        }
        let far = Pose::new(2000.0, 0.0, 0.0);
        assert!(solve(&arm, &limits, &far, &Joints::zeros(), 0.02, 200).is_none());
    }
}
