//! `tick`: one control tick's compute, ours ([`Tracker::tick`]: virtual controller,
//! DLS, LRCM, null space, contact guard; `TrackerParams::default()`,
//! `ArmModel::paper()`) against the naive tick ([`super::naive::NaiveTracker`]);
//! and the constrained tick, the one `pursuit run`, `simulate` and `suite` run by
//! default, against issue 10's budget (p99 under 20 us at 4 obstacles, under 100 us
//! at 32).
//!
//! **The paper's method** (ours vs naive): both run the same closed loop
//! ([`TickScene::new`]): the arm starts bent
//! (`q0 = (0.3, 0.3, 0.6, 0.5, 0.5, 0.8)` rad), the goal circles near the
//! end-effector at about 180 mm/s with a swinging attitude, and the obstacles
//! (radius 25 mm) sit on a golden-angle spiral through the workspace that turns
//! slowly about the base, so they sweep through the arm and keep LRCM, the null
//! space and the contact guard busy. Every 2 s of scene time (2000 ticks at 1 kHz)
//! the episode restarts from `q0`. Each tick is timed alone with two
//! `CLOCK_MONOTONIC` reads (vDSO, about 20-30 ns, included in the figures); ours
//! and naive alternate in blocks of 1000 ticks, so both see the same machine.
//!
//! **The constrained tick** ([`TickScene::constrained`]): the tracker the default
//! scenario (fig12) gives, built by the calls `pursuit run` makes
//! (`scenarios::load`, `Scenario::sim_config`): the constrained method with the
//! default `ConstrainedParams`, the link-1 guard (`base_guard`, 10 s horizon)
//! included. Its scene is [`TickScene::near_base`]: the same arm, goal and
//! episodes, but an eighth of the obstacles (at least one: 1 of 4, 2 of 16, 4 of
//! 32) cross near the base instead of sitting on the spiral (the rest stay on it).
//! The spiral alone would leave the guard idle: it starts 200 mm out (210 mm for
//! its innermost obstacle at 32) and turns, so each obstacle's velocity is at right
//! angles to its bearing and the guard, which carries obstacles straight on, sees
//! none come within link 1's reach (150 mm, plus the obstacle's radius and the
//! guard's 10 mm margin): its sweep then carries no obstacle. A crossing passes
//! 110 to 170 mm from the base on a straight line at 150 mm/s, the same in every
//! episode, the first one right over link 1 at `q0` one second in, so each episode
//! link 1 has an obstacle coming at it that the guard sees seconds ahead, and the
//! damper constraints of links 1 and 2 take hold; the crossings start more than the
//! influence distance (60 mm) clear of the arm. In that scene a pair's constraint
//! is active at the solution on a large share of the ticks, the guard's sweep
//! carries a near obstacle on most ticks and raises about one alarm per episode,
//! and some ticks cannot meet every pair and take the relaxed solve (three QPs; a
//! few at 4 obstacles, more at 16 and 32): each bench run prints these counts
//! (`meta.tick.constrained`; the same on every machine, the ticks read no clock),
//! and `the_spiral_keeps_off_the_base_and_the_crossings_do_not` asserts them
//! (pair active on more than a tenth of the ticks, the guard carrying a near obstacle on
//! more than half, at least one alarm; none on the spiral). The constrained
//! tick at 4 obstacles is timed in the same blocks as ours and naive; at 16 and 32
//! each case runs alone, after the paper's.

use anyhow::{Context, Result, ensure};
use hdrhistogram::Histogram;
use pursuit_core::arm::{ArmModel, JointLimits, joints_from};
use pursuit_core::avoid::{Avoider, Method};
use pursuit_core::tracker::{Goal, TickOutput, Tracker, TrackerParams};
use pursuit_core::types::*;
use pursuit_rt::clock::monotonic_ns;

use super::naive::NaiveTracker;
use super::stats::{self, Summary};

/// Control period of the scene, s (the daemon's 1 kHz).
pub const DT: f64 = 0.001;
/// Ticks per episode before the arm restarts from `q0`.
pub const EPISODE_TICKS: usize = 2000;
/// Obstacle radius, mm.
pub const OBSTACLE_RADIUS_MM: f64 = 25.0;
/// Speed of the obstacles that cross near the base ([`TickScene::near_base`]), mm/s.
pub const CROSSING_SPEED_MM_S: f64 = 150.0;
/// Issue 10's budget for the constrained tick: p99 under 20 us at 4 obstacles and
/// under 100 us at [`MAX_OBSTACLES`] (32), ns.
pub const ISSUE10_P99_NS: [(usize, f64); 2] = [(4, 20_000.0), (MAX_OBSTACLES, 100_000.0)];

/// An obstacle of [`TickScene::near_base`] that crosses the base's neighbourhood on
/// a straight line once an episode.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    /// Its nearest point to the base, mm.
    closest: Point,
    /// Its velocity, mm/s.
    velocity: Point,
    /// When, in the episode, it is at `closest`, s.
    at_s: f64,
}

/// The closed-loop scene both tickers run (see the module doc).
#[derive(Debug, Clone)]
pub struct TickScene {
    q0: Joints,
    centre: Point,
    psi0: f64,
    obstacles: Vec<Obstacle>,
    crossings: Vec<Crossing>,
    buf: [Obstacle; MAX_OBSTACLES],
    k: usize,
    q: Joints,
}

impl TickScene {
    /// A scene with `obstacles` (0..=[`MAX_OBSTACLES`]) obstacles, all on the
    /// turning spiral (the paper method's row).
    pub fn new(obstacles: usize) -> Self {
        Self::with(spiral(obstacles.min(MAX_OBSTACLES)), Vec::new())
    }

    /// A scene with `obstacles` (0..=[`MAX_OBSTACLES`]) obstacles of which an eighth
    /// (at least one) cross near the base and the rest are on the turning spiral
    /// (the constrained row; see the module doc). Crossing `i` of `k` passes
    /// `110 + 60 (i + 0.5) / k` mm from the base (link 1 is 150 mm long), on the
    /// tangent at bearing `0.3 + 2.4 i` rad (the first one right over link 1 at
    /// `q0`), at [`CROSSING_SPEED_MM_S`], alternately anticlockwise and clockwise,
    /// at its nearest `0.7 + 0.6 (i + 0.5) / k` s into each episode.
    pub fn near_base(obstacles: usize) -> Self {
        let n = obstacles.min(MAX_OBSTACLES);
        let k = if n == 0 { 0 } else { (n / 8).max(1) };
        let crossings = (0..k)
            .map(|i| {
                let f = (i as f64 + 0.5) / k as f64;
                let m = 110.0 + 60.0 * f;
                let b = 0.3 + 2.399_963 * i as f64;
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                Crossing {
                    closest: Point::new(m * b.cos(), m * b.sin()),
                    velocity: Point::new(-b.sin(), b.cos()) * (sign * CROSSING_SPEED_MM_S),
                    at_s: 0.7 + 0.6 * f,
                }
            })
            .collect();
        Self::with(spiral(n - k), crossings)
    }

    fn with(obstacles: Vec<Obstacle>, crossings: Vec<Crossing>) -> Self {
        let arm = ArmModel::paper();
        let q0 = joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("six joints fit");
        let pose = arm.pose(&q0);
        Self {
            q0,
            centre: pose.xy() + Point::new(-80.0, 60.0),
            psi0: pose.z,
            obstacles,
            crossings,
            buf: [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES],
            k: 0,
            q: q0,
        }
    }

    /// Number of obstacles.
    pub fn obstacle_count(&self) -> usize {
        self.crossings.len() + self.obstacles.len()
    }

    /// Number of obstacles that cross near the base ([`Self::near_base`]).
    pub fn crossing_count(&self) -> usize {
        self.crossings.len()
    }

    /// A tracker for this scene (ours).
    pub fn tracker() -> Tracker {
        Tracker::new(
            ArmModel::paper(),
            ArmModel::paper(),
            limits(),
            TrackerParams::default(),
        )
    }

    /// The tracker `pursuit run`, `pursuit simulate` and `pursuitd` build from the
    /// default scenario ([`crate::scenarios::DEFAULT`], fig12), by the same calls
    /// (`scenarios::load`, `Scenario::sim_config`): the virtual controller with
    /// Table 5, LRCM shaping and the constrained method with the default
    /// `ConstrainedParams` (the link-1 guard on, `base_guard_s` = 10). Refused if
    /// that scenario's arm or limits are no longer the scene's.
    pub fn constrained() -> Result<Tracker> {
        let s = crate::scenarios::load(crate::scenarios::DEFAULT, &[])?;
        let cfg = s
            .sim_config(DT)
            .with_context(|| format!("scenario {}", s.name))?;
        ensure!(
            cfg.true_arm == ArmModel::paper()
                && cfg.model_arm == cfg.true_arm
                && cfg.limits == limits(),
            "scenario {}: its arm is no longer the tick scene's (the paper arm, +-2.9 rad, 2 rad/s)",
            s.name
        );
        ensure!(
            matches!(cfg.pipeline.tracker.method, Method::Constrained(_)),
            "scenario {}: its method is {}, not the constrained one",
            s.name,
            cfg.pipeline.tracker.method.name()
        );
        Ok(Tracker::new(
            cfg.true_arm,
            cfg.model_arm,
            cfg.limits,
            cfg.pipeline.tracker,
        ))
    }

    /// The naive tracker for this scene.
    pub fn naive() -> NaiveTracker {
        NaiveTracker::new(ArmModel::paper(), limits(), TrackerParams::default())
    }

    /// The inputs of the next tick: joints, goal, obstacles (`restart` is true at
    /// the first tick of an episode: reset the tracker's law then).
    pub fn next_inputs(&mut self) -> (Joints, Goal, &[Obstacle], bool) {
        let restart = self.k % EPISODE_TICKS == 0;
        if restart {
            self.q = self.q0;
        }
        let t = (self.k % EPISODE_TICKS) as f64 * DT;
        let scene_t = self.k as f64 * DT;
        self.k += 1;
        let (w, r) = (1.5, 120.0);
        let goal = Goal {
            pose: Pose::new(
                self.centre.x + r * (w * t).cos(),
                self.centre.y + r * (w * t).sin(),
                self.psi0 + 0.3 * (0.8 * t).sin(),
            ),
            velocity: Pose::new(
                -r * w * (w * t).sin(),
                r * w * (w * t).cos(),
                0.24 * (0.8 * t).cos(),
            ),
        };
        // The crossings first, each on its line, the same every episode.
        let m = self.crossings.len();
        for (slot, x) in self.buf.iter_mut().zip(&self.crossings) {
            *slot = Obstacle {
                centre: x.closest + x.velocity * (t - x.at_s),
                radius: OBSTACLE_RADIUS_MM,
                velocity: x.velocity,
            };
        }
        // The spiral turns about the base at 0.15 rad/s.
        let (s, c) = (0.15 * scene_t).sin_cos();
        for (slot, o) in self.buf[m..].iter_mut().zip(&self.obstacles) {
            let p = o.centre;
            *slot = Obstacle {
                centre: Point::new(c * p.x - s * p.y, s * p.x + c * p.y),
                radius: o.radius,
                velocity: Point::new(-0.15 * (s * p.x + c * p.y), 0.15 * (c * p.x - s * p.y)),
            };
        }
        let n = m + self.obstacles.len();
        (self.q, goal, &self.buf[..n], restart)
    }

    /// Feeds the command back (the ideal arm reaches it within the tick).
    pub fn apply(&mut self, command: Joints) {
        self.q = command;
    }
}

/// `n` still obstacles on a golden-angle spiral from 200 to 850 mm.
fn spiral(n: usize) -> Vec<Obstacle> {
    (0..n)
        .map(|j| {
            let r = 200.0 + 650.0 * (j as f64 + 0.5) / n as f64;
            let a = 0.4 + 2.399_963 * j as f64;
            Obstacle::still(Point::new(r * a.cos(), r * a.sin()), OBSTACLE_RADIUS_MM)
        })
        .collect()
}

/// The paper arm's limits as the scene uses them: +-2.9 rad, 2 rad/s.
pub fn limits() -> JointLimits {
    JointLimits::uniform(6, -2.9, 2.9, 2.0).expect("constant limits are valid")
}

/// What the constrained method did in the ticks of one case (read from each tick's
/// output and the link-1 guard after the second clock read: not timed).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Activity {
    /// Ticks.
    pub ticks: usize,
    /// Ticks with a link-obstacle pair constrained (a link within the influence
    /// distance of an obstacle).
    pub paired: usize,
    /// Ticks with a pair's constraint active at the solution.
    pub active: usize,
    /// Ticks whose pairs could not all be met (the relaxed solve).
    pub relaxed: usize,
    /// Ticks the constraints held the end-effector back (`blocked_now`).
    pub blocked: usize,
    /// Ticks whose link-1 guard sweep carried at least one obstacle near the base.
    pub guard_near: usize,
    /// Alarms the guard raised (joint 1 without a wide way out).
    pub guard_alarms: u64,
}

impl Activity {
    /// Counts one tick: `out` is its output, `t` the tracker after it.
    pub fn record(&mut self, t: &Tracker, out: &TickOutput) {
        let m = &out.method;
        self.ticks += 1;
        self.paired += usize::from(m.pairs > 0);
        self.active += usize::from(m.active_pairs > 0);
        self.relaxed += usize::from(m.relaxed);
        self.blocked += usize::from(m.blocked_now);
        if let Avoider::Constrained(c) = t.avoider() {
            self.guard_near += usize::from(c.base_guard().near_obstacles() > 0);
            self.guard_alarms = c.base_guard().alarms();
        }
    }
}

/// The constrained tick ([`TickScene::constrained`]) on [`TickScene::near_base`].
#[derive(Debug, Clone)]
pub struct ConstrainedCase {
    /// Obstacles in the scene.
    pub obstacles: usize,
    /// Of which cross near the base.
    pub crossings: usize,
    /// Tick compute, ns.
    pub tick: Summary,
    /// What the method did in those ticks.
    pub activity: Activity,
}

impl ConstrainedCase {
    /// Issue 10's p99 budget at this many obstacles, ns (at 4 and 32).
    pub fn budget_p99_ns(&self) -> Option<f64> {
        ISSUE10_P99_NS
            .iter()
            .find(|(n, _)| *n == self.obstacles)
            .map(|&(_, b)| b)
    }

    /// Whether the measured p99 is within issue 10's budget (at 4 and 32).
    pub fn budget_met(&self) -> Option<bool> {
        self.budget_p99_ns().map(|b| self.tick.p99 < b)
    }

    /// `issue 10: p99 < 20 us: met`, or `... missed (p99 23.4 us)`; empty where
    /// the issue sets no budget.
    pub fn verdict(&self) -> String {
        match (self.budget_p99_ns(), self.budget_met()) {
            (Some(b), Some(true)) => format!("issue 10: p99 < {:.0} us: met", b / 1e3),
            (Some(b), Some(false)) => format!(
                "issue 10: p99 < {:.0} us: missed (p99 {:.1} us)",
                b / 1e3,
                self.tick.p99 / 1e3
            ),
            _ => String::new(),
        }
    }
}

/// What the tick section measured.
#[derive(Debug, Clone)]
pub struct TickResult {
    /// Ours at 4, 16, [`MAX_OBSTACLES`] obstacles, ns.
    pub ours: [(usize, Summary); 3],
    /// Naive at 4 obstacles, ns.
    pub naive_4: Summary,
    /// The constrained tick at 4, 16, [`MAX_OBSTACLES`] obstacles.
    pub constrained: [ConstrainedCase; 3],
}

impl TickResult {
    /// `ours / naive` at 4 obstacles, p50.
    pub fn vs_naive(&self) -> f64 {
        stats::ratio(self.ours[0].1.p50, self.naive_4.p50)
    }

    /// `ours / naive` at 4 obstacles, p99.
    pub fn vs_naive_p99(&self) -> f64 {
        stats::ratio(self.ours[0].1.p99, self.naive_4.p99)
    }
}

/// Times `ticks` ticks of ours at 4, 16 and [`MAX_OBSTACLES`] (32) obstacles, and of the naive tick
/// at 4, interleaved with ours at 4 in blocks of 1000; and as many of the constrained
/// tick on the near-base scene at 4 (in the same blocks), 16 and 32.
pub fn run(ticks: usize) -> Result<TickResult> {
    const BLOCK: usize = 1000;
    let mut out = [
        (4, stats::histogram()),
        (16, stats::histogram()),
        (MAX_OBSTACLES, stats::histogram()),
    ];
    let mut naive_h = stats::histogram();
    let mut ours4 = (TickScene::new(4), TickScene::tracker());
    let mut naive4 = (TickScene::new(4), TickScene::naive());
    let mut cons = [4, 16, MAX_OBSTACLES].map(|n| (n, stats::histogram(), Activity::default()));
    let mut cons4 = (TickScene::near_base(4), TickScene::constrained()?);
    let blocks = ticks.div_ceil(BLOCK).max(1);
    for _ in 0..blocks {
        time_ours(&mut ours4.0, &mut ours4.1, BLOCK, &mut out[0].1, |_, _| {});
        time_naive(&mut naive4.0, &mut naive4.1, BLOCK, &mut naive_h);
        let (_, h, a) = &mut cons[0];
        time_ours(&mut cons4.0, &mut cons4.1, BLOCK, h, |t, o| a.record(t, o));
    }
    for (n, h) in out.iter_mut().skip(1) {
        let mut scene = TickScene::new(*n);
        let mut tracker = TickScene::tracker();
        time_ours(&mut scene, &mut tracker, blocks * BLOCK, h, |_, _| {});
    }
    for (n, h, a) in cons.iter_mut().skip(1) {
        let mut scene = TickScene::near_base(*n);
        let mut tracker = TickScene::constrained()?;
        time_ours(&mut scene, &mut tracker, blocks * BLOCK, h, |t, o| {
            a.record(t, o)
        });
    }
    Ok(TickResult {
        ours: out.map(|(n, h)| (n, Summary::of(&h))),
        naive_4: Summary::of(&naive_h),
        constrained: cons.map(|(n, h, activity)| ConstrainedCase {
            obstacles: n,
            crossings: TickScene::near_base(n).crossing_count(),
            tick: Summary::of(&h),
            activity,
        }),
    })
}

/// Times `ticks` ticks of `t` on `scene`; `seen` reads each output after the
/// second clock read.
fn time_ours(
    scene: &mut TickScene,
    t: &mut Tracker,
    ticks: usize,
    h: &mut Histogram<u64>,
    mut seen: impl FnMut(&Tracker, &TickOutput),
) {
    for _ in 0..ticks {
        let (q, goal, obstacles, restart) = scene.next_inputs();
        if restart {
            t.reset();
        }
        let t0 = monotonic_ns();
        let out = t.tick(&q, &goal, obstacles, DT);
        let t1 = monotonic_ns();
        stats::record(h, t1 - t0);
        let out = std::hint::black_box(out);
        seen(t, &out);
        scene.apply(out.command);
    }
}

fn time_naive(scene: &mut TickScene, t: &mut NaiveTracker, ticks: usize, h: &mut Histogram<u64>) {
    for _ in 0..ticks {
        let (q, goal, obstacles, restart) = scene.next_inputs();
        if restart {
            t.reset();
        }
        let t0 = monotonic_ns();
        let command = t.tick(&q, &goal, obstacles, DT);
        let t1 = monotonic_ns();
        stats::record(h, t1 - t0);
        scene.apply(std::hint::black_box(command));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_core::avoid::{AvoidParams, nullspace};
    use pursuit_core::geometry::segment_point_distance;

    fn max_diff(a: &Joints, b: &Joints) -> f64 {
        (a - b).amax()
    }

    #[test]
    fn naive_tick_gives_the_same_step_as_ours() {
        let arm = ArmModel::paper();
        let mut exercised_null_space = false;
        let mut moved = 0;
        for n in [0, 4, 16, MAX_OBSTACLES] {
            let mut scene = TickScene::new(n);
            let mut ours = TickScene::tracker();
            let mut naive = TickScene::naive();
            // Ours drives the loop; both get the same inputs each tick.
            for _ in 0..3000 {
                let (q, goal, obstacles, restart) = scene.next_inputs();
                if restart {
                    ours.reset();
                    naive.reset();
                }
                let frames = arm.frames(&q);
                let g = nullspace::gradient(&arm, &frames, obstacles, &AvoidParams::default());
                exercised_null_space |= g.norm() > 1e-3;
                let a = ours.tick(&q, &goal, obstacles, DT).command;
                let b = naive.tick(&q, &goal, obstacles, DT);
                assert!(
                    max_diff(&a, &b) < 1e-6,
                    "{n} obstacles: ours {a:?} naive {b:?}"
                );
                if max_diff(&a, &q) > 1e-6 {
                    moved += 1;
                }
                scene.apply(a);
            }
        }
        assert!(exercised_null_space, "no input pushed the null space");
        // Three quarters of the 12 000 ticks move the arm (9950 with the 32-obstacle
        // scene, the most a scene may have since the limit became 32).
        assert!(moved > 9_000, "the arm hardly moved: {moved} ticks");
    }

    #[test]
    fn naive_tick_matches_near_a_singularity() {
        let arm = ArmModel::paper();
        let q = joints_from(&[0.0, 0.0, 0.0, 0.0, 0.0, 1e-4]).expect("joints");
        let p = arm.pose(&q);
        let goal = Goal {
            pose: Pose::new(p.x - 50.0, p.y + 30.0, p.z + 0.2),
            velocity: Pose::zeros(),
        };
        let obstacles = [Obstacle::still(Point::new(300.0, 40.0), 20.0)];
        let mut ours = TickScene::tracker();
        let mut naive = TickScene::naive();
        let a = ours.tick(&q, &goal, &obstacles, DT);
        let b = naive.tick(&q, &goal, &obstacles, DT);
        assert!(
            a.method.lambda > 100.0,
            "not damped: lambda {}",
            a.method.lambda
        );
        assert!(max_diff(&a.command, &b) < 1e-6, "{:?} vs {b:?}", a.command);
        assert!(max_diff(&a.command, &q) > 1e-6, "no step taken");
    }

    #[test]
    fn run_measures_every_case() {
        let r = run(2000).expect("the default scenario loads");
        for (n, s) in &r.ours {
            assert!(
                s.count >= 2000 && s.p50 > 0.0 && s.p99 >= s.p50,
                "{n}: {s:?}"
            );
        }
        assert!(r.naive_4.count >= 2000);
        assert!(r.vs_naive().is_finite() && r.vs_naive() > 0.0);
        let counts: Vec<usize> = r.constrained.iter().map(|c| c.obstacles).collect();
        assert_eq!(counts, [4, 16, MAX_OBSTACLES]);
        for c in &r.constrained {
            let s = &c.tick;
            assert!(
                s.count >= 2000 && s.p50 > 0.0 && s.p99 >= s.p50 && s.max >= s.p99,
                "constrained, {}: {s:?}",
                c.obstacles
            );
            assert!(s.p99.is_finite(), "constrained, {}: {s:?}", c.obstacles);
            assert_eq!(c.activity.ticks as u64, s.count, "every timed tick counted");
            assert!(c.crossings >= 1 && c.crossings < c.obstacles, "{c:?}");
        }
        // A budget (and so a verdict) at 4 and 32 obstacles only.
        let verdicts: Vec<bool> = r
            .constrained
            .iter()
            .map(|c| c.budget_met().is_some() && !c.verdict().is_empty())
            .collect();
        assert_eq!(verdicts, [true, false, true]);
    }

    #[test]
    fn the_constrained_tracker_is_the_default_scenarios() {
        let t = TickScene::constrained().expect("the default scenario loads");
        let Method::Constrained(p) = t.params().method else {
            panic!("not the constrained method: {:?}", t.params().method);
        };
        assert_eq!(p, pursuit_core::avoid::ConstrainedParams::default());
        assert!(p.base_guard_s > 0.0, "the link-1 guard is on");
        assert_ne!(t.params().method, TrackerParams::default().method);
        assert!(matches!(t.avoider(), Avoider::Constrained(_)));
    }

    /// `ticks` ticks of the constrained tracker on `scene`, untimed.
    fn activity(mut scene: TickScene, ticks: usize) -> Activity {
        let mut t = TickScene::constrained().expect("the default scenario loads");
        let mut a = Activity::default();
        for _ in 0..ticks {
            let (q, goal, obstacles, restart) = scene.next_inputs();
            if restart {
                t.reset();
            }
            let out = t.tick(&q, &goal, obstacles, DT);
            a.record(&t, &out);
            scene.apply(out.command);
        }
        a
    }

    #[test]
    fn the_spiral_keeps_off_the_base_and_the_crossings_do_not() {
        // Two episodes of each scene (the activity is the same on any machine: the
        // ticks read no clock).
        for n in [4, 16, MAX_OBSTACLES] {
            let spiral = activity(TickScene::new(n), 2 * EPISODE_TICKS);
            assert_eq!(
                spiral.guard_near, 0,
                "{n}: the spiral (200 mm out, turning) never comes near the base: {spiral:?}"
            );
            let a = activity(TickScene::near_base(n), 2 * EPISODE_TICKS);
            assert!(
                a.guard_near > a.ticks / 2,
                "{n}: the guard's sweep carries a crossing on most ticks: {a:?}"
            );
            assert!(a.guard_alarms >= 1, "{n}: the guard raised no alarm: {a:?}");
            assert!(
                a.active > a.ticks / 10,
                "{n}: a pair's constraint is active on few ticks: {a:?}"
            );
            assert!(a.blocked > 0, "{n}: never blocked: {a:?}");
        }
    }

    #[test]
    fn crossings_start_clear_of_the_arm_and_pass_within_link_1s_reach() {
        let arm = ArmModel::paper();
        let (_, l1_tip) = arm.frames(&Joints::zeros()).link(1);
        let l1 = l1_tip.norm();
        let influence = pursuit_core::avoid::ConstrainedParams::default().influence_mm;
        for n in [4, 16, MAX_OBSTACLES] {
            let mut scene = TickScene::near_base(n);
            let k = scene.crossing_count();
            assert!(k >= 1 && scene.obstacle_count() == n, "{n}: {k} crossings");
            let (q, _, first, _) = scene.next_inputs();
            let starts: Vec<Obstacle> = first[..k].to_vec();
            let frames = arm.frames(&q);
            for o in &starts {
                for l in 1..=arm.joints() {
                    let (a, b) = frames.link(l);
                    let d = segment_point_distance(a, b, o.centre) - o.radius;
                    assert!(d > influence, "{n}: link {l} {d:.1} mm from {o:?} at t = 0");
                }
            }
            // Over the episode each one passes within link 1's reach of the base.
            let mut nearest = vec![f64::MAX; k];
            for _ in 1..EPISODE_TICKS {
                let (_, _, obstacles, restart) = scene.next_inputs();
                assert!(!restart);
                for (m, o) in nearest.iter_mut().zip(obstacles) {
                    *m = m.min(o.centre.norm() - o.radius);
                }
            }
            for (i, m) in nearest.iter().enumerate() {
                assert!(*m < l1, "{n}: crossing {i} at best {m:.1} mm from the base");
            }
        }
    }
}
