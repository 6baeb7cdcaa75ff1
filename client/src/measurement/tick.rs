//! `tick`: one control tick's compute, ours ([`Tracker::tick`]: virtual controller,
//! DLS, LRCM, null space, contact guard; `TrackerParams::default()`,
//! `ArmModel::paper()`) against the naive tick ([`super::naive::NaiveTracker`]).
//!
//! Both run the same closed loop ([`TickScene`]): the arm starts bent
//! (`q0 = (0.3, 0.3, 0.6, 0.5, 0.5, 0.8)` rad), the goal circles near the
//! end-effector at about 180 mm/s with a swinging attitude, and the obstacles
//! (radius 25 mm) sit on a golden-angle spiral through the workspace that turns
//! slowly about the base, so they sweep through the arm and keep LRCM, the null
//! space and the contact guard busy. Every 2 s of scene time (2000 ticks at 1 kHz)
//! the episode restarts from `q0`. Each tick is timed alone with two
//! `CLOCK_MONOTONIC` reads (vDSO, about 20-30 ns, included in the figures); ours
//! and naive alternate in blocks of 1000 ticks, so both see the same machine.

use hdrhistogram::Histogram;
use pursuit_core::arm::{ArmModel, JointLimits, joints_from};
use pursuit_core::tracker::{Goal, Tracker, TrackerParams};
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

/// The closed-loop scene both tickers run (see the module doc).
#[derive(Debug, Clone)]
pub struct TickScene {
    q0: Joints,
    centre: Point,
    psi0: f64,
    obstacles: Vec<Obstacle>,
    buf: [Obstacle; MAX_OBSTACLES],
    k: usize,
    q: Joints,
}

impl TickScene {
    /// A scene with `obstacles` (0..=[`MAX_OBSTACLES`]) obstacles.
    pub fn new(obstacles: usize) -> Self {
        let arm = ArmModel::paper();
        let q0 = joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).expect("six joints fit");
        let pose = arm.pose(&q0);
        let n = obstacles.min(MAX_OBSTACLES);
        let obstacles = (0..n)
            .map(|j| {
                let r = 200.0 + 650.0 * (j as f64 + 0.5) / n as f64;
                let a = 0.4 + 2.399_963 * j as f64;
                Obstacle::still(Point::new(r * a.cos(), r * a.sin()), OBSTACLE_RADIUS_MM)
            })
            .collect();
        Self {
            q0,
            centre: pose.xy() + Point::new(-80.0, 60.0),
            psi0: pose.z,
            obstacles,
            buf: [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES],
            k: 0,
            q: q0,
        }
    }

    /// Number of obstacles.
    pub fn obstacle_count(&self) -> usize {
        self.obstacles.len()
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
        // The spiral turns about the base at 0.15 rad/s.
        let (s, c) = (0.15 * scene_t).sin_cos();
        for (slot, o) in self.buf.iter_mut().zip(&self.obstacles) {
            let p = o.centre;
            *slot = Obstacle {
                centre: Point::new(c * p.x - s * p.y, s * p.x + c * p.y),
                radius: o.radius,
                velocity: Point::new(-0.15 * (s * p.x + c * p.y), 0.15 * (c * p.x - s * p.y)),
            };
        }
        let n = self.obstacles.len();
        (self.q, goal, &self.buf[..n], restart)
    }

    /// Feeds the command back (the ideal arm reaches it within the tick).
    pub fn apply(&mut self, command: Joints) {
        self.q = command;
    }
}

/// The paper arm's limits as the scene uses them: +-2.9 rad, 2 rad/s.
pub fn limits() -> JointLimits {
    JointLimits::uniform(6, -2.9, 2.9, 2.0).expect("constant limits are valid")
}

/// What the tick section measured.
#[derive(Debug, Clone)]
pub struct TickResult {
    /// Ours at 4, 16, [`MAX_OBSTACLES`] obstacles, ns.
    pub ours: [(usize, Summary); 3],
    /// Naive at 4 obstacles, ns.
    pub naive_4: Summary,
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
/// at 4, interleaved with ours at 4 in blocks of 1000.
pub fn run(ticks: usize) -> TickResult {
    const BLOCK: usize = 1000;
    let mut out = [
        (4, stats::histogram()),
        (16, stats::histogram()),
        (MAX_OBSTACLES, stats::histogram()),
    ];
    let mut naive_h = stats::histogram();
    let mut ours4 = (TickScene::new(4), TickScene::tracker());
    let mut naive4 = (TickScene::new(4), TickScene::naive());
    let blocks = ticks.div_ceil(BLOCK).max(1);
    for _ in 0..blocks {
        time_ours(&mut ours4.0, &mut ours4.1, BLOCK, &mut out[0].1);
        time_naive(&mut naive4.0, &mut naive4.1, BLOCK, &mut naive_h);
    }
    for (n, h) in out.iter_mut().skip(1) {
        let mut scene = TickScene::new(*n);
        let mut tracker = TickScene::tracker();
        time_ours(&mut scene, &mut tracker, blocks * BLOCK, h);
    }
    TickResult {
        ours: out.map(|(n, h)| (n, Summary::of(&h))),
        naive_4: Summary::of(&naive_h),
    }
}

fn time_ours(scene: &mut TickScene, t: &mut Tracker, ticks: usize, h: &mut Histogram<u64>) {
    for _ in 0..ticks {
        let (q, goal, obstacles, restart) = scene.next_inputs();
        if restart {
            t.reset();
        }
        let t0 = monotonic_ns();
        let out = t.tick(&q, &goal, obstacles, DT);
        let t1 = monotonic_ns();
        stats::record(h, t1 - t0);
        scene.apply(std::hint::black_box(out).command);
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
        let r = run(2000);
        for (n, s) in &r.ours {
            assert!(
                s.count >= 2000 && s.p50 > 0.0 && s.p99 >= s.p50,
                "{n}: {s:?}"
            );
        }
        assert!(r.naive_4.count >= 2000);
        assert!(r.vs_naive().is_finite() && r.vs_naive() > 0.0);
    }
}
