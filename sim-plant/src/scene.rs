//! The simulated scene, pure: the scenario's object and obstacles as functions of the
//! scene time `t` (s; 0 at the first observation, see [`crate::run`]), noisy
//! observations and the true state.
//!
//! Noise is drawn exactly as the offline simulator (`pursuit_core::sim::run`) draws
//! it, in the same order per observation: object x, object y, object psi, then for
//! each obstacle x, y. With the same seed the k-th observation carries the same noise
//! as the simulator's k-th.

use pursuit_core::scenario::{Scenario, SensorSection};
use pursuit_core::scene::{Noise, Scene};
use pursuit_core::types::{MAX_OBSTACLES, Obstacle, Point};
use pursuit_interface::scene_to_client::{
    TRUE_OBSTACLE_VALID, TRUTH_OBJECT_PRESENT, TRUTH_SCENARIO_FINISHED,
};
use pursuit_interface::scene_to_daemon::{OBSERVATION_OBJECT_VALID, OBSTACLE_VALID};
use pursuit_interface::{
    Evaluation, GroundTruth, Header, MAX_OBSERVED_OBSTACLES, Observation, ObservedObstacle,
    TrueObstacle,
};

/// Why a scene cannot be simulated over the interface.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// More obstacles than an `Observation` carries.
    #[error("the scenario has {got} obstacles; an Observation carries at most {max}")]
    TooManyObstacles {
        /// Obstacles in the scenario.
        got: usize,
        /// [`MAX_OBSERVED_OBSTACLES`].
        max: usize,
    },
}

// One obstacle limit (pursuit_core::MAX_OBSTACLES): a scenario the check accepts
// fits in an Observation and a GroundTruth.
const _: () = assert!(MAX_OBSTACLES == MAX_OBSERVED_OBSTACLES);

/// Object, obstacles and the sensor.
#[derive(Debug, Clone)]
pub struct SceneSim {
    scene: Scene,
    noise: Noise,
    noise_mm: f64,
    noise_rad: f64,
    duration_s: f64,
    truth: [Obstacle; MAX_OBSTACLES],
}

impl SceneSim {
    /// The scenario's scene with its sensor noise (`sensor.noise_mm`, `noise_rad`,
    /// `seed`).
    pub fn from_scenario(s: &Scenario) -> Result<Self, SceneError> {
        Self::new(s.scene(), &s.sensor, s.duration_s)
    }

    /// `scene` observed with `sensor`'s noise; `duration_s` sets `SCENARIO_FINISHED`.
    pub fn new(scene: Scene, sensor: &SensorSection, duration_s: f64) -> Result<Self, SceneError> {
        if scene.obstacles.len() > MAX_OBSERVED_OBSTACLES {
            return Err(SceneError::TooManyObstacles {
                got: scene.obstacles.len(),
                max: MAX_OBSERVED_OBSTACLES,
            });
        }
        Ok(Self {
            scene,
            noise: Noise::new(sensor.seed),
            noise_mm: sensor.noise_mm,
            noise_rad: sensor.noise_rad,
            duration_s,
            truth: [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES],
        })
    }

    /// The true scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Run length of the scenario, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// A noisy observation of the scene at `t` s. Obstacle `k` has id `k` (its index
    /// in the scenario file).
    pub fn observe(&mut self, t: f64, header: Header) -> Observation {
        let mut m = Observation {
            header,
            flags: OBSERVATION_OBJECT_VALID,
            ..Observation::default()
        };
        let obj = self.scene.object_pose(t);
        let dn = self.noise.point(self.noise_mm);
        m.object_pose = [
            obj.x + dn.x,
            obj.y + dn.y,
            obj.z + self.noise.gaussian(self.noise_rad),
        ];
        let n = self.scene.obstacles_at(t, &mut self.truth);
        for k in 0..n {
            let dn = self.noise.point(self.noise_mm);
            let o = &self.truth[k];
            m.obstacles[k] = ObservedObstacle {
                x_mm: o.centre.x + dn.x,
                y_mm: o.centre.y + dn.y,
                radius_mm: o.radius,
                id: k as u32,
                flags: OBSTACLE_VALID,
            };
        }
        m.obstacle_count = n as u32;
        m
    }

    /// The true state at `t` with `evaluation`. `SCENARIO_FINISHED` once `t` reaches
    /// the scenario's duration or the object was grasped.
    pub fn ground_truth(&mut self, t: f64, header: Header, evaluation: Evaluation) -> GroundTruth {
        let pose = self.scene.object_pose(t);
        let vel = self.scene.object_velocity(t);
        let mut m = GroundTruth {
            header,
            flags: TRUTH_OBJECT_PRESENT,
            object_pose: [pose.x, pose.y, pose.z],
            object_velocity: [vel.x, vel.y, vel.z],
            evaluation,
            ..GroundTruth::default()
        };
        let grasped = evaluation.flags & pursuit_interface::scene_to_client::EVAL_GRASPED != 0;
        if t >= self.duration_s || grasped {
            m.flags |= TRUTH_SCENARIO_FINISHED;
        }
        let n = self.scene.obstacles_at(t, &mut self.truth);
        for k in 0..n {
            let o = &self.truth[k];
            m.obstacles[k] = TrueObstacle {
                x_mm: o.centre.x,
                y_mm: o.centre.y,
                radius_mm: o.radius,
                vx_mm_s: o.velocity.x,
                vy_mm_s: o.velocity.y,
                id: k as u32,
                flags: TRUE_OBSTACLE_VALID,
            };
        }
        m.obstacle_count = n as u32;
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_core::scenario::builtin;
    use pursuit_interface::ValidationParams;

    fn fig12() -> Scenario {
        Scenario::from_toml(builtin::text("fig12").expect("built in")).expect("valid")
    }

    #[test]
    fn observations_are_the_truth_plus_the_simulators_noise() {
        let s = fig12();
        let mut sim = SceneSim::from_scenario(&s).expect("4 obstacles");
        // The same draws in the same order as core/src/sim.rs.
        let mut noise = Noise::new(s.sensor.seed);
        let mut truth = [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES];
        for k in 0..5 {
            let t = k as f64 * 0.02;
            let m = sim.observe(t, Header::new(1, k + 1, 1_000));
            let obj = s.scene().object_pose(t);
            let dn = noise.point(s.sensor.noise_mm);
            let dpsi = noise.gaussian(s.sensor.noise_rad);
            assert_eq!(m.object_pose, [obj.x + dn.x, obj.y + dn.y, obj.z + dpsi]);
            let n = s.scene().obstacles_at(t, &mut truth);
            assert_eq!(m.obstacle_count as usize, n);
            for j in 0..n {
                let dn = noise.point(s.sensor.noise_mm);
                assert_eq!(m.obstacles[j].x_mm, truth[j].centre.x + dn.x);
                assert_eq!(m.obstacles[j].y_mm, truth[j].centre.y + dn.y);
                assert_eq!(m.obstacles[j].id, j as u32);
            }
            assert!(m.validate(1_000, &ValidationParams::default()).is_ok());
        }
    }

    #[test]
    fn ground_truth_is_the_scene_and_validates() {
        let s = fig12();
        let mut sim = SceneSim::from_scenario(&s).expect("valid");
        let g = sim.ground_truth(2.0, Header::new(1, 1, 5), Evaluation::default());
        let obj = s.scene().object_pose(2.0);
        assert_eq!(g.object_pose, [obj.x, obj.y, obj.z]);
        assert!((g.object_velocity[0] - 8.43).abs() < 1e-6);
        assert_eq!(g.obstacle_count, 4);
        assert!((g.obstacles[1].vy_mm_s + 6.13).abs() < 1e-6);
        assert_eq!(g.flags, TRUTH_OBJECT_PRESENT);
        assert!(g.validate(5, &ValidationParams::default()).is_ok());
        let late = sim.ground_truth(s.duration_s, Header::new(1, 2, 5), Evaluation::default());
        assert_ne!(late.flags & TRUTH_SCENARIO_FINISHED, 0);
    }

    #[test]
    fn more_obstacles_than_the_wire_carries_are_refused() {
        let s = fig12();
        let mut scene = s.scene();
        let o = scene.obstacles[0].clone();
        scene.obstacles = vec![o; MAX_OBSERVED_OBSTACLES + 1];
        let e = SceneSim::new(scene, &s.sensor, 1.0).expect_err("33 obstacles");
        assert_eq!(e, SceneError::TooManyObstacles { got: 33, max: 32 });
    }
}
