//! The offline closed-loop simulator: the synthetic algorithm ([`crate::pipeline`])
//! driving an ideal kinematic arm (each command is reached within its tick) in a
//! [`Scene`], with seeded noisy observations at their own rate. The same seed gives
//! the same bytes out.
//!
//! Evaluation uses the truth: the true arm (its own link lengths) against the true
//! object and obstacles.

use crate::arm::{ArmModel, Frames, JointLimits};
use crate::geometry::segment_point_distance;
use crate::pipeline::{
    Driver, Guidance, Observation, Phase, PipelineParams, PlanOutcome, ScenePlanner,
};
use crate::predict::PredictError;
use crate::scene::{Noise, Scene};
use crate::types::*;

/// One closed-loop run.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Object and obstacles.
    pub scene: Scene,
    /// The real arm's link lengths (moves, evaluated; the controller's forward
    /// kinematics use them too).
    pub true_arm: ArmModel,
    /// The link lengths the controller's Jacobian is built from (Table 2's `l^` for
    /// Simulation 2's "Jacobian with errors"; else the true ones).
    pub model_arm: ArmModel,
    /// Joint limits.
    pub limits: JointLimits,
    /// Initial joint angles, rad.
    pub initial: Joints,
    /// The algorithm's parameters.
    pub pipeline: PipelineParams,
    /// Control step, s. Typical: 0.001 (the daemon's 1 kHz).
    pub dt: f64,
    /// Run length, s.
    pub duration_s: f64,
    /// Observation rate, Hz. Typical: 50.
    pub observation_rate_hz: f64,
    /// Position noise per axis, mm (1 sigma).
    pub noise_mm: f64,
    /// Attitude noise, rad (1 sigma).
    pub noise_rad: f64,
    /// Noise seed.
    pub seed: u64,
    /// End the run at the first grasp.
    pub stop_at_grasp: bool,
    /// Record a sample every this many ticks (1 = every tick).
    pub record_every: usize,
}

/// The state at one recorded instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Joint angles of the true arm, rad.
    pub q: Joints,
    /// True end-effector pose.
    pub ee: Pose,
    /// True object pose.
    pub object: Pose,
    /// |object - end-effector| in the plane, mm.
    pub position_error_mm: f64,
    /// |wrapped attitude error|, rad.
    pub attitude_error_rad: f64,
    /// Smallest link-to-obstacle-surface distance now, mm (infinite without obstacles).
    pub clearance_mm: f64,
    /// Smallest end-effector-to-obstacle-centre distance now, mm.
    pub ee_obstacle_mm: f64,
    /// The controller's phase.
    pub phase: Phase,
    /// Path number of the plan in force (1 = C1), 0 before a plan.
    pub path: usize,
    /// Collisions begun so far.
    pub collisions: usize,
    /// Grasped at or before this instant.
    pub grasped: bool,
}

/// What a run showed.
#[derive(Debug, Clone)]
pub struct SimResult {
    /// Recorded samples (every `record_every` ticks, plus the last).
    pub samples: Vec<Sample>,
    /// Whether the true end-effector came within the grasp tolerances.
    pub grasped: bool,
    /// First time it did, s.
    pub t_grasp_s: Option<f64>,
    /// First time the position error fell below 1 mm and stayed there to the end, s.
    pub t_1mm_s: Option<f64>,
    /// First time the position error fell below the grasp position tolerance, s
    /// (attitude not required).
    pub t_reach_s: Option<f64>,
    /// The plan followed.
    pub plan: Option<PlanOutcome>,
    /// Smallest clearance between any link and any obstacle surface, mm.
    pub min_clearance_mm: f64,
    /// Smallest end-effector to obstacle-centre distance, mm.
    pub min_ee_obstacle_mm: f64,
    /// Ticks at which a link touched an obstacle (clearance <= 0).
    pub collision_ticks: usize,
    /// Collisions begun: each obstacle's contact with the arm counts once until it
    /// ends (as `sim-plant`'s evaluation counts them).
    pub collisions: usize,
    /// Predicted paths at planning time (object first, then obstacles).
    pub predicted_paths: Vec<Vec<Point>>,
    /// Final position error, mm.
    pub final_position_error_mm: f64,
    /// Final attitude error, rad.
    pub final_attitude_error_rad: f64,
    /// Ticks run.
    pub ticks: usize,
    /// The first contact of a link with an obstacle, if any.
    pub first_contact: Option<Contact>,
    /// Times the path in force was changed for another (re-planning).
    pub path_changes: u64,
    /// Time the constraints held the arm back (blocked), s.
    pub blocked_s: f64,
    /// Ticks in which the avoidance constraints could not all be met.
    pub relaxed_ticks: usize,
    /// Escapes of the guard for link 1 (times it began to turn joint 1 out of a
    /// closing way).
    pub guard_escapes: u64,
    /// Time the guard for link 1 spent turning joint 1, s.
    pub guard_escape_s: f64,
}

/// A link touching an obstacle (clearance <= 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// When it began, s.
    pub t_s: f64,
    /// The link, 1-based.
    pub link: usize,
    /// The obstacle's index in the scene.
    pub obstacle: usize,
    /// The deepest the link went into that obstacle before they parted (or the run
    /// ended), mm.
    pub depth_mm: f64,
    /// When they parted again, s (`None`: still touching at the end).
    pub until_s: Option<f64>,
}

impl SimResult {
    /// Path number of the plan followed (1 = C1).
    pub fn path_number(&self) -> Option<usize> {
        self.plan.map(|p| p.choice.path_number())
    }
}

pub use crate::arm::{clearance, nearest_pair};

/// The distance from link `link` to obstacle `o`'s surface, mm.
fn link_clearance(frames: &Frames, link: usize, o: &Obstacle) -> f64 {
    let (a, b) = frames.link(link);
    segment_point_distance(a, b, o.centre) - o.radius
}

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The prediction parameters were refused.
    #[error("prediction: {0}")]
    Predict(#[from] PredictError),
    /// A step, duration or rate that is not a positive finite number.
    #[error("{what} is {value}; it must be finite and > 0")]
    Timing {
        /// Which of `dt`, `duration_s`, `observation_rate_hz`.
        what: &'static str,
        /// The value given.
        value: f64,
    },
}

/// Runs one simulation.
pub fn run(cfg: &SimConfig) -> Result<SimResult, SimError> {
    for (what, value) in [
        ("dt", cfg.dt),
        ("duration_s", cfg.duration_s),
        ("observation_rate_hz", cfg.observation_rate_hz),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(SimError::Timing { what, value });
        }
    }
    let mut driver = Driver::new(Guidance::new(
        cfg.pipeline,
        cfg.true_arm,
        cfg.model_arm,
        cfg.limits,
    ));
    let mut planner = ScenePlanner::new(cfg.pipeline)?;
    planner.set_arm(cfg.true_arm, cfg.limits);
    let mut noise = Noise::new(cfg.seed);
    let mut q = cfg.initial;
    let ticks = (cfg.duration_s / cfg.dt).round() as usize;
    let obs_period = 1.0 / cfg.observation_rate_hz;
    let mut next_obs = 0.0;
    let record_every = cfg.record_every.max(1);
    let mut res = SimResult::empty(ticks / record_every + 2);
    let mut judge = Judge::new();
    for tick in 0..=ticks {
        let t = tick as f64 * cfg.dt;
        // Observations arrive at their own rate, with noise.
        let new_obs = t + 1e-12 >= next_obs;
        if new_obs {
            next_obs += obs_period;
            let obs = observe(cfg, &mut noise, t);
            driver.observe(&obs);
            if cfg.pipeline.prediction {
                planner.observe(&obs);
            }
        }
        // The first plan as soon as the observation phase is over, then (re-planning)
        // one per new observation, as the daemon's planner thread does.
        let wanted = driver.wants_plan(t) && (driver.guidance().plan().is_none() || new_obs);
        if wanted {
            let blocked = driver.guidance().is_blocked();
            if let Some(plan) = planner.plan_at(&q, &cfg.true_arm, blocked) {
                let first = driver.guidance().plan().is_none();
                driver.offer(plan);
                driver.hand_over(t);
                if first {
                    res.predicted_paths = planner.predicted_paths().to_vec();
                }
            }
        }
        let out = driver.tick(t, &q, cfg.dt);
        res.relaxed_ticks += usize::from(out.relaxed);
        let path = driver
            .guidance()
            .plan()
            .map_or(0, |p| p.choice.path_number());
        // Evaluate the true arm before it moves.
        let (sample, grasped_now) = judge.score(cfg, &mut res, t, q, out.phase, path);
        let last = tick == ticks || (cfg.stop_at_grasp && grasped_now);
        if tick % record_every == 0 || last {
            res.samples.push(sample);
        }
        res.ticks = tick + 1;
        if last {
            res.t_1mm_s = judge.settled_below_1mm(t, cfg.dt);
            break;
        }
        // The ideal arm reaches its command within the tick.
        q = out.command;
    }
    let guidance = driver.guidance();
    res.plan = guidance.plan().copied();
    res.path_changes = guidance.path_changes();
    res.blocked_s = guidance.blocked_s();
    res.guard_escapes = guidance.escapes();
    res.guard_escape_s = guidance.escaping_s();
    Ok(res)
}

/// The observation at `t`: the object and every obstacle with seeded noise on their
/// positions (the object's attitude too); obstacles carry no velocity, as a camera's
/// would not.
fn observe(cfg: &SimConfig, noise: &mut Noise, t: f64) -> Observation {
    let mut obs = Observation::empty(t);
    let obj = cfg.scene.object_pose(t);
    let dn = noise.point(cfg.noise_mm);
    obs.object = Some(Pose::new(
        obj.x + dn.x,
        obj.y + dn.y,
        obj.z + noise.gaussian(cfg.noise_rad),
    ));
    let mut truth = [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES];
    let n = cfg.scene.obstacles_at(t, &mut truth);
    for j in 0..n {
        let dn = noise.point(cfg.noise_mm);
        obs.obstacles[j] = Obstacle {
            centre: truth[j].centre + dn,
            radius: truth[j].radius,
            velocity: Point::zeros(),
        };
    }
    obs.count = n;
    obs
}

impl SimResult {
    /// A result before the first tick, with room for `samples` samples.
    fn empty(samples: usize) -> Self {
        SimResult {
            samples: Vec::with_capacity(samples),
            grasped: false,
            t_grasp_s: None,
            t_1mm_s: None,
            t_reach_s: None,
            plan: None,
            min_clearance_mm: f64::INFINITY,
            min_ee_obstacle_mm: f64::INFINITY,
            collision_ticks: 0,
            collisions: 0,
            predicted_paths: Vec::new(),
            final_position_error_mm: f64::NAN,
            final_attitude_error_rad: f64::NAN,
            ticks: 0,
            first_contact: None,
            path_changes: 0,
            blocked_s: 0.0,
            relaxed_ticks: 0,
            guard_escapes: 0,
            guard_escape_s: 0.0,
        }
    }
}

/// The truth's verdict, tick by tick: the true arm against the true object and
/// obstacles, accumulated into the [`SimResult`].
struct Judge {
    /// Whether each obstacle touches the arm (a contact counts once until it ends).
    in_contact: [bool; MAX_OBSTACLES],
    /// The last time the position error was 1 mm or more (`Some(0)` at the start).
    last_above_1mm: Option<f64>,
    /// The obstacles now.
    truth: [Obstacle; MAX_OBSTACLES],
}

impl Judge {
    fn new() -> Self {
        Judge {
            in_contact: [false; MAX_OBSTACLES],
            last_above_1mm: Some(0.0),
            truth: [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES],
        }
    }

    /// Scores the true arm at joint angles `q` at `t`: errors, clearance, contacts,
    /// grasp, into `res`; returns the tick's sample and whether it grasps now.
    fn score(
        &mut self,
        cfg: &SimConfig,
        res: &mut SimResult,
        t: f64,
        q: Joints,
        phase: Phase,
        path: usize,
    ) -> (Sample, bool) {
        let frames = cfg.true_arm.frames(&q);
        let ee = frames.pose();
        let obj = cfg.scene.object_pose(t);
        let n = cfg.scene.obstacles_at(t, &mut self.truth);
        let truth = &self.truth[..n];
        let pos_err = (obj.xy() - ee.xy()).norm();
        let att_err = wrap_angle(obj.z - ee.z).abs();
        let (cl, link, obstacle) = nearest_pair(&frames, truth);
        if cl <= 0.0 || self.in_contact[..n].iter().any(|c| *c) {
            for (j, o) in truth.iter().enumerate() {
                let touching = (1..=frames.links()).any(|k| link_clearance(&frames, k, o) <= 0.0);
                if touching && !self.in_contact[j] {
                    res.collisions += 1;
                }
                self.in_contact[j] = touching;
            }
        }
        match &mut res.first_contact {
            None if cl <= 0.0 => {
                res.first_contact = Some(Contact {
                    t_s: t,
                    link,
                    obstacle,
                    depth_mm: -cl,
                    until_s: None,
                });
            }
            Some(c) if c.until_s.is_none() => {
                let d = link_clearance(&frames, c.link, &truth[c.obstacle]);
                if d > 0.0 {
                    c.until_s = Some(t);
                } else {
                    c.depth_mm = c.depth_mm.max(-d);
                }
            }
            _ => {}
        }
        let ee_ob = truth
            .iter()
            .map(|o| (o.centre - ee.xy()).norm())
            .fold(f64::INFINITY, f64::min);
        res.min_clearance_mm = res.min_clearance_mm.min(cl);
        res.min_ee_obstacle_mm = res.min_ee_obstacle_mm.min(ee_ob);
        if cl <= 0.0 {
            res.collision_ticks += 1;
        }
        if pos_err >= 1.0 {
            self.last_above_1mm = Some(t);
        }
        let grasp = &cfg.pipeline.grasp;
        if pos_err < grasp.position_mm && res.t_reach_s.is_none() {
            res.t_reach_s = Some(t);
        }
        let grasped_now = pos_err < grasp.position_mm && att_err < grasp.attitude_rad;
        if grasped_now && !res.grasped {
            res.grasped = true;
            res.t_grasp_s = Some(t);
        }
        res.final_position_error_mm = pos_err;
        res.final_attitude_error_rad = att_err;
        let sample = Sample {
            t,
            q,
            ee,
            object: obj,
            position_error_mm: pos_err,
            attitude_error_rad: att_err,
            clearance_mm: cl,
            ee_obstacle_mm: ee_ob,
            phase,
            path,
            collisions: res.collisions,
            grasped: res.grasped,
        };
        (sample, grasped_now)
    }

    /// When the position error fell below 1 mm for good, if it had by `t` (the last
    /// tick, step `dt`).
    fn settled_below_1mm(&self, t: f64, dt: f64) -> Option<f64> {
        match self.last_above_1mm {
            Some(ta) if ta >= t => None,
            Some(ta) => Some(ta + dt),
            None => Some(0.0),
        }
    }
}
