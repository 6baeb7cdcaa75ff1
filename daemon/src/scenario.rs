//! The algorithm's parameters from a scenario (`--scenario NAME|FILE`): arm lengths
//! and the controller's model of them, joint limits, controller, planner, grasp.
//! The daemon ignores the scene part (object, obstacles, sensor): it gets those
//! from observations, except for one check: [`Algorithm::fit`] refuses a plant whose
//! arm cannot reach the scenario's object.
//!
//! The arm comes from the plant: [`Algorithm::fit`] replaces the scenario's link
//! lengths and joint limits by the ones the plant describes (`docs/interface.md`
//! 3.7), within the scenario's own joint limits.

use pursuit_core::arm::{ArmError, ArmModel, JointLimits};
use pursuit_core::pipeline::{
    Guidance, Observation as CoreObservation, PipelineParams, ScenePlanner,
};
use pursuit_core::predict::PredictError;
use pursuit_core::scenario::{Override, Scenario, ScenarioError, builtin};
use pursuit_core::{MAX_OBSTACLES, Obstacle, Point, Pose};
use pursuit_rt::source::{SourceError, load_named};

/// Why a scenario could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioLoadError {
    /// Not found, unreadable, or refused by the parser (the loader every process
    /// shares, [`pursuit_rt::source::load_named`]).
    #[error(transparent)]
    Load(#[from] SourceError<ScenarioError>),
    /// The scenario was refused (parse error, unknown key, value out of range).
    #[error("scenario {origin}: {source}")]
    Invalid {
        /// The scenario's name.
        origin: String,
        /// The scenario's error.
        source: ScenarioError,
    },
    /// The prediction parameters were refused.
    #[error("scenario {name}: prediction parameters refused: {source}")]
    Predict {
        /// The scenario's name.
        name: String,
        /// The predictor's error.
        source: PredictError,
    },
}

/// Why a plant's arm cannot do a scenario's task. Each names the plant and what does
/// not fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantMismatch {
    /// The controller cannot model the plant's arm (joint count, link length).
    #[error("plant {plant:?}: the controller cannot model its arm: {source}")]
    Arm {
        /// The plant's name.
        plant: String,
        /// Why.
        source: ArmError,
    },
    /// The plant's arm is too short for the scenario's object.
    #[error(
        "plant {plant:?} cannot do scenario {scenario}: its arm reaches {reach_mm:.1} mm ({joints} links), but the scenario's object comes no closer than {closest_mm:.1} mm to the base (at t = {at_s:.1} s of {duration_s:.1} s); use a longer arm or a scenario within reach"
    )]
    Reach {
        /// The plant's name.
        plant: String,
        /// The scenario's name.
        scenario: String,
        /// Joints of the plant.
        joints: usize,
        /// Sum of the plant's link lengths, mm.
        reach_mm: f64,
        /// Closest approach of the object to the base over the scenario, mm.
        closest_mm: f64,
        /// When it comes closest, s of scene time.
        at_s: f64,
        /// The scenario's duration, s.
        duration_s: f64,
    },
    /// A joint's limits and the scenario's leave no room to move.
    #[error(
        "plant {plant:?}: joint {index} limits [{plant_min}, {plant_max}] rad do not overlap scenario {scenario}'s [{scenario_min}, {scenario_max}] rad"
    )]
    Limits {
        /// The plant's name.
        plant: String,
        /// The scenario's name.
        scenario: String,
        /// Joint index.
        index: usize,
        /// The plant's lower limit, rad.
        plant_min: f64,
        /// The plant's upper limit, rad.
        plant_max: f64,
        /// The scenario's lower limit, rad.
        scenario_min: f64,
        /// The scenario's upper limit, rad.
        scenario_max: f64,
    },
    /// A plant published joint states but no description, and its joint count is not
    /// the scenario's (so the daemon cannot know its link lengths).
    #[error(
        "a plant (source {source_id}) publishes {joints}-joint states but no description on {{prefix}}/plant_description within {waited_ms} ms; scenario {scenario}'s arm has {scenario_joints} joints, so its link lengths are unknown (a plant of protocol version 2 publishes its description: docs/interface.md 3.7)"
    )]
    NoDescription {
        /// The plant's `source_id`.
        source_id: u32,
        /// Joints in its states.
        joints: usize,
        /// Joints of the scenario's arm.
        scenario_joints: usize,
        /// The scenario's name.
        scenario: String,
        /// How long the daemon waited for a description, ms.
        waited_ms: u64,
    },
    /// While the daemon runs, the plant describes another arm than the one it was
    /// fitted to at start (a plant restarted or replaced on the prefix).
    #[error(
        "plant {plant:?} (source {source_id}) now describes {joints} links {lengths_mm:?} mm, but this daemon controls the arm it found at start, {model_joints} links {model_lengths_mm:?} mm: stopped rather than command a different arm with the old model (restart pursuitd to control the new one)"
    )]
    Changed {
        /// The plant's name.
        plant: String,
        /// Its `source_id`.
        source_id: u32,
        /// Joints it describes now.
        joints: usize,
        /// Link lengths it describes now, mm.
        lengths_mm: Vec<f64>,
        /// Joints of the daemon's model.
        model_joints: usize,
        /// Link lengths of the daemon's model, mm.
        model_lengths_mm: Vec<f64>,
    },
}

/// The scenario's task, as far as the arm must fit it: how close the object comes to
/// the base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task {
    /// Closest approach of the object to the base over the scenario, mm.
    pub closest_mm: f64,
    /// When, s.
    pub at_s: f64,
    /// The scenario's duration, s.
    pub duration_s: f64,
}

impl Task {
    /// Samples the object's path every 10 ms over the scenario.
    fn of(scene: &pursuit_core::scene::Scene, duration_s: f64) -> Self {
        let steps = (duration_s / 0.01).ceil().max(1.0) as usize;
        let mut best = Self {
            closest_mm: f64::INFINITY,
            at_s: 0.0,
            duration_s,
        };
        for k in 0..=steps {
            let t = (k as f64 * 0.01).min(duration_s);
            let p = scene.object_pose(t);
            let d = p.x.hypot(p.y);
            if d < best.closest_mm {
                best.closest_mm = d;
                best.at_s = t;
            }
        }
        best
    }
}

/// Loads a built-in scenario by name, or a scenario file by path, with `overrides`.
pub fn load_scenario(name: &str, overrides: &[Override]) -> Result<Scenario, ScenarioLoadError> {
    let parse = |t: &str| Scenario::from_toml_with(t, overrides);
    let s = load_named("scenario", name, builtin::BUILTIN, parse)?;
    Ok(s)
}

/// What the daemon takes from a scenario.
#[derive(Debug, Clone)]
pub struct Algorithm {
    /// Scenario name.
    pub name: String,
    /// The synthetic algorithm's parameters.
    pub pipeline: PipelineParams,
    /// The arm's link lengths as the controller's forward kinematics use them.
    pub arm: ArmModel,
    /// The link lengths the controller's Jacobian is built from.
    pub jacobian_arm: ArmModel,
    /// Joint limits the controller respects (the plant's reported limits are
    /// enforced on top).
    pub limits: JointLimits,
    /// How close the scenario's object comes to the base.
    pub task: Task,
    /// The plant this algorithm was fitted to ([`Algorithm::fit`]); `None`: the
    /// scenario's own arm.
    pub plant: Option<String>,
}

impl Algorithm {
    /// The algorithm of `scenario` for a control step of `dt` s.
    pub fn from_scenario(scenario: &Scenario, dt: f64) -> Result<Self, ScenarioLoadError> {
        let sim = scenario
            .sim_config(dt)
            .map_err(|source| ScenarioLoadError::Invalid {
                origin: scenario.name.clone(),
                source,
            })?;
        let alg = Self {
            name: scenario.name.clone(),
            pipeline: sim.pipeline,
            arm: sim.true_arm,
            jacobian_arm: sim.model_arm,
            limits: sim.limits,
            task: Task::of(&sim.scene, sim.duration_s),
            plant: None,
        };
        // Refuse prediction parameters here, not later on the planner thread.
        alg.planner()?;
        Ok(alg)
    }

    /// This algorithm for the plant `d` describes: its link lengths (the
    /// scenario's model lengths, for a model error, only if the plant's arm is the
    /// scenario's), its joint limits within the scenario's; refused when the
    /// controller cannot model the arm, a joint's limits leave no room, or the arm
    /// cannot reach the scenario's object.
    pub fn fit(&self, d: &pursuit_interface::ValidPlantDescription) -> Result<Self, PlantMismatch> {
        let plant = d.name().to_owned();
        let n = d.joint_count;
        let arm = ArmModel::new(&d.link_length_mm[..n]).map_err(|source| PlantMismatch::Arm {
            plant: plant.clone(),
            source,
        })?;
        let jacobian_arm = if arm == self.arm {
            self.jacobian_arm
        } else {
            arm
        };
        let mut limits =
            JointLimits::uniform(n, -1.0, 1.0, 1.0).map_err(|source| PlantMismatch::Arm {
                plant: plant.clone(),
                source,
            })?;
        let s = &self.limits;
        for i in 0..n {
            // The scenario's limits are uniform; for a longer arm use its last joint's.
            let k = i.min(s.n.saturating_sub(1));
            let p = &d.limits[i];
            limits.min[i] = p.min_rad.max(s.min[k]);
            limits.max[i] = p.max_rad.min(s.max[k]);
            limits.max_velocity[i] = p.max_velocity_rad_s.min(s.max_velocity[k]);
            if limits.min[i] >= limits.max[i] {
                return Err(PlantMismatch::Limits {
                    plant,
                    scenario: self.name.clone(),
                    index: i,
                    plant_min: p.min_rad,
                    plant_max: p.max_rad,
                    scenario_min: s.min[k],
                    scenario_max: s.max[k],
                });
            }
        }
        if arm.reach() < self.task.closest_mm {
            return Err(PlantMismatch::Reach {
                plant,
                scenario: self.name.clone(),
                joints: n,
                reach_mm: arm.reach(),
                closest_mm: self.task.closest_mm,
                at_s: self.task.at_s,
                duration_s: self.task.duration_s,
            });
        }
        Ok(Self {
            arm,
            jacobian_arm,
            limits,
            plant: Some(plant),
            ..self.clone()
        })
    }

    /// Joints of the arm.
    pub fn joints(&self) -> usize {
        self.arm.joints()
    }

    /// A fresh control side.
    pub fn guidance(&self) -> Guidance {
        Guidance::new(self.pipeline, self.arm, self.jacobian_arm, self.limits)
    }

    /// A fresh planner side.
    pub fn planner(&self) -> Result<ScenePlanner, ScenarioLoadError> {
        ScenePlanner::new(self.pipeline).map_err(|source| ScenarioLoadError::Predict {
            name: self.name.clone(),
            source,
        })
    }
}

// One obstacle limit (pursuit_core::MAX_OBSTACLES): what the wire carries is what a
// scenario may have.
const _: () = assert!(MAX_OBSTACLES == pursuit_interface::MAX_OBSERVED_OBSTACLES);

/// Converts a validated observation for the algorithm (t = stamp / 1e9 s).
pub fn to_core_observation(v: &pursuit_interface::ValidObservation, out: &mut CoreObservation) {
    out.t = v.header.stamp_ns as f64 * 1e-9;
    out.object = v.object_pose.map(|p| Pose::new(p[0], p[1], p[2]));
    let n = v.obstacle_count.min(MAX_OBSTACLES);
    for j in 0..n {
        let o = &v.obstacles[j];
        out.obstacles[j] = Obstacle::still(Point::new(o.x_mm, o.y_mm), o.radius_mm);
    }
    out.count = n;
}

/// The noise-free observation of `scene` at scene time `t` under `header`: the
/// object valid, the first [`pursuit_interface::MAX_OBSERVED_OBSTACLES`] obstacles
/// with ids `first_id`, `first_id + 1`, ... For fake scenes (tests, examples); the
/// real one, with noise, is sim-plant's. Test support (feature `test-support`).
#[cfg(any(test, feature = "test-support"))]
pub fn ideal_observation(
    scene: &pursuit_core::scene::Scene,
    t: f64,
    header: pursuit_interface::Header,
    first_id: u32,
) -> pursuit_interface::Observation {
    use pursuit_interface::scene_to_daemon::{OBSERVATION_OBJECT_VALID, OBSTACLE_VALID};
    let obj = scene.object_pose(t);
    let mut truth = [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES];
    let n = scene
        .obstacles_at(t, &mut truth)
        .min(pursuit_interface::MAX_OBSERVED_OBSTACLES);
    let mut m = pursuit_interface::Observation {
        header,
        flags: OBSERVATION_OBJECT_VALID,
        obstacle_count: n as u32,
        object_pose: [obj.x, obj.y, obj.z],
        ..pursuit_interface::Observation::default()
    };
    for (j, (slot, o)) in m.obstacles.iter_mut().zip(&truth[..n]).enumerate() {
        *slot = pursuit_interface::ObservedObstacle {
            x_mm: o.centre.x,
            y_mm: o.centre.y,
            radius_mm: o.radius,
            id: first_id + j as u32,
            flags: OBSTACLE_VALID,
        };
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_default_loads_and_unknown_names_list_the_builtins() {
        let s = load_scenario(builtin::DEFAULT, &[]).expect("fig12");
        let a = Algorithm::from_scenario(&s, 0.001).expect("algorithm");
        assert_eq!(a.joints(), 6);
        assert!(a.pipeline.prediction);
        let e = load_scenario("no-such-scenario", &[]).expect_err("unknown");
        assert!(e.to_string().contains("fig12"), "{e}");
    }

    fn description(
        lengths: &[f64],
        min: f64,
        max: f64,
    ) -> pursuit_interface::ValidPlantDescription {
        let mut m = pursuit_interface::PlantDescription {
            header: pursuit_interface::Header::new(1, 1, 1_000),
            joint_count: lengths.len() as u32,
            ..Default::default()
        };
        m.set_name("test");
        for (i, l) in lengths.iter().enumerate() {
            m.link_length_mm[i] = *l;
            m.position_min_rad[i] = min;
            m.position_max_rad[i] = max;
            m.velocity_max_rad_s[i] = 5.0;
        }
        m.validate(1_000, &pursuit_interface::ValidationParams::default())
            .expect("valid description")
    }

    #[test]
    fn fit_takes_the_plants_arm_within_the_scenarios_limits_and_refuses_what_does_not_fit() {
        let s = load_scenario(builtin::DEFAULT, &[]).expect("fig12");
        let a = Algorithm::from_scenario(&s, 0.001).expect("algorithm");
        assert!(
            a.task.closest_mm > 300.0 && a.task.closest_mm < 900.0,
            "{:?}",
            a.task
        );
        let eight = a
            .fit(&description(&[112.5; 8], -3.5, 2.0))
            .expect("8 joints fit");
        assert_eq!(eight.joints(), 8);
        assert_eq!(eight.arm.reach(), 900.0);
        assert_eq!(eight.plant.as_deref(), Some("test"));
        // Tighter of the two: the scenario's -2.9 below, the plant's 2.0 above.
        assert_eq!((eight.limits.min[7], eight.limits.max[7]), (-2.9, 2.0));
        assert_eq!(eight.limits.max_velocity[0], a.limits.max_velocity[0]);
        let e = a
            .fit(&description(&[80.0; 4], -2.0, 2.0))
            .expect_err("too short");
        assert!(matches!(e, PlantMismatch::Reach { joints: 4, .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("reaches 320.0 mm") && text.contains("no closer than"),
            "{text}"
        );
        let e = a
            .fit(&description(&[300.0; 3], 2.95, 3.5))
            .expect_err("no room");
        assert!(matches!(e, PlantMismatch::Limits { index: 0, .. }), "{e}");
        let e = a
            .fit(&description(&[450.0; 2], -2.0, 2.0))
            .expect_err("2 joints");
        assert!(matches!(e, PlantMismatch::Arm { .. }), "{e}");
    }

    #[test]
    fn fit_to_the_scenarios_own_arm_changes_nothing() {
        let s = load_scenario(builtin::DEFAULT, &[]).expect("fig12");
        let a = Algorithm::from_scenario(&s, 0.001).expect("algorithm");
        let same = a
            .fit(&description(&[150.0; 6], -2.9, 2.9))
            .expect("fig12's arm");
        assert_eq!(same.arm, a.arm);
        assert_eq!(same.jacobian_arm, a.jacobian_arm);
        assert_eq!(same.limits, a.limits);
        assert_eq!(format!("{:?}", same.pipeline), format!("{:?}", a.pipeline));
    }
}
