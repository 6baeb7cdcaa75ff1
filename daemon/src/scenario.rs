//! The algorithm's parameters from a scenario (`--scenario NAME|FILE`): arm lengths
//! and the controller's model of them, joint limits, controller, planner, grasp.
//! The daemon ignores the scene part (object, obstacles, sensor): it gets those
//! from observations.

use pursuit_core::arm::{ArmModel, JointLimits};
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
        };
        // Refuse prediction parameters here, not later on the planner thread.
        alg.planner()?;
        Ok(alg)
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
/// real one, with noise, is sim-plant's.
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
}
