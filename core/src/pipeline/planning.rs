//! Planner side of the synthetic algorithm: history, prediction, path choice.

use super::moving::Moving;
use super::{MAX_RANKED, Observation, PathChoice, PipelineParams, PlanOutcome};
use crate::arm::{ArmModel, Frames, JointLimits};
use crate::planner::{self, PlanInput, Uncertainty};
use crate::predict::{PredictError, Predictor};
use crate::types::*;

/// Samples of history kept (at 50 Hz, 20 s).
pub const HISTORY_CAPACITY: usize = 1024;

/// Observation history and the prediction/planning step. Buffers are allocated
/// once in [`ScenePlanner::new`]; [`ScenePlanner::plan`] does not allocate.
#[derive(Debug)]
pub struct ScenePlanner {
    params: PipelineParams,
    predictor: Predictor,
    t: Vec<f64>,
    object: Vec<Point>,
    obstacles: Vec<[Point; MAX_OBSTACLES]>,
    count: usize,
    len: usize,
    head: usize,
    resampled: Vec<Point>,
    predicted: Vec<Point>,
    /// 1-sigma radius of each predicted point, mm.
    radius: Vec<f64>,
    now_pts: [Point; MAX_OBSTACLES],
    grasp_pts: [Point; MAX_OBSTACLES],
    /// 1-sigma radius of each obstacle's predicted centre at the grasp, mm.
    grasp_radii: [f64; MAX_OBSTACLES],
    /// Predicted paths of the last plan: object first, then each obstacle.
    last_paths: Vec<Vec<Point>>,
    /// The last plan's candidates (kept here: about 8.5 kB, not moved per plan).
    plan: Box<planner::Plan>,
    /// The motion plan.
    moving: Moving,
}

impl ScenePlanner {
    /// A planner with empty history; refuses prediction parameters that cannot work.
    pub fn new(params: PipelineParams) -> Result<Self, PredictError> {
        let hp = params.history_points.max(3);
        let pp = params.predicted_points.max(1);
        Ok(Self {
            predictor: Predictor::new(params.predict, hp)?,
            params,
            t: vec![0.0; HISTORY_CAPACITY],
            object: vec![Point::zeros(); HISTORY_CAPACITY],
            obstacles: vec![[Point::zeros(); MAX_OBSTACLES]; HISTORY_CAPACITY],
            count: 0,
            len: 0,
            head: 0,
            resampled: vec![Point::zeros(); hp],
            predicted: vec![Point::zeros(); pp],
            radius: vec![0.0; pp],
            now_pts: [Point::zeros(); MAX_OBSTACLES],
            grasp_pts: [Point::zeros(); MAX_OBSTACLES],
            grasp_radii: [0.0; MAX_OBSTACLES],
            last_paths: (0..=MAX_OBSTACLES)
                .map(|_| Vec::with_capacity(hp + pp))
                .collect(),
            plan: Box::new(planner::Plan::new()),
            moving: Moving::new(params),
        })
    }

    /// Forgets the history.
    pub fn clear(&mut self) {
        self.len = 0;
        self.head = 0;
        self.count = 0;
    }

    /// Samples of history held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No history yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Records an observation (ignored without an object, or out of order, or when
    /// the obstacle count changes: the history restarts then).
    pub fn observe(&mut self, obs: &Observation) {
        let Some(obj) = obs.object else { return };
        if self.len > 0 {
            let last = self.t[(self.head + HISTORY_CAPACITY - 1) % HISTORY_CAPACITY];
            if obs.t <= last {
                return;
            }
            if obs.count != self.count {
                self.clear();
            }
        }
        self.count = obs.count;
        self.moving.observe(obj.z, obs.obstacles());
        self.t[self.head] = obs.t;
        self.object[self.head] = obj.xy();
        for (slot, o) in self.obstacles[self.head].iter_mut().zip(obs.obstacles()) {
            *slot = o.centre;
        }
        self.head = (self.head + 1) % HISTORY_CAPACITY;
        self.len = (self.len + 1).min(HISTORY_CAPACITY);
    }

    fn sample(&self, k: usize, body: Option<usize>) -> (f64, Point) {
        let i = (self.head + HISTORY_CAPACITY - self.len + k) % HISTORY_CAPACITY;
        let p = match body {
            None => self.object[i],
            Some(j) => self.obstacles[i][j],
        };
        (self.t[i], p)
    }

    /// Resamples the last `observe_s` seconds of one body's history at
    /// `history_points` even times and predicts `predicted_points` further ones.
    /// Returns the last observed and last predicted points and the latter's
    /// 1-sigma radius (0 where the predictor has none). Falls back to a body
    /// standing still, radius 0, when prediction fails (too few points,
    /// degenerate motion).
    fn predict_body(&mut self, body: Option<usize>) -> (Point, Point, f64) {
        let n = self.resampled.len();
        let (t_last, p_last) = self.sample(self.len - 1, body);
        let window = self.params.observe_s.max(1e-3);
        let (t_first, _) = self.sample(0, body);
        let t0 = (t_last - window).max(t_first);
        let step = (t_last - t0) / (n as f64 - 1.0);
        let mut k = 0;
        for m in 0..n {
            let tm = t0 + step * m as f64;
            while k + 1 < self.len - 1 && self.sample(k + 1, body).0 < tm {
                k += 1;
            }
            let (ta, pa) = self.sample(k, body);
            let (tb, pb) = self.sample((k + 1).min(self.len - 1), body);
            let f = if tb > ta {
                ((tm - ta) / (tb - ta)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            self.resampled[m] = pa + (pb - pa) * f;
        }
        let slot = body.map_or(0, |j| j + 1);
        self.last_paths[slot].clear();
        let ok = step > 0.0
            && self
                .predictor
                .predict_with_radius(&self.resampled, &mut self.predicted, &mut self.radius)
                .is_ok();
        if !ok {
            self.predicted.iter_mut().for_each(|p| *p = p_last);
            self.radius.iter_mut().for_each(|r| *r = 0.0);
        }
        self.last_paths[slot].extend_from_slice(&self.predicted);
        let radius = self.radius.last().copied().unwrap_or(0.0);
        (
            p_last,
            *self.predicted.last().unwrap_or(&p_last),
            if radius.is_finite() { radius } else { 0.0 },
        )
    }

    /// The arm the motion plans are for (without it, [`ScenePlanner::plan_at`]
    /// plans no motion).
    pub fn set_arm(&mut self, arm: ArmModel, limits: JointLimits) {
        self.moving.set_arm(arm, limits);
    }

    /// Motion plans that found no path so far.
    pub fn motion_failures(&self) -> u64 {
        self.moving.failures()
    }

    /// [`ScenePlanner::plan`] for an arm (see [`ScenePlanner::set_arm`]) at `q`,
    /// with a motion plan (kept or made anew; `blocked`: the arm is stuck on the
    /// one it has). Falls back to [`ScenePlanner::plan`] without an arm.
    pub fn plan_at(&mut self, q: &Joints, arm: &ArmModel, blocked: bool) -> Option<PlanOutcome> {
        let mut out = self.plan(&arm.frames(q), arm.reach())?;
        let n = self.count;
        let (now, later) = (self.now_pts, self.grasp_pts);
        out.motion = self.moving.plan(q, blocked, &out, &now[..n], &later[..n]);
        Some(out)
    }

    /// Predicts every body and chooses the path for an arm at `frames` whose
    /// controller reach is `reach_mm`. `None` with too little history.
    pub fn plan(&mut self, frames: &Frames, reach_mm: f64) -> Option<PlanOutcome> {
        if self.len < 3 {
            return None;
        }
        let (t_last, _) = self.sample(self.len - 1, None);
        let (object_now, grasp_point, grasp_radius) = self.predict_body(None);
        for j in 0..self.count {
            let (now, at_grasp, radius) = self.predict_body(Some(j));
            self.now_pts[j] = now;
            self.grasp_pts[j] = at_grasp;
            self.grasp_radii[j] = radius;
        }
        let input = PlanInput {
            joints: frames.points(),
            reach_mm,
            object_now,
            grasp_point,
            obstacles_now: &self.now_pts[..self.count],
            obstacles_at_grasp: &self.grasp_pts[..self.count],
        };
        let uncertainty = Uncertainty {
            grasp_mm: grasp_radius,
            obstacles_mm: &self.grasp_radii[..self.count],
        };
        let mut out = PlanOutcome {
            t: t_last,
            choice: PathChoice::Direct,
            grasp_point,
            feasible: false,
            ranked: [PathChoice::Direct; MAX_RANKED],
            ranked_len: 0,
            motion: None,
        };
        let as_choice = |c: &planner::Candidate| match c.via {
            None => PathChoice::Direct,
            Some(obstacle) => PathChoice::Via {
                path: c.path.0,
                obstacle,
            },
        };
        if let Ok(plan) =
            planner::plan_into_uncertain(&input, &uncertainty, &self.params.planner, &mut self.plan)
                .map(|_| &self.plan)
            && let Some(c) = plan.chosen()
        {
            out.choice = as_choice(c);
            out.feasible = true;
            out.ranked[0] = out.choice;
            out.ranked_len = 1;
            // The other feasible paths, shortest first.
            const CAP: usize = MAX_RANKED - 1;
            let mut rest = [(f64::INFINITY, PathChoice::Direct); CAP];
            let mut k = 0;
            for cand in plan.candidates() {
                if !cand.feasible || cand.path == c.path {
                    continue;
                }
                if k == CAP && cand.length_mm >= rest[CAP - 1].0 {
                    continue;
                }
                let mut i = if k < CAP {
                    k += 1;
                    k - 1
                } else {
                    CAP - 1
                };
                while i > 0 && rest[i - 1].0 > cand.length_mm {
                    rest[i] = rest[i - 1];
                    i -= 1;
                }
                rest[i] = (cand.length_mm, as_choice(cand));
            }
            for (slot, (_, r)) in out.ranked[1..].iter_mut().zip(&rest[..k]) {
                *slot = *r;
            }
            out.ranked_len = 1 + k;
        }
        Some(out)
    }

    /// The predicted paths of the last [`ScenePlanner::plan`]: index 0 the object,
    /// `1 + j` obstacle `j`.
    pub fn predicted_paths(&self) -> &[Vec<Point>] {
        &self.last_paths[..=self.count]
    }
}
