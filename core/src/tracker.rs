//! One control tick (the tracking part of Fig. 8): task-space law, feedforward,
//! end-effector shaping, then the avoidance method's joint step.
//!
//! ```text
//! e      = X_goal - X                         (attitude wrapped)
//! dX     = law(e, |v_goal|, dt) + v_goal dt   (eqs. 2-5 or 7-10), speed-capped
//! dX_xy  = LRCM(dX_xy)  or  dX_xy + F_apf dt  (eqs. 23-28 / 32; `ee_avoidance`)
//! Theta  = method(dX)                         (avoid::Method: the paper's DLS + null
//!                                              space + guard, or the constrained QP)
//! ```
//!
//! [`Tracker::tick`] allocates nothing and reads no clock: `dt` comes in.

use crate::arm::{ArmModel, Frames, JointLimits};
use crate::avoid::{AvoidParams, Avoider, EeAvoidance, Method, MethodOutput, Step, apf, lrcm};
use crate::control::{ControlLaw, TaskController};
use crate::dls::DlsParams;
use crate::types::*;

/// Everything that shapes a tick, with the paper's values by default (the paper's
/// avoidance method included: scenario files default to the constrained one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerParams {
    /// Task-space law (default: the virtual controller, Table 5).
    pub law: ControlLaw,
    /// Damped least squares.
    pub dls: DlsParams,
    /// Avoidance parameters (Table 4).
    pub avoid: AvoidParams,
    /// End-effector shaping of the task step (LRCM, potential field or none).
    pub ee_avoidance: EeAvoidance,
    /// How the joint step keeps the arm off the obstacles.
    pub method: Method,
    /// Cap on the end-effector's commanded speed, mm/s (the whole planned step,
    /// feedforward included, is scaled down to it). Avoidance needs time to act:
    /// at 400 mm/s the end-effector crosses the 80 mm safe area in 0.2 s. Typical: 400.
    pub max_speed_mm_s: f64,
    /// Cap on the commanded attitude rate, rad/s. Typical: 3.
    pub max_rate_rad_s: f64,
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self {
            law: ControlLaw::Virtual(crate::control::VirtualParams::table5()),
            dls: DlsParams::default(),
            avoid: AvoidParams::default(),
            ee_avoidance: EeAvoidance::Lrcm,
            method: Method::Paper(crate::avoid::PaperParams::default()),
            max_speed_mm_s: 400.0,
            max_rate_rad_s: 3.0,
        }
    }
}

/// Where the end-effector should go this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// Target pose `X_obj` (mm, mm, rad).
    pub pose: Pose,
    /// Target velocity (mm/s, mm/s, rad/s): the feedforward `dX_obj / dt`.
    pub velocity: Pose,
}

/// What one tick computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput {
    /// Joint command, rad (within limits, finite).
    pub command: Joints,
    /// Commanded joint velocity `(command - q) / dt`, rad/s.
    pub velocity: Joints,
    /// End-effector pose before the step (controller's model).
    pub pose: Pose,
    /// `X_goal - X` before the step.
    pub error: Pose,
    /// What the avoidance method did.
    pub method: MethodOutput,
}

impl TickOutput {
    /// Whether a joint or speed limit cut the step.
    pub fn clamped(&self) -> bool {
        self.method.clamped
    }
}

/// The per-tick controller: a pure struct; the daemon's adapter owns ports and safety.
#[derive(Debug, Clone)]
pub struct Tracker {
    model: ArmModel,
    jacobian_model: ArmModel,
    limits: JointLimits,
    params: TrackerParams,
    law: TaskController,
    avoider: Avoider,
}

impl Tracker {
    /// A tracker for an arm whose forward kinematics (pose, critical points) use
    /// `model` and whose Jacobian uses `jacobian_model` (the same arm, or Table 2's
    /// wrong lengths for Simulation 2's "Jacobian with errors"), within `limits`.
    pub fn new(
        model: ArmModel,
        jacobian_model: ArmModel,
        limits: JointLimits,
        params: TrackerParams,
    ) -> Self {
        Self {
            model,
            jacobian_model,
            limits,
            law: TaskController::new(params.law),
            avoider: Avoider::new(params.method),
            params,
        }
    }

    /// The controller's arm model.
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    /// The joint limits in force.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The parameters in force.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// The avoidance method's state (read-only: its QP, pairs, guard), for reports
    /// and benchmarks.
    pub fn avoider(&self) -> &Avoider {
        &self.avoider
    }

    /// Forgets the control law's state (after a hold, or a new goal).
    pub fn reset(&mut self) {
        self.law.reset();
    }

    /// A command that holds `q` (clamped into the limits).
    pub fn hold(&self, q: &Joints) -> Joints {
        self.limits.clamp_step(q, &Joints::zeros(), 0.0).0
    }

    fn jacobian(&self, q: &Joints, frames: &crate::arm::Frames) -> Jacobian {
        if self.jacobian_model == self.model {
            self.model.jacobian(frames)
        } else {
            self.jacobian_model.jacobian(&self.jacobian_model.frames(q))
        }
    }

    /// Runs the avoidance method's `call` on the tick's state at `q` (`frames` of
    /// the controller's model).
    fn run(
        &mut self,
        q: &Joints,
        frames: &crate::arm::Frames,
        obstacles: &[Obstacle],
        dt: f64,
        call: impl FnOnce(&mut Avoider, &Step) -> MethodOutput,
    ) -> MethodOutput {
        let j = self.jacobian(q, frames);
        let step = Step {
            model: &self.model,
            frames,
            jacobian: &j,
            q,
            limits: &self.limits,
            dls: &self.params.dls,
            avoid: &self.params.avoid,
            obstacles,
            dt,
        };
        call(&mut self.avoider, &step)
    }

    /// One tick towards the posture `target` at `speed` rad/s (the largest joint's),
    /// keeping clear of `obstacles` (a method that avoids while holding; else it
    /// holds).
    pub fn follow(
        &mut self,
        q: &Joints,
        target: &Joints,
        speed: f64,
        obstacles: &[Obstacle],
        dt: f64,
    ) -> TickOutput {
        let frames = self.model.frames(q);
        let pose = frames.pose();
        let method = self.run(q, &frames, obstacles, dt, |a, step| {
            a.follow(step, target, speed)
        });
        output(q, pose, Pose::zeros(), method, dt)
    }

    /// One tick that holds `home` and, with a method that avoids while holding,
    /// keeps the arm out of the obstacles' way (see [`Method::avoids_while_holding`]).
    pub fn keep_clear(
        &mut self,
        q: &Joints,
        home: &Joints,
        obstacles: &[Obstacle],
        dt: f64,
    ) -> TickOutput {
        let frames = self.model.frames(q);
        let pose = frames.pose();
        let method = self.run(q, &frames, obstacles, dt, |a, step| a.hold(step, home));
        output(q, pose, Pose::zeros(), method, dt)
    }

    /// One tick from measured joints `q` towards `goal`, avoiding `obstacles`.
    pub fn tick(&mut self, q: &Joints, goal: &Goal, obstacles: &[Obstacle], dt: f64) -> TickOutput {
        let frames = self.model.frames(q);
        let pose = frames.pose();
        let (dx, error) = task_step(&mut self.law, &self.params, &frames, goal, obstacles, dt);
        let shaping = !matches!(self.params.ee_avoidance, EeAvoidance::Off);
        let method = self.run(q, &frames, obstacles, dt, |a, step| {
            a.track(step, shaping, dx)
        });
        output(q, pose, error, method, dt)
    }
}

/// The tick's task step `dX` (mm, mm, rad per tick) and the pose error `e`: the
/// control law's step towards `goal` plus its feedforward (eqs. 2-5 or 7-10),
/// speed-capped, then the end-effector avoidance (LRCM, eqs. 23-28, or the
/// potential field). The bench's naive tick (`pursuit bench`) shares it.
pub fn task_step(
    law: &mut TaskController,
    p: &TrackerParams,
    frames: &Frames,
    goal: &Goal,
    obstacles: &[Obstacle],
    dt: f64,
) -> (Pose, Pose) {
    let pose = frames.pose();
    let mut error = goal.pose - pose;
    error.z = wrap_angle(error.z);
    let speed = goal.velocity.xy().norm();
    let mut dx = law.step(&error, speed, dt) + goal.velocity * dt;
    let step = dx.xy().norm();
    let max_step = p.max_speed_mm_s * dt;
    if step > max_step && step > 0.0 {
        dx.x *= max_step / step;
        dx.y *= max_step / step;
    }
    dx.z = dx.z.clamp(-p.max_rate_rad_s * dt, p.max_rate_rad_s * dt);

    let ee = frames.end_effector();
    match p.ee_avoidance {
        EeAvoidance::Lrcm => {
            let d = lrcm::deflect(dx.xy(), ee, goal.pose.xy(), obstacles, &p.avoid);
            dx.x = d.x;
            dx.y = d.y;
        }
        EeAvoidance::Apf => {
            let f = apf::repulsion(ee, obstacles, &p.avoid) * dt;
            dx.x += f.x;
            dx.y += f.y;
        }
        EeAvoidance::Off => {}
    }
    (dx, error)
}

fn output(q: &Joints, pose: Pose, error: Pose, method: MethodOutput, dt: f64) -> TickOutput {
    let velocity = if dt > 0.0 {
        (method.command - q) / dt
    } else {
        Joints::zeros()
    };
    TickOutput {
        command: method.command,
        velocity,
        pose,
        error,
        method,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::joints_from;
    use proptest::prelude::*;

    fn tracker() -> Tracker {
        let limits = JointLimits::uniform(6, -2.9, 2.9, 2.0).expect("limits");
        Tracker::new(
            ArmModel::paper(),
            ArmModel::paper(),
            limits,
            TrackerParams::default(),
        )
    }

    proptest! {
        #[test]
        fn commands_stay_finite_and_within_limits(
            q in proptest::collection::vec(-2.9f64..2.9, 6),
            gx in -2000.0f64..2000.0, gy in -2000.0f64..2000.0, gz in -10.0f64..10.0,
            vx in -1000.0f64..1000.0, vy in -1000.0f64..1000.0,
            obs in proptest::collection::vec((-900.0f64..900.0, -900.0f64..900.0, 1.0f64..60.0), 0..6),
            dt in 1e-4f64..0.02,
        ) {
            let mut t = tracker();
            let q = joints_from(&q).expect("joints");
            let obstacles: Vec<Obstacle> = obs.iter().map(|&(x, y, r)| Obstacle::still(Point::new(x, y), r)).collect();
            let goal = Goal { pose: Pose::new(gx, gy, gz), velocity: Pose::new(vx, vy, 0.0) };
            for _ in 0..3 {
                let out = t.tick(&q, &goal, &obstacles, dt);
                let lim = t.limits();
                for i in 0..6 {
                    prop_assert!(out.command[i].is_finite());
                    prop_assert!(out.command[i] >= lim.min[i] && out.command[i] <= lim.max[i]);
                    prop_assert!((out.command[i] - q[i]).abs() <= lim.max_velocity[i] * dt + 1e-12);
                }
                for i in 6..MAX_JOINTS {
                    prop_assert_eq!(out.command[i], 0.0);
                }
            }
        }
    }

    #[test]
    fn non_finite_goal_holds_still() {
        let mut t = tracker();
        let q = joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("joints");
        let goal = Goal {
            pose: Pose::new(f64::NAN, 0.0, 0.0),
            velocity: Pose::zeros(),
        };
        let out = t.tick(&q, &goal, &[], 0.001);
        assert!(out.command.iter().all(|v| v.is_finite()));
        assert!(
            (out.command - q).norm() < 1e-12,
            "moved on a NaN goal: {:?}",
            out.command - q
        );
    }

    #[test]
    fn contact_guard_stops_a_link_short_of_an_obstacle() {
        let mut t = tracker();
        let q = joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("joints");
        let f = t.model().frames(&q);
        // An obstacle just beside link 3, and a goal that sweeps the arm through it.
        let (a, b) = f.link(3);
        let mid = (a + b) / 2.0;
        let dir = (b - a).normalize();
        let ob = Obstacle::still(mid + Point::new(dir.y, -dir.x) * 20.0, 15.0);
        let goal = Goal {
            pose: Pose::new(600.0, -300.0, 0.0),
            velocity: Pose::zeros(),
        };
        let mut q = q;
        for _ in 0..2000 {
            q = t.tick(&q, &goal, &[ob], 0.001).command;
            let c = crate::sim::clearance(&t.model().frames(&q), &[ob]);
            assert!(c > 0.0, "link touched the obstacle: clearance {c}");
        }
    }
}
