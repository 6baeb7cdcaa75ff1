//! Avoidance as hard constraints of the per-tick solve (ours; the paper's method is
//! [`super::paper`]). Each tick solves, for the joint velocity `qd` (rad/s),
//!
//! ```text
//! minimise    |W (J qd - v)|^2 + lambda |qd|^2          (the DLS step, eq. 4, as a least-squares cost)
//! subject to  n^T (J_p qd - u) >= -xi (d - d_s) / (d_i - d_s)   for each near link-obstacle pair
//!             max(-qd_max, (q_min + m - q) / dt) <= qd <= min(qd_max, (q_max - m - q) / dt)
//! ```
//!
//! - `v` is the tick's task velocity (the control law's step, feedforward and
//!   shaping, over `dt`); `W = diag(1, 1, attitude_scale_mm)` and `lambda` (the
//!   adaptive damping) are those of [`crate::dls`], so with no constraint active the
//!   step is the DLS step.
//! - A **pair** is a link (a segment) and an obstacle (a disc) whose surfaces are
//!   closer than the influence distance `d_i`. `d` is their distance, `n` the unit
//!   normal from the obstacle's centre to the link's nearest point `p`, `J_p` the
//!   Jacobian of `p` on its link, `u` the obstacle's estimated velocity. The
//!   constraint is the velocity damper of Faverjon and Tournassoud (ICRA 1987) with
//!   the obstacle's own motion, as in NEO (Haviland and Corke, RA-L 2021): the
//!   distance may shrink at most at `xi (d - d_s) / (d_i - d_s)`, zero at the
//!   stopping distance `d_s`, and an obstacle that comes at the link makes the link
//!   move away (the right-hand side turns positive).
//! - The joint limits, with a margin `m`, and the speed limits are constraints too.
//!
//! **When the constraints cannot all be met** (an obstacle pushes a link against a
//! joint limit or another obstacle), the arm keeps the joint limits and violates the
//! pairs as little as it can, lexicographically: first the least common give
//! `sigma >= 0` (`row + |row| sigma >= b`, so every pair gives the same joint speed
//! along its unit row) whatever the task; then, with the pairs that set `sigma`
//! (by their multipliers) kept at it, the least common give of the others; then the
//! task with each pair given what it gives at that solution.
//! [`MethodOutput::relaxed`] reports it. (Until 2026-12-15 one QP weighed the slack
//! against the task, 1e6 times heavier; its slack column was a few thousandths
//! after the solver normalised the rows, at a weight of 1e11 or more,
//! and the solver took it for dependent: it reported a feasible problem infeasible
//! and the arm held still while an obstacle came on, suite-2-0170 and -0186.)
//!
//! **Hold** ([`Constrained::hold`]): in the observation phase and in a hold, the
//! cost is `|qd - k (q_home - q)|^2` under the same constraints: the arm stays at
//! `q_home`, moves out of the way of an obstacle that comes at it, and comes back.
//!
//! What the constraints guarantee between two ticks, and under what assumptions,
//! is in the README ("Safety: what the constraints guarantee").

pub mod base_guard;
mod gaps;
mod keys;
mod pairs;
mod params;
#[cfg(test)]
mod tests;

use super::{MethodOutput, Step};
use crate::dls;
use crate::qp::{MAX_VARS, Problem, QpError, Solver};
use crate::types::*;
use base_guard::BaseGuard;
use gaps::Gaps;
use keys::{SLACK_KEY, box_key};
use pairs::Pairs;

pub use gaps::{Gap, MAX_GAPS};
pub use pairs::Pair;
pub use params::{ConstrainedParams, MAX_PAIRS, ParamError};

/// The constrained method's state: the QP, its solvers (warm-started) and the pairs.
#[derive(Debug, Clone)]
pub struct Constrained {
    params: ConstrainedParams,
    pairs: Pairs,
    gaps: Gaps,
    guard: BaseGuard,
    problem: Problem,
    solver: Solver,
    /// The least give when the pairs cannot all be met.
    least_solver: Solver,
    /// The least give of the pairs that did not set it.
    spread_solver: Solver,
    /// The task within that give.
    within_solver: Solver,
}

/// What the QP of one tick is for.
#[derive(Debug, Clone, Copy)]
enum Objective {
    /// The DLS least-squares cost towards the task step `dx` (per tick).
    Task(Pose),
    /// Return to a joint posture.
    Home(Joints),
    /// Move towards a joint posture at a joint speed (rad/s, the largest joint's).
    Follow(Joints, f64),
}

impl Constrained {
    /// The method with `params` (checked by [`ConstrainedParams::validate`]).
    pub fn new(params: ConstrainedParams) -> Self {
        Self {
            params,
            pairs: Pairs::default(),
            gaps: Gaps::default(),
            guard: BaseGuard::new(),
            problem: Problem::default(),
            solver: Solver::default(),
            least_solver: Solver::default(),
            spread_solver: Solver::default(),
            within_solver: Solver::default(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ConstrainedParams {
        &self.params
    }

    /// The QP of the last step (in a step whose pairs could not all be met, the
    /// task within the least give), for benchmarks.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The closing gaps the last step pulled the arm out of.
    pub fn gaps(&self) -> impl Iterator<Item = &Gap> {
        self.gaps.iter()
    }

    /// The guard for link 1 (its verdict and alarms).
    pub fn base_guard(&self) -> &BaseGuard {
        &self.guard
    }

    /// The pairs constrained in the last step.
    pub fn pairs(&self) -> &[Pair] {
        self.pairs.as_slice()
    }

    /// One tracking step towards the shaped task step `dx` (mm, mm, rad per tick).
    pub fn track(&mut self, s: &Step<'_>, dx: Pose) -> MethodOutput {
        self.solve(s, Objective::Task(dx))
    }

    /// One step that holds `home` and keeps the arm clear.
    pub fn hold(&mut self, s: &Step<'_>, home: &Joints) -> MethodOutput {
        self.solve(s, Objective::Home(*home))
    }

    /// One step towards the posture `target` at `speed` rad/s (the largest joint's),
    /// clear of the obstacles.
    pub fn follow(&mut self, s: &Step<'_>, target: &Joints, speed: f64) -> MethodOutput {
        self.solve(s, Objective::Follow(*target, speed))
    }

    fn solve(&mut self, s: &Step<'_>, objective: Objective) -> MethodOutput {
        let n = s.limits.n.min(MAX_JOINTS);
        let dt = s.dt;
        if !(dt > 0.0 && dt.is_finite()) || n + 1 > MAX_VARS {
            return MethodOutput::hold(hold_command(s));
        }
        let p = self.params;
        self.pairs.find(s, &p);
        self.gaps.find(s, self.pairs.as_slice(), &p);
        self.guard.advance(s, &p);
        let (lambda, task, wanted) = match objective {
            Objective::Task(dx) => {
                let (lambda, v) = self.task_cost(s, n, &dx);
                (lambda, Some(v), None)
            }
            Objective::Home(home) => {
                let r = self.home_reference(s, n, &home);
                self.joint_cost(s, n, &r);
                (0.0, None, None)
            }
            Objective::Follow(target, speed) => {
                let r = follow_reference(s, n, &target, speed);
                self.joint_cost(s, n, &r);
                (0.0, None, Some(r))
            }
        };
        self.push_constraints(s, n, Relax::No);
        let answer = match self.solver.solve(&self.problem) {
            Ok(_) => Some(Answer::Met),
            Err(QpError::Infeasible { .. }) => self.relaxed(s, n),
            Err(_) => None,
        };
        let Some(answer) = answer else {
            return MethodOutput {
                relaxed: true,
                ..MethodOutput::hold(hold_command(s))
            };
        };
        let relaxed = answer != Answer::Met;
        let solver = match answer {
            Answer::Met => &self.solver,
            Answer::Least => &self.least_solver,
            Answer::Within => &self.within_solver,
        };
        let mut dq = Joints::zeros();
        for i in 0..n {
            dq[i] = solver.x()[i] * dt;
        }
        let active_pairs = solver.active().iter().filter(|&&c| self.is_pair(c)).count();
        let (command, clamped_limits) = s.limits.clamp_step(s.q, &dq, dt);
        let clamped = clamped_limits || solver.active().iter().any(|&c| !self.is_pair(c));
        let blocked_now = active_pairs > 0
            && match (task, wanted) {
                (Some(v), _) => {
                    self.progress(s, n, &dq, &v) < p.blocked_progress
                        && v.xy().norm() >= p.blocked_min_speed_mm_s
                }
                (None, Some(r)) => {
                    let r2 = r.norm_squared();
                    r2 > 1e-12 && (dq / dt).dot(&r) / r2 < p.blocked_progress
                }
                _ => false,
            };
        MethodOutput {
            command,
            clamped,
            lambda,
            blocked_now,
            active_pairs,
            pairs: self.pairs.len(),
            relaxed,
            escaping: self.guard.escaping(),
        }
    }

    /// Whether constraint `c` of the problem last solved is a pair's.
    fn is_pair(&self, c: usize) -> bool {
        pairs::is_pair_key(self.problem.key(c))
    }

    /// Fraction of the asked task velocity `v` (scaled, per second) that the step
    /// `dq` (per tick) makes.
    fn progress(&self, s: &Step<'_>, n: usize, dq: &Joints, v: &Pose) -> f64 {
        let scale = s.dls.attitude_scale_mm;
        let mut done = Pose::zeros();
        for r in 0..3 {
            let w = if r == 2 { scale } else { 1.0 };
            done[r] = w * (0..n).map(|i| s.jacobian[(r, i)] * dq[i]).sum::<f64>() / s.dt;
        }
        let want = Pose::new(v.x, v.y, v.z * scale);
        let w2 = want.norm_squared();
        if w2 <= 0.0 { 1.0 } else { done.dot(&want) / w2 }
    }

    /// `G = Js^T Js + lambda I`, `a = -Js^T (W dx / dt)`; returns `lambda` and the
    /// task velocity `dx / dt`.
    fn task_cost(&mut self, s: &Step<'_>, n: usize, dx: &Pose) -> (f64, Pose) {
        let scale = s.dls.attitude_scale_mm;
        let mut js = *s.jacobian;
        for c in 0..MAX_JOINTS {
            js[(2, c)] *= scale;
        }
        let (lambda, _) = dls::damping(&js, s.dls);
        let v = dx / s.dt;
        let vs = Pose::new(v.x, v.y, v.z * scale);
        let pr = &mut self.problem;
        // n <= MAX_JOINTS < MAX_VARS (checked by the caller).
        let _ = pr.reset(n);
        for i in 0..n {
            for k in i..n {
                let g: f64 = (0..3).map(|r| js[(r, i)] * js[(r, k)]).sum();
                pr.add_g(i, k, g + if i == k { lambda } else { 0.0 });
            }
            pr.add_a(i, -(0..3).map(|r| js[(r, i)] * vs[r]).sum::<f64>());
        }
        self.add_wishes(s, n, 1.0);
        (lambda, v)
    }

    /// `k (home - q)` within the speed limits.
    fn home_reference(&self, s: &Step<'_>, n: usize, home: &Joints) -> Joints {
        let mut r = Joints::zeros();
        for i in 0..n {
            let vmax = s.limits.max_velocity[i];
            r[i] = (self.params.return_gain * (home[i] - s.q[i])).clamp(-vmax, vmax);
        }
        r
    }

    /// `G = I`, `a = -r`: the joint velocity `r` (rad/s), plus the wishes (scaled to
    /// this cost's unit weight per joint).
    fn joint_cost(&mut self, s: &Step<'_>, n: usize, r: &Joints) {
        let pr = &mut self.problem;
        let _ = pr.reset(n);
        for i in 0..n {
            pr.add_g(i, i, 1.0);
            pr.add_a(i, -r[i]);
        }
        // A joint's weight here is 1 per (rad/s)^2; the task's lever arms are a few
        // hundred mm, so a pair's wish in mm/s is weighed per (100 mm)^2.
        self.add_wishes(s, n, 1e-4);
    }

    /// The soft wishes, added to the cost with weights scaled by `scale`: each pair
    /// within the comfort distance asks its link to move away along its normal, at
    /// up to `comfort_speed_mm_s` (a rank-one term on `n^T J_p qd`); each joint
    /// within `limit_band_rad` of a limit asks to move away from it. Both weights
    /// fall to 0 at the edge of their band, so the cost is continuous.
    fn add_wishes(&mut self, s: &Step<'_>, n: usize, scale: f64) {
        let p = self.params;
        let band = (p.comfort_mm - p.stop_distance_mm).max(1e-9);
        for pair in self.pairs.as_slice() {
            let f = ((p.comfort_mm - pair.distance_mm) / band).clamp(0.0, 1.0);
            let r2: f64 = pair.row[..n].iter().map(|v| v * v).sum();
            if f <= 0.0 || r2 <= 1e-12 {
                continue;
            }
            // w (row . qd - v)^2, both in mm/s: G += w row row^T, a -= w v row.
            let w = scale * p.comfort_weight * f;
            let v = p.comfort_speed_mm_s * f;
            for i in 0..n {
                for k in i..n {
                    self.problem.add_g(i, k, w * pair.row[i] * pair.row[k]);
                }
                self.problem.add_a(i, -w * v * pair.row[i]);
            }
        }
        for g in self.gaps.iter() {
            // w |J_e qd - v|^2: G += w J_e^T J_e, a -= w J_e^T v.
            let w = scale * g.weight;
            let jv =
                |i: usize| g.jacobian[(0, i)] * g.velocity.x + g.jacobian[(1, i)] * g.velocity.y;
            for i in 0..n {
                for k in i..n {
                    let jj = g.jacobian[(0, i)] * g.jacobian[(0, k)]
                        + g.jacobian[(1, i)] * g.jacobian[(1, k)];
                    self.problem.add_g(i, k, w * jj);
                }
                self.problem.add_a(i, -w * jv(i));
            }
        }
        if let Some(v) = self.guard.escape_velocity(s.q[0], s.limits.max_velocity[0]) {
            // w (qd_1 - v)^2: the escape of link 1 (base_guard).
            let w = scale * p.base_escape_weight;
            self.problem.add_g(0, 0, w);
            self.problem.add_a(0, -w * v);
        }
        if p.limit_band_rad > 0.0 {
            for i in 0..n {
                let near = |d: f64| ((p.limit_band_rad - d) / p.limit_band_rad).clamp(0.0, 1.0);
                let (lo, hi) = (
                    near(s.q[i] - s.limits.min[i]),
                    near(s.limits.max[i] - s.q[i]),
                );
                let f = lo.max(hi);
                if f > 0.0 {
                    let w = scale * p.limit_weight * f;
                    let v = p.limit_speed_rad_s * (lo - hi);
                    self.problem.add_g(i, i, w);
                    self.problem.add_a(i, -w * v);
                }
            }
        }
    }

    /// Joint boxes, then the pairs, relaxed as `relax` says.
    fn push_constraints(&mut self, s: &Step<'_>, n: usize, relax: Relax) {
        let width = if matches!(relax, Relax::Slack { .. }) {
            n + 1
        } else {
            n
        };
        let m = self.params.joint_margin_rad;
        let mut row = [0.0; MAX_VARS];
        for i in 0..n {
            let vmax = s.limits.max_velocity[i];
            let lo = ((s.limits.min[i] + m - s.q[i]) / s.dt).clamp(-vmax, vmax);
            let hi = ((s.limits.max[i] - m - s.q[i]) / s.dt).clamp(-vmax, vmax);
            row[..width].fill(0.0);
            row[i] = 1.0;
            let _ = self.problem.push(&row[..width], lo, box_key(i));
            row[i] = -1.0;
            let _ = self.problem.push(&row[..width], -hi, box_key(i) + 1);
        }
        for (k, pair) in self.pairs.as_slice().iter().enumerate() {
            if pair.distance_mm >= self.params.influence_mm {
                continue;
            }
            row[..width].fill(0.0);
            row[..n].copy_from_slice(&pair.row[..n]);
            // The slack and the give are along the row's unit normal (rad/s), the
            // unit the solver works in: every pair gives the same joint speed.
            let norm = pair.row_norm;
            let bound = match relax {
                Relax::No => pair.bound,
                Relax::Slack { fixed, sigma } if fixed & (1 << k) != 0 => {
                    pair.bound - norm * (sigma * (1.0 + 1e-6) + 1e-9)
                }
                Relax::Slack { .. } => {
                    row[n] = norm;
                    pair.bound
                }
                // Each pair gives only what it gives at the least-give solution
                // `x` (at most sigma), and a hair more for the solver's tolerances.
                Relax::AsAt { x, sigma } => {
                    let at: f64 = (0..n).map(|i| pair.row[i] * x[i]).sum();
                    pair.bound.min(at) - norm * (sigma * 1e-6 + 1e-9)
                }
            };
            let _ = self.problem.push(&row[..width], bound, pair.key);
        }
        if width > n {
            row[..width].fill(0.0);
            row[n] = 1.0;
            let _ = self.problem.push(&row[..width], 0.0, SLACK_KEY);
        }
    }

    /// Poses `min give^2 + LEAST_MOTION_WEIGHT |qd|^2` over `(qd, give)` (variable
    /// `n` is the give), the pairs in `fixed` given `sigma` instead.
    fn least_give_problem(&mut self, s: &Step<'_>, n: usize, fixed: u64, sigma: f64) -> Option<()> {
        self.problem.reset(n + 1).ok()?;
        for i in 0..n {
            self.problem.add_g(i, i, LEAST_MOTION_WEIGHT);
        }
        self.problem.add_g(n, n, 1.0);
        self.push_constraints(s, n, Relax::Slack { fixed, sigma });
        Some(())
    }

    /// When the pairs cannot all be met, lexicographically: first the least common
    /// give `sigma` (rad/s along each pair's unit row) that the joint limits allow,
    /// whatever the task; then the least give of the pairs that did not set it;
    /// then the task within each pair's give. `None` when neither
    /// solves (then the caller holds).
    fn relaxed(&mut self, s: &Step<'_>, n: usize) -> Option<Answer> {
        let mut g = [[0.0; MAX_VARS]; MAX_VARS];
        let mut a = [0.0; MAX_VARS];
        for i in 0..n {
            for k in 0..n {
                g[i][k] = self.problem.g(i, k);
            }
            a[i] = self.problem.a(i);
        }
        // 1. min sigma^2 + LEAST_MOTION_WEIGHT |qd|^2 over (qd, sigma).
        self.least_give_problem(s, n, 0, 0.0)?;
        self.least_solver.solve(&self.problem).ok()?;
        let sigma = self.least_solver.x()[n].max(0.0);
        let mut x = [0.0; MAX_JOINTS];
        x[..n].copy_from_slice(&self.least_solver.x()[..n]);
        // 1b. The pairs that set sigma keep it; the others get a second,
        // least common give of their own. Without this round a pair that the joints
        // could meet gave as much as the pinched one (sigma along its row, the more
        // the longer its lever), and the task used it: suite-4-0197, a distal link
        // 37.7 mm into an obstacle while a proximal one was pinched.
        // A pair sets sigma by its share of it: stationarity in sigma is
        // sigma = sum of multiplier * |row| over the active pairs. (A pair active
        // only because the least motion meets it exactly has a share of the order
        // of LEAST_MOTION_WEIGHT.)
        let mut fixed = 0u64;
        let solver = &self.least_solver;
        for (&c, &u) in solver.active().iter().zip(solver.multipliers()) {
            let key = self.problem.key(c);
            let pairs = self.pairs.as_slice();
            if let Some(k) = pairs.iter().position(|p| p.key == key)
                && u * pairs[k].row_norm >= SETS_GIVE_SHARE * sigma
            {
                fixed |= 1 << k;
            }
        }
        let mut give = sigma;
        if fixed != 0 {
            self.least_give_problem(s, n, fixed, sigma)?;
            if self.spread_solver.solve(&self.problem).is_ok() {
                x[..n].copy_from_slice(&self.spread_solver.x()[..n]);
                give = give.max(self.spread_solver.x()[n]);
            }
        }
        // 2. The task with each pair given what it gives at that solution (no more
        // than sigma, nothing when it is met there), and a hair more so the
        // solver's tolerances do not find the least give infeasible.
        self.problem.reset(n).ok()?;
        for i in 0..n {
            for k in i..n {
                self.problem.add_g(i, k, g[i][k]);
            }
            self.problem.add_a(i, a[i]);
        }
        self.push_constraints(s, n, Relax::AsAt { x, sigma: give });
        match self.within_solver.solve(&self.problem) {
            Ok(_) => Some(Answer::Within),
            Err(_) => Some(Answer::Least),
        }
    }
}

/// Weight of the joint speed (per (rad/s)^2) against the give (per (rad/s)^2) when
/// the least give is sought: small, so the give found is the least to within it,
/// and positive, so the problem is strictly convex.
const LEAST_MOTION_WEIGHT: f64 = 1e-6;

/// A pair whose multiplier gives at least this share of the least give sets it
/// (and keeps it); the others get a give of their own.
const SETS_GIVE_SHARE: f64 = 0.01;

/// How the pairs' constraints are relaxed.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Relax {
    /// Not at all.
    No,
    /// By a common slack, variable `n`, along each row's unit normal (rad/s), but
    /// the pairs in `fixed` (bit `k`: the tick's pair `k`) by `sigma`, rad/s.
    Slack {
        /// The pairs whose give is fixed.
        fixed: u64,
        /// Their give, rad/s.
        sigma: f64,
    },
    /// Each pair to what it is at the joint velocity `x` (rad/s) if that is less,
    /// and by a hair (relative to the least give `sigma`, rad/s) more.
    AsAt {
        /// The least-give solution's joint velocity, rad/s.
        x: [f64; MAX_JOINTS],
        /// The least give, rad/s.
        sigma: f64,
    },
}

/// Which solve's answer a step takes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Answer {
    /// Every constraint met.
    Met,
    /// The least give (the task within it did not solve).
    Least,
    /// The task within the least give.
    Within,
}

/// The joint velocity towards `target` at `speed` rad/s for the joint that moves
/// most (slower for the last bit: at most what reaches it in 0.2 s), within the
/// speed limits.
fn follow_reference(s: &Step<'_>, n: usize, target: &Joints, speed: f64) -> Joints {
    let d = target - s.q;
    let far = d.abs().max();
    let mut r = Joints::zeros();
    if far <= 0.0 {
        return r;
    }
    let scale = (speed / far).min(1.0 / 0.2);
    for i in 0..n {
        let vmax = s.limits.max_velocity[i];
        r[i] = (d[i] * scale).clamp(-vmax, vmax);
    }
    r
}

/// Holding `q` within the limits.
fn hold_command(s: &Step<'_>) -> Joints {
    s.limits.clamp_step(s.q, &Joints::zeros(), 0.0).0
}
