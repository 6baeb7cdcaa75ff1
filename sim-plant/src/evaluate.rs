//! Judging the run against the truth, pure: the scenario's true arm at the joint
//! angles a plant reports, against the true object and obstacles at that joint
//! state's time. As `pursuit_core::sim::run` evaluates it: position error, wrapped
//! attitude error, link clearance ([`pursuit_core::sim::clearance`]), end-effector
//! to obstacle-centre distance, grasp at the first state within both grasp
//! tolerances.

use pursuit_core::arm::ArmModel;
use pursuit_core::scenario::Scenario;
use pursuit_core::scene::Scene;
use pursuit_core::sim::clearance;
use pursuit_core::types::{Joints, MAX_OBSTACLES, Obstacle, Point, Pose, wrap_angle};
use pursuit_interface::reject::REJECT_COUNTER_SLOTS;
use pursuit_interface::scene_to_client::{
    EVAL_ARM_KNOWN, EVAL_CLEARANCE_VALID, EVAL_GRASPED, EVAL_IN_COLLISION,
};
use pursuit_interface::{
    Evaluation, JointState, MAX_OBSERVED_OBSTACLES, Rejection, SequenceTracker, ValidationParams,
};

/// A joint state taken for evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmSample {
    /// Its `header.sequence`.
    pub sequence: u64,
    /// Its `header.stamp_ns`, monotonic ns.
    pub stamp_ns: u64,
    /// Joint angles, rad.
    pub q: Joints,
}

/// What the run showed so far (for the exit log; the wire carries most of it in
/// [`Evaluation`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalSummary {
    /// Joint states evaluated.
    pub evaluations: u64,
    /// Scene time of the grasp, s.
    pub t_grasp_s: Option<f64>,
    /// Smallest link-to-obstacle-surface distance, mm (infinite: never evaluated).
    pub min_clearance_mm: f64,
    /// Smallest end-effector-to-obstacle-centre distance, mm.
    pub min_ee_obstacle_mm: f64,
    /// Contacts begun (an obstacle touching the arm counts once until it lets go).
    pub collisions: u64,
    /// Evaluations with some clearance <= 0.
    pub collision_evaluations: u64,
    /// Joint states refused (all reasons).
    pub refused: u64,
}

/// Evaluates joint states against the truth.
#[derive(Debug, Clone)]
pub struct Evaluator {
    arm: ArmModel,
    grasp_position_mm: f64,
    grasp_attitude_rad: f64,
    start_ns: u64,
    validation: ValidationParams,
    tracker: SequenceTracker,
    latest: Option<ArmSample>,
    evaluated: Option<u64>,
    last: Evaluation,
    ee_obstacle_mm: f64,
    in_contact: [bool; MAX_OBSERVED_OBSTACLES],
    truth: [Obstacle; MAX_OBSTACLES],
    summary: EvalSummary,
    refused_by_reason: [u64; REJECT_COUNTER_SLOTS],
}

impl Evaluator {
    /// The scenario's true arm and grasp tolerances; scene time 0 is `start_ns`.
    pub fn from_scenario(s: &Scenario, start_ns: u64) -> Result<Self, pursuit_core::arm::ArmError> {
        let arm = ArmModel::new(&s.arm.lengths_mm)?;
        Ok(Self::new(
            arm,
            s.grasp.position_mm,
            s.grasp.attitude_rad,
            start_ns,
        ))
    }

    /// `arm` (true link lengths), grasp tolerances (mm, rad), scene time origin.
    pub fn new(
        arm: ArmModel,
        grasp_position_mm: f64,
        grasp_attitude_rad: f64,
        start_ns: u64,
    ) -> Self {
        Self {
            arm,
            grasp_position_mm,
            grasp_attitude_rad,
            start_ns,
            validation: ValidationParams::default(),
            tracker: SequenceTracker::new(),
            latest: None,
            evaluated: None,
            last: Evaluation {
                scenario_start_ns: start_ns,
                ..Evaluation::default()
            },
            ee_obstacle_mm: f64::INFINITY,
            in_contact: [false; MAX_OBSERVED_OBSTACLES],
            truth: [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES],
            summary: EvalSummary {
                evaluations: 0,
                t_grasp_s: None,
                min_clearance_mm: f64::INFINITY,
                min_ee_obstacle_mm: f64::INFINITY,
                collisions: 0,
                collision_evaluations: 0,
                refused: 0,
            },
            refused_by_reason: [0; REJECT_COUNTER_SLOTS],
        }
    }

    /// Scene time of `stamp_ns`, s (0 before the origin).
    pub fn scene_time(&self, stamp_ns: u64) -> f64 {
        stamp_ns.saturating_sub(self.start_ns) as f64 / 1e9
    }

    /// Takes a received joint state: validated (joint count must equal the true arm's)
    /// and sequence-checked; the newest valid one is evaluated next.
    pub fn offer_state(&mut self, now_ns: u64, s: &JointState) -> Result<(), Rejection> {
        let checked = s
            .validate(now_ns, &self.validation, Some(self.arm.joints()))
            .and_then(|v| self.tracker.accept(&v.header).map(|_| v));
        match checked {
            Ok(v) => {
                let mut q = Joints::zeros();
                for i in 0..v.joint_count {
                    q[i] = v.position_rad[i];
                }
                self.latest = Some(ArmSample {
                    sequence: v.header.sequence,
                    stamp_ns: v.header.stamp_ns,
                    q,
                });
                Ok(())
            }
            Err(e) => {
                self.summary.refused += 1;
                self.refused_by_reason[e.reason().index()] += 1;
                Err(e)
            }
        }
    }

    /// Refusals by reason code; the caller logs the first of each.
    pub fn refused_by_reason(&self) -> &[u64; REJECT_COUNTER_SLOTS] {
        &self.refused_by_reason
    }

    /// The evaluation at `now_ns`: of the newest accepted joint state if it is no
    /// older than the validation's maximum age (else without `ARM_KNOWN`), each state
    /// evaluated once (a repeated call returns the same result).
    pub fn evaluate(&mut self, now_ns: u64, scene: &Scene) -> Evaluation {
        let sample = self
            .latest
            .filter(|s| now_ns.saturating_sub(s.stamp_ns) <= self.validation.max_age_ns);
        let Some(sample) = sample else {
            self.last.flags &= !(EVAL_ARM_KNOWN | EVAL_CLEARANCE_VALID | EVAL_IN_COLLISION);
            self.last.contacts = 0;
            return self.last;
        };
        if self.evaluated == Some(sample.sequence) {
            return self.last;
        }
        let t = self.scene_time(sample.stamp_ns);
        let object = scene.object_pose(t);
        let n = scene
            .obstacles_at(t, &mut self.truth)
            .min(MAX_OBSERVED_OBSTACLES);
        let truth = self.truth;
        self.evaluate_sample(&sample, object, &truth[..n])
    }

    /// Evaluates `sample` against the true `object` pose and `obstacles` (at the
    /// sample's time).
    pub fn evaluate_sample(
        &mut self,
        sample: &ArmSample,
        object: Pose,
        obstacles: &[Obstacle],
    ) -> Evaluation {
        let frames = self.arm.frames(&sample.q);
        let ee = frames.pose();
        let e = &mut self.last;
        e.joint_state_sequence = sample.sequence;
        e.joint_state_stamp_ns = sample.stamp_ns;
        e.scenario_start_ns = self.start_ns;
        e.ee_position_error_mm = (object.xy() - ee.xy()).norm();
        e.ee_orientation_error_rad = wrap_angle(object.z - ee.z).abs();
        e.flags = EVAL_ARM_KNOWN;
        let n = obstacles.len().min(MAX_OBSERVED_OBSTACLES);
        let s = &mut self.summary;
        if n > 0 {
            e.flags |= EVAL_CLEARANCE_VALID;
            e.clearance_mm = clearance(&frames, &obstacles[..n]);
            s.min_clearance_mm = s.min_clearance_mm.min(e.clearance_mm);
            e.min_clearance_mm = s.min_clearance_mm;
            let mut contacts = 0u32;
            for (k, o) in obstacles[..n].iter().enumerate() {
                let touching = clearance(&frames, core::slice::from_ref(o)) <= 0.0;
                if touching && !self.in_contact[k] {
                    s.collisions += 1;
                }
                self.in_contact[k] = touching;
                contacts += u32::from(touching);
            }
            e.contacts = contacts;
            e.collisions = s.collisions;
            if contacts > 0 {
                e.flags |= EVAL_IN_COLLISION;
                s.collision_evaluations += 1;
            }
            self.ee_obstacle_mm = obstacles[..n]
                .iter()
                .map(|o| (o.centre - ee.xy()).norm())
                .fold(f64::INFINITY, f64::min);
            s.min_ee_obstacle_mm = s.min_ee_obstacle_mm.min(self.ee_obstacle_mm);
        } else {
            e.contacts = 0;
            self.ee_obstacle_mm = f64::INFINITY;
        }
        let within = e.ee_position_error_mm < self.grasp_position_mm
            && e.ee_orientation_error_rad < self.grasp_attitude_rad;
        if within && e.grasp_stamp_ns == 0 {
            e.grasp_stamp_ns = sample.stamp_ns.max(1);
            s.t_grasp_s = Some(sample.stamp_ns.saturating_sub(self.start_ns) as f64 / 1e9);
        }
        if e.grasp_stamp_ns != 0 {
            e.flags |= EVAL_GRASPED;
        }
        s.evaluations += 1;
        self.evaluated = Some(sample.sequence);
        *e
    }

    /// End-effector to nearest obstacle centre at the last evaluation, mm.
    pub fn ee_obstacle_mm(&self) -> f64 {
        self.ee_obstacle_mm
    }

    /// The run so far.
    pub fn summary(&self) -> EvalSummary {
        self.summary
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::Header;

    const MS: u64 = 1_000_000;
    const START: u64 = 1_000 * MS;

    fn eval() -> Evaluator {
        let arm = ArmModel::new(&[100.0, 100.0, 100.0]).expect("arm");
        Evaluator::new(arm, 2.0, 0.02, START)
    }

    fn sample(seq: u64, q: [f64; 3]) -> ArmSample {
        let mut j = Joints::zeros();
        for i in 0..3 {
            j[i] = q[i];
        }
        ArmSample {
            sequence: seq,
            stamp_ns: START + seq * MS,
            q: j,
        }
    }

    #[test]
    fn errors_and_grasp_against_a_known_pose() {
        let mut ev = eval();
        // Straight arm along x: end effector at (300, 0), orientation 0.
        let obj = Pose::new(300.0, 3.0, 0.5);
        let e = ev.evaluate_sample(&sample(1, [0.0; 3]), obj, &[]);
        assert!((e.ee_position_error_mm - 3.0).abs() < 1e-9);
        assert!((e.ee_orientation_error_rad - 0.5).abs() < 1e-12);
        assert_eq!(e.flags, EVAL_ARM_KNOWN);
        assert_eq!(e.grasp_stamp_ns, 0);
        // Within both tolerances: grasped, stamped with the joint state's stamp.
        let e = ev.evaluate_sample(&sample(2, [0.0; 3]), Pose::new(301.0, 0.0, 0.01), &[]);
        assert_eq!(e.flags, EVAL_ARM_KNOWN | EVAL_GRASPED);
        assert_eq!(e.grasp_stamp_ns, START + 2 * MS);
        assert_eq!(ev.summary().t_grasp_s, Some(0.002));
        // The first grasp stays the grasp.
        let e = ev.evaluate_sample(&sample(3, [0.0; 3]), Pose::new(300.0, 0.0, 0.0), &[]);
        assert_eq!(e.grasp_stamp_ns, START + 2 * MS);
        // Position alone is not a grasp.
        let mut ev = eval();
        let e = ev.evaluate_sample(&sample(1, [0.0; 3]), Pose::new(300.0, 0.0, 0.03), &[]);
        assert_eq!(e.flags & EVAL_GRASPED, 0);
        // Attitude error is wrapped.
        let e = ev.evaluate_sample(&sample(2, [0.0; 3]), Pose::new(0.0, 0.0, 6.2), &[]);
        assert!((e.ee_orientation_error_rad - (std::f64::consts::TAU - 6.2)).abs() < 1e-12);
    }

    #[test]
    fn clearance_contacts_and_collisions() {
        let mut ev = eval();
        let straight = sample(1, [0.0; 3]);
        let far = Obstacle::still(Point::new(150.0, 50.0), 10.0);
        let e = ev.evaluate_sample(&straight, Pose::new(0.0, 0.0, 0.0), &[far]);
        assert!((e.clearance_mm - 40.0).abs() < 1e-9);
        assert_eq!(e.flags & EVAL_IN_COLLISION, 0);
        assert!((ev.ee_obstacle_mm() - (150.0f64.powi(2) + 50.0f64.powi(2)).sqrt()).abs() < 1e-9);
        // Two obstacles touch the arm: two contacts begin.
        let on = Obstacle::still(Point::new(150.0, 5.0), 10.0);
        let on2 = Obstacle::still(Point::new(250.0, -5.0), 10.0);
        let e = ev.evaluate_sample(&sample(2, [0.0; 3]), Pose::zeros(), &[far, on, on2]);
        assert_eq!((e.contacts, e.collisions), (2, 2));
        assert!((e.clearance_mm + 5.0).abs() < 1e-9);
        assert_ne!(e.flags & EVAL_IN_COLLISION, 0);
        // Still touching: no new collision.
        let e = ev.evaluate_sample(&sample(3, [0.0; 3]), Pose::zeros(), &[far, on, on2]);
        assert_eq!((e.contacts, e.collisions), (2, 2));
        // One lets go and touches again: one more.
        let e = ev.evaluate_sample(&sample(4, [0.0; 3]), Pose::zeros(), &[far, far, on2]);
        assert_eq!((e.contacts, e.collisions), (1, 2));
        let e = ev.evaluate_sample(&sample(5, [0.0; 3]), Pose::zeros(), &[far, on, on2]);
        assert_eq!((e.contacts, e.collisions), (2, 3));
        assert!((e.min_clearance_mm + 5.0).abs() < 1e-9);
        assert_eq!(ev.summary().collision_evaluations, 4);
        assert!(wire_ok(&e));
    }

    /// The evaluation passes the interface's ground-truth validation.
    fn wire_ok(e: &Evaluation) -> bool {
        let g = pursuit_interface::GroundTruth {
            header: Header::new(1, 1, START),
            evaluation: *e,
            ..Default::default()
        };
        g.validate(START, &ValidationParams::default()).is_ok()
    }

    #[test]
    fn offered_states_are_validated_and_evaluated_once() {
        let scene_s = pursuit_core::scenario::Scenario::from_toml(
            pursuit_core::scenario::builtin::text("fig12").expect("built in"),
        )
        .expect("valid");
        let mut ev = Evaluator::from_scenario(&scene_s, START).expect("arm");
        let scene = scene_s.scene();
        let now = START + 100 * MS;
        let e = ev.evaluate(now, &scene);
        assert_eq!(e.flags & EVAL_ARM_KNOWN, 0, "no state yet");
        let mut js = JointState {
            header: Header::new(9, 1, now),
            joint_count: 6,
            ..JointState::default()
        };
        for i in 0..6 {
            js.position_rad[i] = scene_s.arm.initial_rad[i];
            js.position_min_rad[i] = -2.9;
            js.position_max_rad[i] = 2.9;
            js.velocity_max_rad_s[i] = 2.0;
        }
        ev.offer_state(now, &js).expect("valid state");
        let e = ev.evaluate(now, &scene);
        assert_ne!(e.flags & EVAL_ARM_KNOWN, 0);
        assert_ne!(e.flags & EVAL_CLEARANCE_VALID, 0);
        assert_eq!(e.joint_state_sequence, 1);
        assert!(wire_ok(&e));
        assert_eq!(ev.evaluate(now + MS, &scene), e, "same state, same result");
        assert_eq!(ev.summary().evaluations, 1);
        // Wrong joint count and a repeated sequence are refused.
        let mut bad = js;
        bad.joint_count = 5;
        assert!(ev.offer_state(now, &bad).is_err());
        assert!(ev.offer_state(now, &js).is_err());
        assert_eq!(ev.summary().refused, 2);
        // A state older than the maximum age is no longer evaluated.
        let e = ev.evaluate(now + 600 * MS, &scene);
        assert_eq!(e.flags & EVAL_ARM_KNOWN, 0);
    }
}
