//! Scenario files (TOML): the arm, the scene, the sensor and the algorithm's
//! parameters of one run. Every key is documented in `config/scenarios/README.md`
//! and in the files themselves. Unknown keys and out-of-range values are refused
//! with the key and the reason.

use crate::arm::{ArmModel, JointLimits, joints_from};
use crate::avoid::{ConstrainedParams, EeAvoidance, Method, PaperParams};
use crate::control::{CommonParams, ControlLaw, VirtualParams};
use crate::geometry::segment_point_distance;
use crate::pipeline::PipelineParams;
use crate::predict::PredictMode;
use crate::scene::{ObjectModel, ObstacleModel, Scene};
use crate::sim::SimConfig;
use crate::types::MAX_OBSTACLES;
use serde::{Deserialize, Serialize};

pub mod builtin;
pub mod overrides;

pub use overrides::{Override, OverrideError};

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// Not valid TOML, a wrong type, or an unknown key (the message names it and the line).
    #[error("{0}")]
    Parse(String),
    /// A value out of range.
    #[error("key `{key}`: {reason}")]
    Invalid {
        /// Dotted key path, e.g. `arm.lengths_mm`.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// A `--set` override could not be applied to the file.
    #[error("{0}")]
    Override(#[from] OverrideError),
    /// A `--set` override gave a value of the wrong type, or an unknown key.
    #[error("--set {key}: {reason}")]
    OverrideRefused {
        /// The override's dotted key.
        key: String,
        /// What the file's rules say about it.
        reason: String,
    },
    /// An obstacle overlaps a link of the arm at t = 0: no controller can start there.
    #[error(
        "obstacle {index} ({name:?}) overlaps link {link} of the arm by {overlap_mm:.1} mm at t = 0"
    )]
    ObstacleOverlapsArm {
        /// Index in `[[obstacles]]`.
        index: usize,
        /// Its name.
        name: String,
        /// The link, 1-based.
        link: usize,
        /// How far the link is inside it, mm.
        overlap_mm: f64,
    },
    /// The object starts inside an obstacle.
    #[error("the object starts inside obstacle {index} ({name:?}), {depth_mm:.1} mm deep")]
    ObjectInsideObstacle {
        /// Index in `[[obstacles]]`.
        index: usize,
        /// Its name.
        name: String,
        /// How far inside the obstacle's surface the object is, mm.
        depth_mm: f64,
    },
}

/// Something worth saying about a scenario that is still run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioWarning {
    /// The object never comes within the arm's reach during the scene.
    #[error(
        "the object never comes within the arm's reach ({reach_mm:.1} mm) during the scene: \
         it is {closest_mm:.1} mm from the base at its closest (t = {at_s:.2} s)"
    )]
    ObjectOutOfReach {
        /// Sum of the link lengths, mm.
        reach_mm: f64,
        /// The object's smallest distance from the base, mm.
        closest_mm: f64,
        /// When, s.
        at_s: f64,
    },
}

/// Time step of the reach check of [`Scenario::warnings`], s.
const REACH_CHECK_STEP_S: f64 = 0.01;

fn invalid(key: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        key: key.into(),
        reason: reason.into(),
    }
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (`fig12`).
    pub name: String,
    /// One line on what it shows.
    #[serde(default)]
    pub description: String,
    /// Run length, s.
    pub duration_s: f64,
    /// The arm.
    pub arm: ArmSection,
    /// The object.
    pub object: ObjectModel,
    /// The obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleModel>,
    /// The sensor.
    #[serde(default)]
    pub sensor: SensorSection,
    /// The controller.
    #[serde(default)]
    pub controller: ControllerSection,
    /// Prediction and path choice.
    #[serde(default)]
    pub planner: PlannerSection,
    /// Grasp tolerances.
    #[serde(default)]
    pub grasp: GraspSection,
}

/// `[arm]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSection {
    /// True link lengths, mm (3 to 12 links).
    pub lengths_mm: Vec<f64>,
    /// Link lengths the controller's Jacobian is built from, mm (default: the true
    /// ones; Simulation 2 uses Table 2's wrong `l^`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_lengths_mm: Option<Vec<f64>>,
    /// Initial joint angles, rad.
    pub initial_rad: Vec<f64>,
    /// Lower joint limit, rad.
    #[serde(default = "default_jmin")]
    pub joint_min_rad: f64,
    /// Upper joint limit, rad.
    #[serde(default = "default_jmax")]
    pub joint_max_rad: f64,
    /// Joint speed limit, rad/s.
    #[serde(default = "default_vmax")]
    pub max_velocity_rad_s: f64,
}

fn default_jmin() -> f64 {
    -2.9
}
fn default_jmax() -> f64 {
    2.9
}
fn default_vmax() -> f64 {
    2.0
}

/// `[sensor]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// Observation rate, Hz.
    pub rate_hz: f64,
    /// Position noise per axis (1 sigma), mm.
    pub noise_mm: f64,
    /// Attitude noise (1 sigma), rad.
    pub noise_rad: f64,
    /// Noise seed.
    pub seed: u64,
}

impl Default for SensorSection {
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            noise_mm: 0.5,
            noise_rad: 0.002,
            seed: 1,
        }
    }
}

/// `controller.law`: which task-space law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// The virtual controller (eqs. 7-10).
    #[default]
    Virtual,
    /// The common method (eq. 5).
    Common,
}

/// `controller.table`: the virtual controller's parameter set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamTable {
    /// Table 1 (Simulation 1).
    Table1,
    /// Table 5 (Simulations 3, 4).
    #[default]
    Table5,
}

/// `controller.avoidance`: which avoidance method (see [`crate::avoid::Method`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AvoidanceKind {
    /// The paper's: LRCM / potential field, null space, contact guard.
    Paper,
    /// Ours: the link-obstacle pairs and joint limits as constraints of a QP.
    #[default]
    Constrained,
}

/// The common method's gain when the file gives no `mu`: the paper's rule
/// `k_p eta_0 mu_virtual = mu_common` with Table 1 (README, "Controller").
pub const COMMON_MU: f64 = 0.048;

/// `[controller]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSection {
    /// `"virtual"` (eqs. 7-10) or `"common"` (eq. 5).
    pub law: LawKind,
    /// Parameter set of the virtual controller: `"table1"` or `"table5"`.
    pub table: ParamTable,
    /// `mu` per iteration: the common method's gain, or the virtual controller's inner gain.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// The paper's iteration period, s.
    pub iteration_period_s: f64,
    /// End-effector shaping of the task step: `"lrcm"`, `"apf"` or `"off"`.
    pub ee_avoidance: EeAvoidance,
    /// Null-space avoidance for the arms (the paper's method only).
    pub null_space: bool,
    /// `"constrained"` (ours) or `"paper"`.
    pub avoidance: AvoidanceKind,
    /// Parameters of the constrained method.
    pub constrained: ConstrainedParams,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            law: LawKind::Virtual,
            table: ParamTable::Table5,
            mu: None,
            iteration_period_s: 0.01,
            ee_avoidance: EeAvoidance::Lrcm,
            null_space: true,
            avoidance: AvoidanceKind::Constrained,
            constrained: ConstrainedParams::default(),
        }
    }
}

/// `[planner]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerSection {
    /// Observe, predict and plan before tracking.
    pub prediction: bool,
    /// Observation phase, s.
    pub observe_s: f64,
    /// History points given to the predictor.
    pub history_points: usize,
    /// Points predicted (the last is the grasp point).
    pub predicted_points: usize,
    /// Predictor, by name: `"multi"` (default), `"poly"` (formerly `"best"`, still
    /// accepted), `"paper"` or `"signed"`. An unknown name is refused when parsing.
    pub mode: PredictMode,
    /// Eq. 22's safety distance delta, mm.
    pub delta_mm: f64,
    /// Leave the via point for the object at this distance from it, mm.
    pub via_release_mm: f64,
    /// With the constrained method, the via point is this far outside the via
    /// obstacle's surface, mm.
    pub via_offset_mm: f64,
    /// Keep planning while tracking and change paths when the one in force turns
    /// infeasible or the arm is blocked on it.
    pub replan: bool,
    /// Swing round the base towards a goal at another bearing, instead of straight
    /// at it.
    pub arc_approach: bool,
    /// Plan the way to the grasp point in joint space, round the obstacles' swept
    /// paths (the constrained method only).
    pub motion: bool,
}

impl Default for PlannerSection {
    fn default() -> Self {
        let p = PipelineParams::default();
        Self {
            prediction: p.prediction,
            observe_s: p.observe_s,
            history_points: p.history_points,
            predicted_points: p.predicted_points,
            mode: PredictMode::default(),
            delta_mm: 220.0,
            via_release_mm: p.via_release_mm,
            via_offset_mm: p.via_offset_mm,
            replan: true,
            arc_approach: true,
            motion: true,
        }
    }
}

/// `[grasp]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GraspSection {
    /// Position tolerance, mm.
    pub position_mm: f64,
    /// Attitude tolerance, rad.
    pub attitude_rad: f64,
}

impl Default for GraspSection {
    fn default() -> Self {
        Self {
            position_mm: 2.0,
            attitude_rad: 0.02,
        }
    }
}

fn check(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(invalid(key, format!("{v} is outside [{lo}, {hi}]")))
    }
}

impl Scenario {
    /// Parses and validates a scenario from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let s: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Parses `text`, applies `overrides` in order (see [`overrides`]), then
    /// deserialises and validates the result like a file. A type error or an
    /// unknown key that an override brought in is reported with the override's key.
    pub fn from_toml_with(text: &str, overrides: &[Override]) -> Result<Self, ScenarioError> {
        if overrides.is_empty() {
            return Self::from_toml(text);
        }
        let parse = |e: toml::de::Error| ScenarioError::Parse(e.to_string());
        let mut doc: toml::Table = text.parse().map_err(parse)?;
        // The file's own errors first, with their line numbers.
        toml::from_str::<Scenario>(text).map_err(parse)?;
        for o in overrides {
            overrides::apply_all(&mut doc, std::slice::from_ref(o))?;
            if let Err(e) = toml::Value::Table(doc.clone()).try_into::<Scenario>() {
                return Err(ScenarioError::OverrideRefused {
                    key: o.key.clone(),
                    reason: e.message().trim().to_owned(),
                });
            }
        }
        let s: Scenario = toml::Value::Table(doc).try_into().map_err(parse)?;
        s.validate()?;
        Ok(s)
    }

    /// The scenario as a TOML file that [`Scenario::from_toml`] reads back equal.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }

    /// What is worth a warning but does not stop the run.
    pub fn warnings(&self) -> Vec<ScenarioWarning> {
        let mut out = Vec::new();
        let reach: f64 = self.arm.lengths_mm.iter().sum();
        let steps = (self.duration_s / REACH_CHECK_STEP_S).ceil().max(1.0) as usize;
        let (mut closest, mut at) = (f64::INFINITY, 0.0);
        for k in 0..=steps {
            let t = (k as f64 * REACH_CHECK_STEP_S).min(self.duration_s);
            let d = self.object.motion.position(t).norm();
            if d < closest {
                (closest, at) = (d, t);
            }
        }
        if closest > reach {
            out.push(ScenarioWarning::ObjectOutOfReach {
                reach_mm: reach,
                closest_mm: closest,
                at_s: at,
            });
        }
        out
    }

    /// Refuses a start no controller could begin from: an obstacle overlapping a
    /// link, or the object inside an obstacle, at t = 0.
    fn validate_start(&self) -> Result<(), ScenarioError> {
        let arm = ArmModel::new(&self.arm.lengths_mm)
            .map_err(|e| invalid("arm.lengths_mm", e.to_string()))?;
        let q = joints_from(&self.arm.initial_rad)
            .map_err(|e| invalid("arm.initial_rad", e.to_string()))?;
        let frames = arm.frames(&q);
        let object = self.object.motion.position(0.0);
        for (index, o) in self.obstacles.iter().enumerate() {
            let c = o.motion.position(0.0);
            for link in 1..=frames.links() {
                let (a, b) = frames.link(link);
                let clearance = segment_point_distance(a, b, c) - o.radius_mm;
                if clearance <= 0.0 {
                    return Err(ScenarioError::ObstacleOverlapsArm {
                        index,
                        name: o.name.clone(),
                        link,
                        overlap_mm: -clearance,
                    });
                }
            }
            let depth = o.radius_mm - (object - c).norm();
            if depth > 0.0 {
                return Err(ScenarioError::ObjectInsideObstacle {
                    index,
                    name: o.name.clone(),
                    depth_mm: depth,
                });
            }
        }
        Ok(())
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check("duration_s", self.duration_s, 0.01, 3600.0)?;
        let a = &self.arm;
        ArmModel::new(&a.lengths_mm).map_err(|e| invalid("arm.lengths_mm", e.to_string()))?;
        if let Some(m) = &a.model_lengths_mm {
            ArmModel::new(m).map_err(|e| invalid("arm.model_lengths_mm", e.to_string()))?;
            if m.len() != a.lengths_mm.len() {
                return Err(invalid(
                    "arm.model_lengths_mm",
                    format!(
                        "has {} links, arm.lengths_mm has {}",
                        m.len(),
                        a.lengths_mm.len()
                    ),
                ));
            }
        }
        if a.initial_rad.len() != a.lengths_mm.len() {
            return Err(invalid(
                "arm.initial_rad",
                format!(
                    "has {} angles for {} links",
                    a.initial_rad.len(),
                    a.lengths_mm.len()
                ),
            ));
        }
        for (i, q) in a.initial_rad.iter().enumerate() {
            if !(q.is_finite() && *q >= a.joint_min_rad && *q <= a.joint_max_rad) {
                return Err(invalid(
                    "arm.initial_rad",
                    format!(
                        "joint {i} is {q}, outside [{}, {}]",
                        a.joint_min_rad, a.joint_max_rad
                    ),
                ));
            }
        }
        check(
            "arm.joint_min_rad",
            a.joint_min_rad,
            -std::f64::consts::PI,
            0.0,
        )?;
        check(
            "arm.joint_max_rad",
            a.joint_max_rad,
            0.0,
            std::f64::consts::PI,
        )?;
        check("arm.max_velocity_rad_s", a.max_velocity_rad_s, 1e-3, 100.0)?;
        self.object
            .motion
            .validate()
            .map_err(|e| invalid(format!("object.motion.{}", e.what), e.reason))?;
        self.object
            .attitude
            .validate()
            .map_err(|e| invalid(format!("object.attitude.{}", e.what), e.reason))?;
        if self.obstacles.len() > MAX_OBSTACLES {
            return Err(invalid(
                "obstacles",
                format!(
                    "{} obstacles, at most {MAX_OBSTACLES}",
                    self.obstacles.len()
                ),
            ));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            check(
                &format!("obstacles[{i}].radius_mm"),
                o.radius_mm,
                0.1,
                1000.0,
            )?;
            o.motion
                .validate()
                .map_err(|e| invalid(format!("obstacles[{i}].motion.{}", e.what), e.reason))?;
        }
        let s = &self.sensor;
        check("sensor.rate_hz", s.rate_hz, 1.0, 1000.0)?;
        check("sensor.noise_mm", s.noise_mm, 0.0, 100.0)?;
        check("sensor.noise_rad", s.noise_rad, 0.0, 1.0)?;
        let c = &self.controller;
        if let Some(mu) = c.mu {
            check("controller.mu", mu, 1e-6, 1.0)?;
        }
        check(
            "controller.iteration_period_s",
            c.iteration_period_s,
            1e-4,
            1.0,
        )?;
        c.constrained
            .validate()
            .map_err(|e| invalid(format!("controller.constrained.{}", e.what), e.to_string()))?;
        let p = &self.planner;
        check("planner.observe_s", p.observe_s, 0.1, 60.0)?;
        if !(5..=512).contains(&p.history_points) {
            return Err(invalid(
                "planner.history_points",
                format!("{} is outside [5, 512]", p.history_points),
            ));
        }
        if !(1..=512).contains(&p.predicted_points) {
            return Err(invalid(
                "planner.predicted_points",
                format!("{} is outside [1, 512]", p.predicted_points),
            ));
        }
        check("planner.delta_mm", p.delta_mm, 0.0, 10_000.0)?;
        check("planner.via_release_mm", p.via_release_mm, 0.0, 10_000.0)?;
        check("planner.via_offset_mm", p.via_offset_mm, 0.0, 1_000.0)?;
        check("grasp.position_mm", self.grasp.position_mm, 1e-3, 100.0)?;
        check("grasp.attitude_rad", self.grasp.attitude_rad, 1e-5, 1.0)?;
        self.validate_start()
    }

    /// The scene.
    pub fn scene(&self) -> Scene {
        Scene {
            object: self.object.clone(),
            obstacles: self.obstacles.clone(),
        }
    }

    /// The control law.
    pub fn law(&self) -> ControlLaw {
        let c = &self.controller;
        match c.law {
            LawKind::Common => ControlLaw::Common(CommonParams {
                mu: c.mu.unwrap_or(COMMON_MU),
                iteration_period_s: c.iteration_period_s,
            }),
            LawKind::Virtual => {
                let base = match c.table {
                    ParamTable::Table1 => VirtualParams::table1(),
                    ParamTable::Table5 => VirtualParams::table5(),
                };
                ControlLaw::Virtual(VirtualParams {
                    mu: c.mu.unwrap_or(base.mu),
                    iteration_period_s: c.iteration_period_s,
                    ..base
                })
            }
        }
    }

    /// The avoidance method.
    pub fn method(&self) -> Method {
        let c = &self.controller;
        match c.avoidance {
            AvoidanceKind::Paper => Method::Paper(PaperParams {
                null_space: c.null_space,
                ..PaperParams::default()
            }),
            AvoidanceKind::Constrained => Method::Constrained(c.constrained),
        }
    }

    /// The algorithm's parameters.
    pub fn pipeline(&self) -> Result<PipelineParams, ScenarioError> {
        let mut p = PipelineParams::default();
        p.tracker.law = self.law();
        p.tracker.ee_avoidance = self.controller.ee_avoidance;
        p.tracker.method = self.method();
        p.prediction = self.planner.prediction;
        p.observe_s = self.planner.observe_s;
        p.history_points = self.planner.history_points;
        p.predicted_points = self.planner.predicted_points;
        p.predict.mode = self.planner.mode;
        p.planner.delta_mm = self.planner.delta_mm;
        p.via_release_mm = self.planner.via_release_mm;
        p.via_offset_mm = self.planner.via_offset_mm;
        p.replan.enabled = self.planner.replan;
        p.approach.enabled = self.planner.arc_approach;
        p.motion.enabled = self.planner.motion;
        p.grasp.position_mm = self.grasp.position_mm;
        p.grasp.attitude_rad = self.grasp.attitude_rad;
        Ok(p)
    }

    /// A closed-loop simulation of this scenario at step `dt` s.
    pub fn sim_config(&self, dt: f64) -> Result<SimConfig, ScenarioError> {
        let a = &self.arm;
        let true_arm =
            ArmModel::new(&a.lengths_mm).map_err(|e| invalid("arm.lengths_mm", e.to_string()))?;
        let model_arm = match &a.model_lengths_mm {
            Some(m) => {
                ArmModel::new(m).map_err(|e| invalid("arm.model_lengths_mm", e.to_string()))?
            }
            None => true_arm,
        };
        let limits = JointLimits::uniform(
            true_arm.joints(),
            a.joint_min_rad,
            a.joint_max_rad,
            a.max_velocity_rad_s,
        )
        .map_err(|e| invalid("arm.joint_min_rad", e.to_string()))?;
        Ok(SimConfig {
            scene: self.scene(),
            true_arm,
            model_arm,
            limits,
            initial: joints_from(&a.initial_rad)
                .map_err(|e| invalid("arm.initial_rad", e.to_string()))?,
            pipeline: self.pipeline()?,
            dt,
            duration_s: self.duration_s,
            observation_rate_hz: self.sensor.rate_hz,
            noise_mm: self.sensor.noise_mm,
            noise_rad: self.sensor.noise_rad,
            seed: self.sensor.seed,
            stop_at_grasp: false,
            record_every: 10,
        })
    }
}

#[cfg(test)]
mod tests;
