//! A guard for link 1 (ours): seeing seconds ahead that an obstacle will trap the
//! link from the base, and turning joint 1 out of the trap while it can.
//!
//! Link 1 only turns about the base, so its whole state is joint 1's angle `q1`.
//! An obstacle (centre `c`, radius `r`) blocks the angles within `delta*` of its
//! bearing, `delta*` where the segment's distance to `c` is `R = r + m`:
//! `asin(R / |c|)` when the nearest point is inside the link
//! (`sqrt(|c|^2 - R^2) <= L1`), else `acos((|c|^2 + L1^2 - R^2) / (2 L1 |c|))`
//! (the link's end). The joint limits, less the method's joint margin, close the
//! rest. An obstacle over the base (`|c| <= R`) blocks no angle in the sweep: no
//! posture of link 1 avoids it, and it is most often a turning obstacle carried
//! straight on. A trap closes when an obstacle crossing near the base sweeps that blocked
//! sector towards a joint limit or another obstacle with link 1 on the wrong side:
//! README "When the way closed" found them sealed 4 to 9 s before the contact,
//! which no per-tick damper sees.
//!
//! The guard carries every obstacle on at its estimated velocity for
//! `base_guard_s` and sweeps a grid of `q1` (bit masks, `GRID_RAD` apart, every
//! `STEP_S`) backwards from the horizon: `V(k) = free(k) & dilate(V(k+1))`, the
//! angles from which joint 1, at its speed, stays clear to the horizon. Two sweeps
//! at once:
//! - the **alarm** sweep, with a wide margin (`base_guard_margin_mm`) and a low
//!   speed (`base_guard_speed_rad_s`): the alarm is up when `q1` is not in its
//!   `V(0)`;
//! - the **escape** sweep, with the stopping distance plus 1 mm and
//!   `base_escape_speed_share` of joint 1's speed limit. From `q1` (in its `V`:
//!   a way is still open), joint 1 is carried forward through it, and the first
//!   step at which it meets the alarm sweep's `V` (a wide way) gives the target:
//!   the middle of the run of the meeting's cells that holds the nearest one, so
//!   that joint 1 has room to lag.
//!
//! While the alarm is up and an escape exists, the cost asks joint 1 to reach the
//! target in the lead time (weight `base_escape_weight`, in the task's units:
//! mm^2, per (rad/s)^2). It is a wish: the dampers stay the guarantee, so a wrong
//! prediction (a circling obstacle carried straight on) costs task progress, not
//! safety. The gap between the two sweeps' parameters is the warning.
//!
//! The escape acts on the first sweep that raises the alarm: the warning is short
//! (README "A guard for link 1"), and waiting for the alarm to hold for 0.25 s
//! brought back the contacts it removed. It holds until the verdicts have been
//! clear for [`RELEASE_S`]: near the edge of the way the alarm flickers.
//!
//! The algorithm never reads a clock: it counts the `dt` it is given. A sweep is
//! spread over ticks (at most `OBSTACLE_STEPS_PER_TICK` obstacle-steps per tick),
//! and its answer holds until the next one. Allocation-free after [`BaseGuard::new`].

use super::ConstrainedParams;
use crate::avoid::Step;
use crate::types::*;

/// Grid step of joint 1, rad.
pub const GRID_RAD: f64 = 0.01;
/// Time step of the sweep, s.
pub const STEP_S: f64 = 0.05;
/// The least time an escape is given to reach its target, s.
pub const ESCAPE_LEAD_S: f64 = 0.5;
/// An escape holds until the verdicts have been clear this long, s: the alarm
/// flickers with the velocity estimates near the edge of the way, and an escape
/// that stopped at each clear verdict moved joint 1 at half its pace.
pub const RELEASE_S: f64 = 0.5;
/// Most grid cells (a joint range of up to 6.39 rad).
const MAX_CELLS: usize = 640;
const WORDS: usize = MAX_CELLS / 64;
/// Most time steps (a horizon of up to 20 s).
pub const MAX_STEPS: usize = 400;
/// Work per tick: time steps times obstacles near the base (each a few trig calls
/// and a mask), so a crowded scene takes more ticks per sweep, not longer ticks.
const OBSTACLE_STEPS_PER_TICK: usize = 48;

type Mask = [u64; WORDS];

/// What the last finished sweep said.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// No sweep yet, or the guard is off.
    Unknown,
    /// Link 1 has a wide way out from where joint 1 is.
    Clear,
    /// The alarm is up and joint 1 should reach `target` (rad) `lead_s` after the
    /// sweep's snapshot.
    Escape {
        /// Target angle of joint 1, rad.
        target: f64,
        /// When, s after the snapshot.
        lead_s: f64,
    },
    /// The alarm is up and no escape is left (the dampers do what they can).
    Sealed,
}

/// The sweep in progress and the last verdict.
#[derive(Debug, Clone)]
pub struct BaseGuard {
    /// Obstacles near the base at the snapshot: centre, velocity (mm, mm/s), radius.
    near: [(Point, Point, f64); MAX_OBSTACLES],
    near_len: usize,
    base: Point,
    l1: f64,
    lo: f64,
    h: f64,
    cells: usize,
    q1_cell: usize,
    steps: usize,
    /// Next time step to sweep (counting down); `None`: no sweep in progress.
    next: Option<usize>,
    alarm_reach: usize,
    escape_reach: usize,
    alarm_margin: f64,
    escape_margin: f64,
    alarm_v: Box<[Mask; MAX_STEPS + 1]>,
    escape_v: Box<[Mask; MAX_STEPS + 1]>,
    /// Seconds since the current sweep's snapshot.
    age_s: f64,
    /// The last verdict.
    verdict: Verdict,
    /// The escape in force (target, rad; lead, s) and the age of its snapshot, s:
    /// it holds through clear verdicts until they have lasted [`RELEASE_S`].
    escape: Option<(f64, f64)>,
    escape_age_s: f64,
    clear_for_s: f64,
    /// Alarms raised (a verdict that turned from clear or unknown to an alarm).
    alarms: u64,
}

impl Default for BaseGuard {
    fn default() -> Self {
        Self::new()
    }
}

impl BaseGuard {
    /// A guard with no sweep yet.
    pub fn new() -> Self {
        Self {
            near: [(Point::zeros(), Point::zeros(), 0.0); MAX_OBSTACLES],
            near_len: 0,
            base: Point::zeros(),
            l1: 0.0,
            lo: 0.0,
            h: GRID_RAD,
            cells: 0,
            q1_cell: 0,
            steps: 0,
            next: None,
            alarm_reach: 1,
            escape_reach: 1,
            alarm_margin: 0.0,
            escape_margin: 0.0,
            alarm_v: Box::new([[0; WORDS]; MAX_STEPS + 1]),
            escape_v: Box::new([[0; WORDS]; MAX_STEPS + 1]),
            age_s: 0.0,
            verdict: Verdict::Unknown,
            escape: None,
            escape_age_s: 0.0,
            clear_for_s: 0.0,
            alarms: 0,
        }
    }

    /// The last verdict.
    pub fn verdict(&self) -> Verdict {
        self.verdict
    }

    /// Alarms raised so far.
    pub fn alarms(&self) -> u64 {
        self.alarms
    }

    /// Whether an escape is in force (the method's wish turns joint 1 this tick).
    pub fn escaping(&self) -> bool {
        self.escape.is_some()
    }

    /// Obstacles near the base (whose straight-on path over the horizon comes
    /// within link 1's reach, margins included) at the snapshot of the sweep in
    /// progress or last finished: the ones the sweep carries.
    pub fn near_obstacles(&self) -> usize {
        self.near_len
    }

    /// One tick of the guard: ages the verdict by `s.dt`, starts a sweep from the
    /// tick's state if none is in progress, and sweeps a tick's share of it.
    pub fn advance(&mut self, s: &Step<'_>, p: &ConstrainedParams) {
        if p.base_guard_s.is_nan() || p.base_guard_s <= 0.0 || s.limits.n == 0 {
            self.verdict = Verdict::Unknown;
            self.escape = None;
            self.next = None;
            return;
        }
        self.age_s += s.dt;
        self.escape_age_s += s.dt;
        if self.next.is_none() && !self.begin(s, p) {
            self.verdict = Verdict::Unknown;
            return;
        }
        let per_step = self.near_len.max(1);
        let mut budget = (OBSTACLE_STEPS_PER_TICK / per_step).max(1);
        while budget > 0 {
            let Some(k) = self.next else { break };
            self.sweep_step(k);
            budget -= 1;
            self.next = k.checked_sub(1);
            if self.next.is_none() {
                self.finish();
            }
        }
    }

    /// The joint-1 velocity (rad/s) the escape asks for at joint angle `q1`, if an
    /// escape is in force; at most `max_speed` either way.
    pub fn escape_velocity(&self, q1: f64, max_speed: f64) -> Option<f64> {
        let (target, lead_s) = self.escape?;
        let left = (lead_s - self.escape_age_s).max(0.1);
        Some(((target - q1) / left).clamp(-max_speed, max_speed))
    }

    /// Snapshots the tick's state for a new sweep; `false` when the arm cannot be
    /// swept (no link 1, a degenerate joint range).
    fn begin(&mut self, s: &Step<'_>, p: &ConstrainedParams) -> bool {
        let (b, tip) = s.frames.link(1);
        let l1 = (tip - b).norm();
        let m = p.joint_margin_rad;
        let (lo, hi) = (s.limits.min[0] + m, s.limits.max[0] - m);
        if !(l1 > 0.0 && hi > lo && l1.is_finite()) {
            return false;
        }
        let cells = (((hi - lo) / GRID_RAD).ceil() as usize + 1).min(MAX_CELLS);
        let steps = ((p.base_guard_s / STEP_S).ceil() as usize).clamp(1, MAX_STEPS);
        self.base = b;
        self.l1 = l1;
        self.lo = lo;
        self.h = (hi - lo) / (cells - 1) as f64;
        self.cells = cells;
        self.q1_cell = self.cell_of(s.q[0]);
        self.steps = steps;
        let vmax = s.limits.max_velocity[0];
        let reach = |w: f64| ((w * STEP_S / self.h).floor() as usize).max(1);
        self.alarm_reach = reach(p.base_guard_speed_rad_s.min(vmax));
        self.escape_reach = reach(p.base_escape_speed_share * vmax);
        self.alarm_margin = p.base_guard_margin_mm;
        self.escape_margin = p.stop_distance_mm + 1.0;
        let horizon = steps as f64 * STEP_S;
        let margin = self.alarm_margin.max(self.escape_margin);
        self.near_len = 0;
        for o in s.obstacles {
            let c = o.centre - b;
            // Closest approach to the base of the straight-on path over the horizon.
            let v2 = o.velocity.norm_squared();
            let t = if v2 > 0.0 {
                (-c.dot(&o.velocity) / v2).clamp(0.0, horizon)
            } else {
                0.0
            };
            let closest = (c + o.velocity * t).norm();
            if closest - o.radius - margin <= l1 && self.near_len < MAX_OBSTACLES {
                self.near[self.near_len] = (c, o.velocity, o.radius);
                self.near_len += 1;
            }
        }
        self.age_s = 0.0;
        self.next = Some(steps);
        true
    }

    /// The grid cell nearest joint angle `q1`.
    fn cell_of(&self, q1: f64) -> usize {
        (((q1 - self.lo) / self.h).round().max(0.0) as usize).min(self.cells - 1)
    }

    /// One time step `k` of both backward sweeps.
    fn sweep_step(&mut self, k: usize) {
        let t = k as f64 * STEP_S;
        let alarm_free = self.free(t, self.alarm_margin);
        let escape_free = self.free(t, self.escape_margin);
        if k == self.steps {
            self.alarm_v[k] = alarm_free;
            self.escape_v[k] = escape_free;
        } else {
            let a = dilate(&self.alarm_v[k + 1], self.alarm_reach);
            let e = dilate(&self.escape_v[k + 1], self.escape_reach);
            self.alarm_v[k] = and(&alarm_free, &a);
            self.escape_v[k] = and(&escape_free, &e);
        }
    }

    /// The cells where link 1 is `margin` mm clear of every near obstacle at `t` s
    /// after the snapshot (the obstacles carried straight on).
    fn free(&self, t: f64, margin: f64) -> Mask {
        let mut mask = ones(self.cells);
        for &(c0, v, r) in &self.near[..self.near_len] {
            let c = c0 + v * t;
            let d = c.norm();
            let big_r = r + margin;
            if d - big_r > self.l1 {
                continue;
            }
            if d <= big_r {
                // Over the base: no angle of link 1 is clear, so no motion of joint
                // 1 helps, and counting it would empty every way before it. Such an
                // instant is a straight-on carry of an obstacle that turns (the
                // suite draws none that truly cross the base): skip it and guard
                // the instants the link can do something about. Emptying the mask
                // here sealed suite-1-0095 from 0.8 s, where the recorded run had a
                // way until 3.8 s.
                continue;
            }
            let along = (d * d - big_r * big_r).sqrt();
            let half = if along <= self.l1 {
                (big_r / d).asin()
            } else {
                ((d * d + self.l1 * self.l1 - big_r * big_r) / (2.0 * self.l1 * d))
                    .clamp(-1.0, 1.0)
                    .acos()
            };
            let bearing = c.y.atan2(c.x);
            for turn in [-std::f64::consts::TAU, 0.0, std::f64::consts::TAU] {
                let (from, to) = (bearing + turn - half, bearing + turn + half);
                let i0 = ((from - self.lo) / self.h).ceil();
                let i1 = ((to - self.lo) / self.h).floor();
                if i1 < 0.0 || i0 > (self.cells - 1) as f64 || i1 < i0 {
                    continue;
                }
                clear_range(
                    &mut mask,
                    i0.max(0.0) as usize,
                    (i1 as usize).min(self.cells - 1),
                );
            }
        }
        mask
    }

    /// The verdict of the sweep just finished.
    fn finish(&mut self) {
        let was_alarm = matches!(self.verdict, Verdict::Escape { .. } | Verdict::Sealed);
        let q = self.q1_cell;
        self.verdict = if bit(&self.alarm_v[0], q) {
            Verdict::Clear
        } else {
            self.escape_from(q)
        };
        let is_alarm = matches!(self.verdict, Verdict::Escape { .. } | Verdict::Sealed);
        if is_alarm && !was_alarm {
            self.alarms += 1;
        }
        match self.verdict {
            Verdict::Escape { target, lead_s } => {
                self.escape = Some((target, lead_s));
                self.escape_age_s = self.age_s;
                self.clear_for_s = 0.0;
            }
            Verdict::Clear => {
                self.clear_for_s += self.age_s;
                if self.clear_for_s >= RELEASE_S {
                    self.escape = None;
                }
            }
            Verdict::Sealed | Verdict::Unknown => {
                self.escape = None;
                self.clear_for_s = 0.0;
            }
        }
    }
}

impl BaseGuard {
    /// From cell `q` (not in the alarm sweep's way): the earliest step at which
    /// the cells joint 1 can reach at the escape's speed, keeping the escape's
    /// clearance, meet the alarm sweep's way; the nearest such cell is the target.
    fn escape_from(&self, q: usize) -> Verdict {
        let mut w = [0u64; WORDS];
        set_bit(&mut w, q);
        w = and(&w, &self.escape_v[0]);
        for k in 1..=self.steps {
            if w.iter().all(|&x| x == 0) {
                break;
            }
            w = and(&dilate(&w, self.escape_reach), &self.escape_v[k]);
            let meet = and(&w, &self.alarm_v[k]);
            if let Some(c) = nearest(&meet, q, self.cells) {
                // The middle of the wide way's run that the nearest cell is in:
                // its edges move with the obstacles (or are a joint limit), and
                // its middle is where joint 1 has room to lag. (Aiming 0.3 rad
                // inside the nearest edge instead brought back the contacts of
                // fast_obstacles-1-0039 and -0134.)
                let (a, b) = run_around(&self.alarm_v[k], c, self.cells);
                let c = (a + b) / 2;
                return Verdict::Escape {
                    target: self.lo + self.h * c as f64,
                    lead_s: (k as f64 * STEP_S).max(ESCAPE_LEAD_S),
                };
            }
        }
        Verdict::Sealed
    }
}

/// The first `n` bits set.
fn ones(n: usize) -> Mask {
    let mut m = [0u64; WORDS];
    for (w, word) in m.iter_mut().enumerate() {
        let lo = w * 64;
        if n >= lo + 64 {
            *word = u64::MAX;
        } else if n > lo {
            *word = (1u64 << (n - lo)) - 1;
        }
    }
    m
}

fn bit(m: &Mask, i: usize) -> bool {
    m[i / 64] >> (i % 64) & 1 == 1
}

fn set_bit(m: &mut Mask, i: usize) {
    m[i / 64] |= 1 << (i % 64);
}

/// Clears bits `from..=to`, a word at a time.
fn clear_range(m: &mut Mask, from: usize, to: usize) {
    for w in from / 64..=to / 64 {
        let lo = if w == from / 64 { from % 64 } else { 0 };
        let hi = if w == to / 64 { to % 64 } else { 63 };
        // Bits lo..=hi of the word.
        let bits = (u64::MAX >> (63 - hi)) & (u64::MAX << lo);
        m[w] &= !bits;
    }
}

fn and(a: &Mask, b: &Mask) -> Mask {
    let mut m = [0u64; WORDS];
    for w in 0..WORDS {
        m[w] = a[w] & b[w];
    }
    m
}

/// Every cell within `reach` cells of a set one (bits past the grid stay clear
/// because the free masks they are combined with are clear there). By doubling:
/// a mask that covers `r` cells either side, or-ed with itself shifted `k` both
/// ways, covers `r + k` with no gap when `k <= r + 1` (not `2r + 1`: at the ends
/// of the mask the cover is cut off on one side).
fn dilate(a: &Mask, reach: usize) -> Mask {
    let mut m = *a;
    let mut r = 0;
    while r < reach {
        let k = (reach - r).min(r + 1).min(63);
        m = or_shifted(&m, k);
        r += k;
    }
    m
}

/// `m | m << k | m >> k` across words, `1 <= k <= 63`.
fn or_shifted(m: &Mask, k: usize) -> Mask {
    let mut out = *m;
    for w in 0..WORDS {
        out[w] |= m[w] << k | m[w] >> k;
        if w > 0 {
            out[w] |= m[w - 1] >> (64 - k);
        }
        if w + 1 < WORDS {
            out[w] |= m[w + 1] << (64 - k);
        }
    }
    out
}

/// The first and last cells of the run of set cells that holds cell `c` (set).
fn run_around(m: &Mask, c: usize, cells: usize) -> (usize, usize) {
    let (mut a, mut b) = (c, c);
    while a > 0 && bit(m, a - 1) {
        a -= 1;
    }
    while b + 1 < cells && bit(m, b + 1) {
        b += 1;
    }
    (a, b)
}

/// The set cell nearest `from`, if any.
fn nearest(m: &Mask, from: usize, cells: usize) -> Option<usize> {
    (0..cells).find_map(|d| {
        if from >= d && bit(m, from - d) {
            Some(from - d)
        } else if from + d < cells && bit(m, from + d) {
            Some(from + d)
        } else {
            None
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{ArmModel, JointLimits, joints_from};
    use crate::avoid::AvoidParams;
    use crate::dls::DlsParams;

    /// fast_obstacles-1-0090's arm: link 1 is 170 mm.
    fn arm() -> (ArmModel, JointLimits) {
        (
            ArmModel::new(&[170.271, 284.201, 188.851, 292.457]).expect("arm"),
            JointLimits::uniform(4, -2.9, 2.9, 2.0).expect("limits"),
        )
    }

    /// `f` of a 1 ms tick's step of that arm with joint 1 at `q1` among `obstacles`.
    fn with_step<R>(q1: f64, obstacles: &[Obstacle], f: impl FnOnce(&Step<'_>) -> R) -> R {
        let (model, limits) = arm();
        let q = joints_from(&[q1, -0.72, 0.393, 0.2]).expect("joints");
        let frames = model.frames(&q);
        let j = model.jacobian(&frames);
        let (dls, avoid) = (DlsParams::default(), AvoidParams::default());
        f(&Step {
            model: &model,
            frames: &frames,
            jacobian: &j,
            q: &q,
            limits: &limits,
            dls: &dls,
            avoid: &avoid,
            obstacles,
            dt: 0.001,
        })
    }

    /// The verdict of one whole sweep from joint 1 at `q1` among `obstacles`.
    fn verdict(q1: f64, obstacles: &[Obstacle], p: &ConstrainedParams) -> Verdict {
        with_step(q1, obstacles, |s| {
            let mut g = BaseGuard::new();
            for _ in 0..10_000 {
                g.advance(s, p);
                if g.verdict() != Verdict::Unknown {
                    return g.verdict();
                }
            }
            panic!("no verdict in 10 000 ticks");
        })
    }

    /// Obstacle B of fast_obstacles-1-0090 `t` s into the scene: it crosses 40 mm
    /// from the base, turning about it counter-clockwise.
    fn b_at(t: f64) -> Obstacle {
        let v = Point::new(-25.952, -24.775);
        Obstacle {
            centre: Point::new(302.238, 344.352) + v * t,
            radius: 15.629,
            velocity: v,
        }
    }

    #[test]
    fn the_way_out_of_a_crossing_is_behind_it_while_it_is_far() {
        let p = ConstrainedParams::default();
        // Link 1 at 1.47 rad is ahead of B (bearing 0.86 rad at 5 s) in B's sense
        // of turn: B will sweep it into joint 1's upper limit once it is within
        // link 1's reach (from about 7.4 s). At 5 s the slow way behind B is gone
        // (0.6 rad in 2.4 s), a fast one is left: the escape goes behind B.
        match verdict(1.47, &[b_at(5.0)], &p) {
            Verdict::Escape { target, lead_s } => {
                assert!(target < 0.8, "target {target}");
                assert!(lead_s >= ESCAPE_LEAD_S, "lead {lead_s}");
            }
            v => panic!("expected an escape, got {v:?}"),
        }
        // At 2 s there is time to get behind B slowly: no alarm.
        assert_eq!(verdict(1.47, &[b_at(2.0)], &p), Verdict::Clear);
        // Behind B already: no alarm.
        assert_eq!(verdict(0.0, &[b_at(5.0)], &p), Verdict::Clear);
        // At 9 s B is within reach and link 1 is in front of it: too late.
        assert_eq!(verdict(1.47, &[b_at(9.0)], &p), Verdict::Sealed);
    }

    /// Joint 1's step of the constrained method's hold at `q1`, after a second of
    /// ticks from the same state (long enough for sweeps to finish).
    fn hold_step(q1: f64, p: ConstrainedParams) -> f64 {
        with_step(q1, &[b_at(5.0)], |s| {
            let mut c = super::super::Constrained::new(p);
            let mut out = c.hold(s, s.q);
            for _ in 0..1000 {
                out = c.hold(s, s.q);
            }
            assert!(c.base_guard().alarms() <= 1);
            out.command[0] - q1
        })
    }

    #[test]
    fn while_holding_the_escape_turns_joint_1_behind_the_obstacle() {
        let on = hold_step(1.47, ConstrainedParams::default());
        let off = hold_step(
            1.47,
            ConstrainedParams {
                base_guard_s: 0.0,
                ..Default::default()
            },
        );
        // At 1 kHz, a step of -1 mrad is -1 rad/s: well on the way behind B.
        assert!(on < -0.5e-3, "with the guard, joint 1 stepped {on} rad");
        // Without it the hold stays (a hair from the other wishes, under 0.1 rad/s).
        assert!(off.abs() < 1e-4, "without it, joint 1 stepped {off} rad");
    }

    /// An obstacle that, carried straight on, crosses over the base `8 - t` s
    /// from now, coming up from below (bearing -pi/2) and leaving upwards.
    fn over_the_base(t: f64) -> Obstacle {
        Obstacle {
            centre: Point::new(0.0, -400.0 + 50.0 * t),
            radius: 20.0,
            velocity: Point::new(0.0, 50.0),
        }
    }

    #[test]
    fn an_obstacle_carried_over_the_base_does_not_seal_every_way() {
        let p = ConstrainedParams::default();
        // Joint 1 at 0 is beside the crossing: clear before it and after it. When
        // the instants over the base blocked every angle, this was Sealed.
        assert_eq!(verdict(0.0, &[over_the_base(0.0)], &p), Verdict::Clear);
        // Where it comes from, the guard still sees it: 100 mm out it blocks
        // 0.31 rad either side of -pi/2 at the alarm's margin (0.26 at the
        // escape's), so at -1.28 the alarm is up, and the escape turns joint 1
        // towards 0, the side it is on.
        match verdict(-1.28, &[over_the_base(6.0)], &p) {
            Verdict::Escape { target, .. } => assert!(target > -0.9, "target {target}"),
            v => panic!("expected an escape, got {v:?}"),
        }
    }

    #[test]
    fn an_obstacle_that_never_comes_near_the_base_raises_no_alarm() {
        let p = ConstrainedParams::default();
        let far = Obstacle {
            centre: Point::new(600.0, 0.0),
            radius: 40.0,
            velocity: Point::new(0.0, 30.0),
        };
        for q1 in [-2.8, -1.0, 0.0, 1.0, 2.8] {
            assert_eq!(verdict(q1, &[far], &p), Verdict::Clear, "q1 {q1}");
        }
        assert_eq!(verdict(0.5, &[], &p), Verdict::Clear);
    }

    #[test]
    fn the_guard_is_off_at_a_zero_horizon() {
        let p = ConstrainedParams {
            base_guard_s: 0.0,
            ..Default::default()
        };
        let mut g = BaseGuard::new();
        with_step(1.47, &[b_at(5.0)], |s| {
            for _ in 0..1000 {
                g.advance(s, &p);
            }
        });
        assert_eq!(g.verdict(), Verdict::Unknown);
        assert_eq!(g.escape_velocity(1.47, 2.0), None);
        assert_eq!(g.alarms(), 0);
    }

    #[test]
    fn the_escape_asks_joint_1_towards_its_target_within_its_speed() {
        let mut g = BaseGuard::new();
        g.escape = Some((0.5, 1.0));
        g.escape_age_s = 0.5;
        // 1 rad to go in the 0.5 s left: 2 rad/s, capped at 1.5.
        assert_eq!(g.escape_velocity(1.5, 1.5), Some(-1.5));
        assert!((g.escape_velocity(0.6, 1.5).expect("escape") + 0.2).abs() < 1e-12);
        // Late: the time left is at least 0.1 s, so the ask stays finite.
        g.escape_age_s = 5.0;
        assert!((g.escape_velocity(0.4, 1.5).expect("escape") - 1.0).abs() < 1e-12);
    }

    #[test]
    fn dilation_reaches_across_words_and_stops_at_reach() {
        let mut m = [0u64; WORDS];
        set_bit(&mut m, 63);
        let d = dilate(&m, 2);
        let set: Vec<usize> = (0..MAX_CELLS).filter(|&i| bit(&d, i)).collect();
        assert_eq!(set, vec![61, 62, 63, 64, 65]);
        // Doubling reaches exactly as far as single steps would, across words.
        let mut sparse = [0u64; WORDS];
        for i in [0, 63, 64, 200, 300, 639] {
            set_bit(&mut sparse, i);
        }
        for reach in 0..20 {
            let mut single = sparse;
            for _ in 0..reach {
                single = or_shifted(&single, 1);
            }
            assert_eq!(dilate(&sparse, reach), single, "reach {reach}");
        }
        let mut r = ones(200);
        clear_range(&mut r, 10, 150);
        let left: Vec<usize> = (0..200).filter(|&i| bit(&r, i)).collect();
        let want: Vec<usize> = (0..10).chain(151..200).collect();
        assert_eq!(left, want, "a range across words");
        let mut one = ones(200);
        clear_range(&mut one, 64, 64);
        assert!(!bit(&one, 64) && bit(&one, 63) && bit(&one, 65));
        assert_eq!(run_around(&r, 160, 200), (151, 199));
        assert_eq!(nearest(&r, 100, 200), Some(151));
        assert_eq!(nearest(&[0; WORDS], 100, 200), None);
    }

    proptest::proptest! {
        /// A target is always a joint angle inside the range less the margin, and
        /// a clear verdict needs no motion.
        #[test]
        fn a_target_is_inside_the_joint_range(
            q1 in -2.85f64..2.85,
            x in -400.0f64..400.0, y in -400.0f64..400.0,
            vx in -40.0f64..40.0, vy in -40.0f64..40.0,
            r in 10.0f64..60.0,
        ) {
            let p = ConstrainedParams::default();
            let o = Obstacle { centre: Point::new(x, y), radius: r, velocity: Point::new(vx, vy) };
            match verdict(q1, &[o], &p) {
                Verdict::Escape { target, lead_s } => {
                    proptest::prop_assert!((-2.88 - 1e-9..=2.88 + 1e-9).contains(&target));
                    proptest::prop_assert!(lead_s > 0.0 && lead_s <= p.base_guard_s + 1e-9);
                }
                Verdict::Clear | Verdict::Sealed => {}
                Verdict::Unknown => proptest::prop_assert!(false, "no verdict"),
            }
        }
    }
}
