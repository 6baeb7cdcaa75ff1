//! `planner`: the planner thread's update, [`ScenePlanner::observe`] followed by
//! [`ScenePlanner::plan`], timed together, for 5, 17 and 65 bodies (the object and
//! 4, 16 or 32 obstacles, the most a scene may have) and history windows of 40 and
//! 200 points ([`PipelineParams::history_points`]), other parameters default (so
//! the default predictor, `multi`); and, for comparison, the [`COMPARED`]
//! predictors at 17 bodies and 40 points.
//!
//! The scene: observations at 50 Hz with 0.5 mm of deterministic pseudo-noise;
//! the object on a slow arc in front of the arm, the obstacles on a golden-angle
//! spiral, each on its own straight course at 20-60 mm/s. The history is first
//! filled for the observation phase (`observe_s`, 6 s), then each update adds one
//! observation and plans, for a paper arm at `q0` of [`super::tick`].

use hdrhistogram::Histogram;
use pursuit_core::arm::{ArmModel, joints_from};
use pursuit_core::pipeline::{Observation, PipelineParams, ScenePlanner};
use pursuit_core::predict::{PredictMode, PredictParams};
use pursuit_core::types::*;
use pursuit_rt::clock::monotonic_ns;

use super::stats::{self, Summary};

/// Observation rate, Hz.
pub const OBSERVATION_HZ: f64 = 50.0;
/// Obstacle counts (bodies = 1 + these).
pub const OBSTACLES: [usize; 3] = [4, 16, MAX_OBSTACLES];
/// History windows, points.
pub const HISTORIES: [usize; 2] = [40, 200];
/// Other predictors timed at 17 bodies and 40 points, beside the default.
pub const COMPARED: [PredictMode; 1] = [PredictMode::Poly];

/// One case's update times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerCase {
    /// The predictor.
    pub mode: PredictMode,
    /// Bodies: the object and the obstacles.
    pub bodies: usize,
    /// History points.
    pub history_points: usize,
    /// Update time (observe + plan), ns.
    pub update: Summary,
}

impl PlannerCase {
    /// The JSON key, `bodies_{b}_hist_{h}` for the default predictor, else
    /// `{mode}_bodies_{b}_hist_{h}`.
    pub fn key(&self) -> String {
        let case = format!("bodies_{}_hist_{}", self.bodies, self.history_points);
        if self.mode == PredictMode::default() {
            case
        } else {
            format!("{}_{case}", self.mode)
        }
    }
}

/// The observation at time `t` with `obstacles` obstacles.
pub fn observation(t: f64, obstacles: usize) -> Observation {
    let mut obs = Observation::empty(t);
    let k = (t * OBSERVATION_HZ).round() as u64;
    let a = 0.6 + 0.08 * t;
    obs.object = Some(Pose::new(
        250.0 + 350.0 * a.cos() + noise(k, 0),
        -50.0 + 350.0 * a.sin() + noise(k, 1),
        a + 1.0,
    ));
    let n = obstacles.min(MAX_OBSTACLES);
    for j in 0..n {
        let r = 200.0 + 650.0 * (j as f64 + 0.5) / n as f64;
        let ang = 2.399_963 * j as f64;
        let heading = 1.3 * j as f64 + 0.5;
        let speed = 20.0 + 40.0 * ((j * 7) % 11) as f64 / 10.0;
        let c = Point::new(r * ang.cos(), r * ang.sin())
            + Point::new(heading.cos(), heading.sin()) * speed * t;
        obs.obstacles[j] = Obstacle::still(
            c + Point::new(noise(k, 2 + 2 * j as u64), noise(k, 3 + 2 * j as u64)),
            25.0,
        );
    }
    obs.count = n;
    obs
}

/// Deterministic pseudo-noise in [-0.5, 0.5) mm from a sample index and a channel.
fn noise(k: u64, channel: u64) -> f64 {
    let mut x = k.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ channel.wrapping_mul(0xD1B5_4A32_D192_ED03);
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// Times `updates` updates of every case.
pub fn run(updates: usize) -> Vec<PlannerCase> {
    let mut cases: Vec<(PredictMode, usize, usize)> = Vec::new();
    for &n in &OBSTACLES {
        for &hp in &HISTORIES {
            cases.push((PredictMode::default(), n, hp));
        }
    }
    cases.extend(COMPARED.map(|m| (m, 16, 40)));
    cases
        .into_iter()
        .map(|(mode, n, hp)| time_case(mode, n, hp, updates))
        .collect()
}

/// Times `updates` updates with `obstacles` obstacles, `history_points` points
/// and the predictor `mode`.
fn time_case(
    mode: PredictMode,
    obstacles: usize,
    history_points: usize,
    updates: usize,
) -> PlannerCase {
    let arm = ArmModel::paper();
    let q0 = joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("six joints fit");
    let frames = arm.frames(&q0);
    let params = PipelineParams {
        history_points,
        predict: PredictParams {
            mode,
            ..PredictParams::default()
        },
        ..PipelineParams::default()
    };
    let mut planner = ScenePlanner::new(params).expect("default prediction parameters are valid");
    let mut h: Histogram<u64> = stats::histogram();
    let fill = (params.observe_s * OBSERVATION_HZ).round() as usize;
    for k in 0..fill {
        planner.observe(&observation(k as f64 / OBSERVATION_HZ, obstacles));
    }
    for k in fill..fill + updates {
        let obs = observation(k as f64 / OBSERVATION_HZ, obstacles);
        let t0 = monotonic_ns();
        planner.observe(&obs);
        let plan = planner.plan(&frames, arm.reach());
        let t1 = monotonic_ns();
        std::hint::black_box(plan);
        stats::record(&mut h, t1 - t0);
    }
    PlannerCase {
        mode,
        bodies: obstacles + 1,
        history_points,
        update: Summary::of(&h),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_plans_and_is_timed() {
        let arm = ArmModel::paper();
        let frames = arm.frames(&Joints::zeros());
        let mut planner = ScenePlanner::new(PipelineParams::default()).expect("params");
        for k in 0..300 {
            planner.observe(&observation(k as f64 / OBSERVATION_HZ, 16));
        }
        assert!(planner.plan(&frames, arm.reach()).is_some(), "no plan");
        let cases = run(3);
        assert_eq!(cases.len(), 6 + COMPARED.len());
        for c in &cases {
            assert!(c.update.count == 3 && c.update.p50 > 0.0, "{c:?}");
        }
        assert_eq!(
            cases[5].key(),
            format!("bodies_{}_hist_200", MAX_OBSTACLES + 1)
        );
        assert_eq!(cases[6].key(), "poly_bodies_17_hist_40");
    }

    #[test]
    fn noise_is_bounded_and_varies() {
        let v: Vec<f64> = (0..1000).map(|k| noise(k, 3)).collect();
        assert!(v.iter().all(|x| (-0.5..0.5).contains(x)));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!(v.windows(2).any(|w| w[0] != w[1]));
    }
}
