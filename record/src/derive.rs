//! The derived channels a person wants to look at, computed from the latest messages:
//!
//! | topic | schema | what |
//! |---|---|---|
//! | [`SCENE_TOPIC`] | `foxglove.SceneUpdate` (protobuf) | the arm's links and joints, the obstacles and the object, in 3D at z = 0, metres, frame [`FRAME_ID`] |
//! | [`ERRORS_TOPIC`] | `pursuit.Errors` (JSON schema) | position and orientation error, clearance, phase, path: one flat object per observation, for Foxglove's Plot panel |
//!
//! Obstacles and the object are drawn from the ground truth when a simulated scene
//! publishes it, else from the observations (what a real camera reports). The arm
//! needs its link lengths, which no message carries: they come from the scenario.
//! Every message is validated before it is drawn; a refused one is not drawn (it is
//! still recorded raw).

use foxglove::messages::{
    ArrowPrimitive, Color, CylinderPrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3,
};
use pursuit_core::arm::ArmModel;
use pursuit_core::sim::clearance;
use pursuit_core::types::{Joints, Obstacle, Point, wrap_angle};
use pursuit_interface::daemon_to_client::Phase;
use pursuit_interface::scene_to_client::{
    EVAL_ARM_KNOWN, EVAL_CLEARANCE_VALID, EVAL_GRASPED, TRUE_OBSTACLE_VALID, TRUTH_OBJECT_PRESENT,
};
use pursuit_interface::{
    DaemonStatus, GroundTruth, JointState, Observation, ValidJointState, ValidObservation,
    ValidationParams,
};
use serde_json::{Value, json};

/// Topic of the 3D scene.
pub const SCENE_TOPIC: &str = "/scene";
/// Topic of the plot-friendly errors.
pub const ERRORS_TOPIC: &str = "/errors";
/// Frame every entity is drawn in: the arm's base, x and y as in the interface, z up.
pub const FRAME_ID: &str = "base";
/// Rate the scene is drawn at (recorded and served), Hz.
pub const SCENE_RATE_HZ: f64 = 50.0;
/// Schema name of [`ERRORS_TOPIC`].
pub const ERRORS_SCHEMA_NAME: &str = "pursuit.Errors";
/// Metres per millimetre (the interface is in mm, Foxglove's 3D panel in m).
const M_PER_MM: f64 = 1e-3;
/// Thickness of a drawn link, mm.
const LINK_MM: f64 = 8.0;
/// Height of a drawn obstacle disc, mm.
const DISC_MM: f64 = 4.0;

/// The JSON schema of [`ERRORS_TOPIC`]'s messages.
pub fn errors_schema() -> Value {
    let num = |d: &str| json!({"type": ["number", "null"], "description": d});
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": ERRORS_SCHEMA_NAME,
        "type": "object",
        "properties": {
            "stamp_ns": {"type": "integer", "description": "stamp of the observation or ground truth it was computed at, CLOCK_MONOTONIC ns"},
            "scene_time_s": num("time since the scenario started (ground truth only), s"),
            "position_error_mm": num("end-effector to object distance: true when the scene publishes ground truth, else from the observation, mm"),
            "orientation_error_rad": num("wrapped end-effector to object orientation error, rad"),
            "clearance_mm": num("smallest link-to-obstacle surface distance now, mm (< 0: overlap)"),
            "min_clearance_mm": num("smallest clearance so far (ground truth only), mm"),
            "observed_position_error_mm": num("position error from the observed object and the arm's forward kinematics, mm"),
            "observed_clearance_mm": num("clearance to the observed obstacles, mm"),
            "source": {"type": "string", "enum": ["ground_truth", "observation"]},
            "grasped": {"type": ["boolean", "null"]},
            "phase": {"type": ["integer", "null"], "description": "daemon phase: 0 waiting, 1 observing, 2 tracking, 3 grasped, 4 holding"},
            "phase_name": {"type": ["string", "null"]},
            "path": {"type": ["integer", "null"], "description": "chosen path C_k (0 none yet)"}
        },
        "required": ["stamp_ns", "source"]
    })
}

/// The latest valid messages, and what to draw from them.
#[derive(Debug, Clone)]
pub struct Derived {
    arm: ArmModel,
    params: ValidationParams,
    joints: Option<ValidJointState>,
    observation: Option<ValidObservation>,
    truth: Option<GroundTruth>,
    status: Option<DaemonStatus>,
    /// Joint states whose joint count differs from the arm model (not drawn).
    pub joint_count_mismatches: u64,
}

fn joints_of(s: &ValidJointState) -> Joints {
    let mut q = Joints::zeros();
    for i in 0..s.joint_count {
        q[i] = s.position_rad[i];
    }
    q
}

fn v3(x_mm: f64, y_mm: f64, z_mm: f64) -> Vector3 {
    Vector3 {
        x: x_mm * M_PER_MM,
        y: y_mm * M_PER_MM,
        z: z_mm * M_PER_MM,
    }
}

fn pose(x_mm: f64, y_mm: f64, yaw_rad: f64) -> Pose {
    let h = yaw_rad / 2.0;
    Pose {
        position: Some(v3(x_mm, y_mm, 0.0)),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: h.sin(),
            w: h.cos(),
        }),
    }
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

fn entity(id: &str, stamp: Timestamp) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp),
        frame_id: FRAME_ID.to_owned(),
        id: id.to_owned(),
        ..Default::default()
    }
}

/// `CLOCK_MONOTONIC` ns as a Foxglove time stamp.
pub fn timestamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

impl Derived {
    /// Nothing seen yet; `arm` gives the link lengths to draw with.
    pub fn new(arm: ArmModel) -> Self {
        Self {
            arm,
            params: ValidationParams::default(),
            joints: None,
            observation: None,
            truth: None,
            status: None,
            joint_count_mismatches: 0,
        }
    }

    /// Takes a joint state received at `now_ns`, if valid.
    pub fn offer_joint_state(&mut self, now_ns: u64, m: &JointState) {
        if let Ok(v) = m.validate(now_ns, &self.params, None) {
            if v.joint_count == self.arm.joints() {
                self.joints = Some(v);
            } else {
                self.joint_count_mismatches += 1;
            }
        }
    }

    /// Takes an observation, if valid; returns the errors object computed at it.
    pub fn offer_observation(&mut self, now_ns: u64, m: &Observation) -> Option<Value> {
        let v = m.validate(now_ns, &self.params).ok()?;
        self.observation = Some(v);
        // With ground truth, the errors follow it instead (same rate).
        self.truth.is_none().then(|| self.errors(m.header.stamp_ns))
    }

    /// Takes a ground truth, if valid; returns the errors object computed at it.
    pub fn offer_ground_truth(&mut self, now_ns: u64, m: &GroundTruth) -> Option<Value> {
        m.validate(now_ns, &self.params).ok()?;
        self.truth = Some(*m);
        Some(self.errors(m.header.stamp_ns))
    }

    /// Takes a daemon status, if valid.
    pub fn offer_status(&mut self, now_ns: u64, m: &DaemonStatus) {
        if m.validate(now_ns, &self.params).is_ok() {
            self.status = Some(*m);
        }
    }

    fn observed_obstacles(&self) -> Vec<Obstacle> {
        self.observation.as_ref().map_or_else(Vec::new, |o| {
            o.obstacles[..o.obstacle_count]
                .iter()
                .map(|b| Obstacle::still(Point::new(b.x_mm, b.y_mm), b.radius_mm))
                .collect()
        })
    }

    /// The errors object at `stamp_ns` (see [`errors_schema`]).
    pub fn errors(&self, stamp_ns: u64) -> Value {
        let frames = self.joints.as_ref().map(|j| self.arm.frames(&joints_of(j)));
        let observed = self.observed_obstacles();
        let observed_clearance = frames
            .as_ref()
            .filter(|_| !observed.is_empty())
            .map(|f| clearance(f, &observed));
        let object = self.observation.as_ref().and_then(|o| o.object_pose);
        let (observed_position, observed_orientation) = match (&frames, object) {
            (Some(f), Some(p)) => {
                let e = f.pose();
                (
                    Some(((e.x - p[0]).powi(2) + (e.y - p[1]).powi(2)).sqrt()),
                    Some(wrap_angle(e.z - p[2]).abs()),
                )
            }
            _ => (None, None),
        };
        let mut v = json!({
            "stamp_ns": stamp_ns,
            "observed_position_error_mm": observed_position,
            "observed_clearance_mm": observed_clearance,
            "phase": self.status.map(|s| s.phase),
            "phase_name": self.status.and_then(|s| Phase::from_u32(s.phase)).map(|p| p.name()),
            "path": self.status.map(|s| s.path),
        });
        match &self.truth {
            Some(t) => {
                let e = &t.evaluation;
                let arm = e.flags & EVAL_ARM_KNOWN != 0;
                let clear = e.flags & EVAL_CLEARANCE_VALID != 0;
                let start = (e.scenario_start_ns != 0).then_some(e.scenario_start_ns);
                v["source"] = json!("ground_truth");
                v["scene_time_s"] = json!(start.map(|s| stamp_ns.saturating_sub(s) as f64 / 1e9));
                v["position_error_mm"] = json!(arm.then_some(e.ee_position_error_mm));
                v["orientation_error_rad"] = json!(arm.then_some(e.ee_orientation_error_rad));
                v["clearance_mm"] = json!(clear.then_some(e.clearance_mm));
                v["min_clearance_mm"] = json!(clear.then_some(e.min_clearance_mm));
                v["grasped"] = json!(e.flags & EVAL_GRASPED != 0);
            }
            None => {
                v["source"] = json!("observation");
                v["scene_time_s"] = Value::Null;
                v["position_error_mm"] = json!(observed_position);
                v["orientation_error_rad"] = json!(observed_orientation);
                v["clearance_mm"] = json!(observed_clearance);
                v["min_clearance_mm"] = Value::Null;
                v["grasped"] = json!(self.status.map(|s| s.phase == Phase::Grasped as u32));
            }
        }
        v
    }

    /// The scene at `stamp_ns`; `None` until there is anything to draw.
    pub fn scene(&self, stamp_ns: u64) -> Option<SceneUpdate> {
        let stamp = timestamp(stamp_ns);
        let mut entities = Vec::new();
        if let Some(j) = &self.joints {
            entities.push(self.arm_entity(j, stamp));
        }
        if let Some(e) = self.bodies_entity(stamp) {
            entities.push(e);
        }
        if let Some(e) = self.object_entity(stamp) {
            entities.push(e);
        }
        (!entities.is_empty()).then_some(SceneUpdate {
            deletions: Vec::new(),
            entities,
        })
    }

    fn arm_entity(&self, j: &ValidJointState, stamp: Timestamp) -> SceneEntity {
        let frames = self.arm.frames(&joints_of(j));
        let points: Vec<Point3> = frames
            .points()
            .iter()
            .map(|p| Point3 {
                x: p.x * M_PER_MM,
                y: p.y * M_PER_MM,
                z: 0.0,
            })
            .collect();
        let joint_colour = rgba(0.9, 0.9, 0.95, 1.0);
        let spheres = frames
            .points()
            .iter()
            .map(|p| SpherePrimitive {
                pose: Some(pose(p.x, p.y, 0.0)),
                size: Some(v3(1.8 * LINK_MM, 1.8 * LINK_MM, 1.8 * LINK_MM)),
                color: Some(joint_colour),
            })
            .collect();
        SceneEntity {
            lines: vec![LinePrimitive {
                r#type: foxglove::messages::line_primitive::Type::LineStrip as i32,
                pose: Some(pose(0.0, 0.0, 0.0)),
                thickness: LINK_MM * M_PER_MM,
                scale_invariant: false,
                points,
                color: Some(rgba(0.2, 0.55, 1.0, 1.0)),
                colors: Vec::new(),
                indices: Vec::new(),
            }],
            spheres,
            ..entity("arm", stamp)
        }
    }

    /// Obstacles: the truth when there is one (red), else the observation (orange).
    fn bodies_entity(&self, stamp: Timestamp) -> Option<SceneEntity> {
        let disc = |x: f64, y: f64, r: f64, color: Color| CylinderPrimitive {
            pose: Some(pose(x, y, 0.0)),
            size: Some(v3(2.0 * r, 2.0 * r, DISC_MM)),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(color),
        };
        let label = |x: f64, y: f64, id: u32| TextPrimitive {
            pose: Some(pose(x, y, 0.0)),
            billboard: true,
            font_size: 12.0,
            scale_invariant: true,
            color: Some(rgba(1.0, 1.0, 1.0, 1.0)),
            text: format!("{id}"),
        };
        let mut e = entity("obstacles", stamp);
        if let Some(t) = &self.truth {
            for o in t.obstacles.iter().take(t.obstacle_count as usize) {
                if o.flags & TRUE_OBSTACLE_VALID != 0 {
                    e.cylinders
                        .push(disc(o.x_mm, o.y_mm, o.radius_mm, rgba(0.9, 0.2, 0.2, 0.85)));
                    e.texts.push(label(o.x_mm, o.y_mm, o.id));
                }
            }
        } else if let Some(o) = &self.observation {
            for b in &o.obstacles[..o.obstacle_count] {
                e.cylinders.push(disc(
                    b.x_mm,
                    b.y_mm,
                    b.radius_mm,
                    rgba(1.0, 0.55, 0.1, 0.85),
                ));
                e.texts.push(label(b.x_mm, b.y_mm, b.id));
            }
        } else {
            return None;
        }
        Some(e)
    }

    /// The object: an arrow along its orientation (green; yellow once grasped).
    fn object_entity(&self, stamp: Timestamp) -> Option<SceneEntity> {
        let (pose3, grasped) = match &self.truth {
            Some(t) if t.flags & TRUTH_OBJECT_PRESENT != 0 => {
                (t.object_pose, t.evaluation.flags & EVAL_GRASPED != 0)
            }
            Some(_) => return None,
            None => (
                self.observation.as_ref()?.object_pose?,
                self.status
                    .is_some_and(|s| s.phase == Phase::Grasped as u32),
            ),
        };
        let color = if grasped {
            rgba(1.0, 0.85, 0.1, 1.0)
        } else {
            rgba(0.2, 0.85, 0.3, 1.0)
        };
        Some(SceneEntity {
            arrows: vec![ArrowPrimitive {
                pose: Some(pose(pose3[0], pose3[1], pose3[2])),
                shaft_length: 30.0 * M_PER_MM,
                shaft_diameter: 6.0 * M_PER_MM,
                head_length: 12.0 * M_PER_MM,
                head_diameter: 14.0 * M_PER_MM,
                color: Some(color),
            }],
            spheres: vec![SpherePrimitive {
                pose: Some(pose(pose3[0], pose3[1], 0.0)),
                size: Some(v3(10.0, 10.0, 10.0)),
                color: Some(color),
            }],
            ..entity("object", stamp)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::PROTOCOL_VERSION;

    const NOW: u64 = 10_000_000_000;

    fn arm() -> ArmModel {
        ArmModel::new(&[150.0; 6]).expect("arm")
    }

    fn state(q0: f64) -> JointState {
        let mut m = JointState::default();
        m.header.protocol_version = PROTOCOL_VERSION;
        m.header.source_id = 1;
        m.header.sequence = 1;
        m.header.stamp_ns = NOW;
        m.joint_count = 6;
        m.position_rad[0] = q0;
        for i in 0..12 {
            m.position_min_rad[i] = -3.0;
            m.position_max_rad[i] = 3.0;
            m.velocity_max_rad_s[i] = 1.0;
        }
        m
    }

    fn observation() -> Observation {
        let mut o = Observation::default();
        o.header.protocol_version = PROTOCOL_VERSION;
        o.header.stamp_ns = NOW;
        o.flags = pursuit_interface::scene_to_daemon::OBSERVATION_OBJECT_VALID;
        o.object_pose = [900.0, 0.0, 0.0];
        o.obstacle_count = 1;
        o.obstacles[0].x_mm = 300.0;
        o.obstacles[0].y_mm = 100.0;
        o.obstacles[0].radius_mm = 50.0;
        o.obstacles[0].id = 4;
        o.obstacles[0].flags = pursuit_interface::scene_to_daemon::OBSTACLE_VALID;
        o
    }

    #[test]
    fn the_scene_draws_arm_obstacles_and_object_in_metres() {
        let mut d = Derived::new(arm());
        assert!(d.scene(NOW).is_none(), "nothing to draw yet");
        d.offer_joint_state(NOW, &state(0.0));
        let errors = d.offer_observation(NOW, &observation()).expect("errors");
        let s = d.scene(NOW).expect("scene");
        let ids: Vec<&str> = s.entities.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids, ["arm", "obstacles", "object"]);
        let arm = &s.entities[0];
        // Straight along x: base + 6 joints, the end effector at 0.9 m.
        assert_eq!(arm.lines[0].points.len(), 7);
        assert!((arm.lines[0].points[6].x - 0.9).abs() < 1e-12);
        assert!(arm.lines[0].points.iter().all(|p| p.z == 0.0));
        let disc = &s.entities[1].cylinders[0];
        assert_eq!(disc.size.map(|v| v.x), Some(0.1));
        assert_eq!(s.entities[1].texts[0].text, "4");
        // Errors from the observation: the end effector sits on the object; the
        // straight arm passes 100 mm from the obstacle's centre: 50 mm clearance.
        assert_eq!(errors["source"], "observation");
        assert!(errors["position_error_mm"].as_f64().expect("number") < 1e-9);
        assert!((errors["clearance_mm"].as_f64().expect("number") - 50.0).abs() < 1e-9);
        assert_eq!(errors["min_clearance_mm"], Value::Null);
    }

    #[test]
    fn invalid_or_foreign_messages_are_not_drawn() {
        let mut d = Derived::new(arm());
        let mut bad = state(f64::NAN);
        bad.header.sequence = 2;
        d.offer_joint_state(NOW, &bad);
        let mut eight = state(0.0);
        eight.joint_count = 8;
        d.offer_joint_state(NOW, &eight);
        assert_eq!(d.joint_count_mismatches, 1);
        assert!(d.scene(NOW).is_none());
        let mut old = observation();
        old.header.stamp_ns = NOW - 2_000_000_000;
        assert!(d.offer_observation(NOW, &old).is_none());
    }

    #[test]
    fn the_errors_schema_names_every_field_the_object_has() {
        let mut d = Derived::new(arm());
        d.offer_joint_state(NOW, &state(0.0));
        let e = d.offer_observation(NOW, &observation()).expect("errors");
        let schema = errors_schema();
        let props = schema["properties"].as_object().expect("properties");
        for k in e.as_object().expect("object").keys() {
            assert!(props.contains_key(k), "{k} not in the schema");
        }
        assert_eq!(props.len(), e.as_object().map(|o| o.len()).unwrap_or(0));
    }
}
