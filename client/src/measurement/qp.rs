//! `qp`: our dense Goldfarb-Idnani solver (`core::qp::Solver`, warm-started from
//! the previous problem's active set as in the tick) against Clarabel (a
//! general-purpose interior-point QP solver, built and solved per problem: it has
//! no warm start for a constraint set that changes every tick) on the same problems.
//!
//! The problems are the constrained method's, from the closed loop of the `tick`
//! section's scene ([`super::tick::TickScene`]: the paper arm, the circling goal,
//! the turning spiral of obstacles) at 4 and 32 obstacles: each tick the method
//! (`Constrained::track`, default parameters) steps towards the goal with a
//! proportional law (gain [`GAIN`]) and its command is fed back; the QP it built is
//! timed with both solvers as it comes, one call each, between two
//! `CLOCK_MONOTONIC` reads (ours with a solver of its own, warm from the previous
//! tick's problem). Problems Clarabel finds infeasible (a relaxed tick whose
//! second stage did not solve) are skipped and counted; so are problems where our
//! solution is infeasible or worse than Clarabel's by more than [`AGREE`].

use clarabel::solver::{DefaultSettingsBuilder, IPSolver, SolverStatus};
use hdrhistogram::Histogram;
use pursuit_core::arm::ArmModel;
use pursuit_core::avoid::constrained::{Constrained, ConstrainedParams};
use pursuit_core::avoid::{AvoidParams, Step};
use pursuit_core::dls::DlsParams;
use pursuit_core::qp::{Problem, Solver, reference};
use pursuit_core::types::*;
use pursuit_rt::clock::monotonic_ns;

use super::stats::{self, Summary};
use super::tick::{DT, TickScene, limits};

/// Gain of the proportional law that drives the scene, 1/s.
pub const GAIN: f64 = 5.0;
/// How much higher than Clarabel's our objective may be, relative to its size,
/// and still count as agreement. (The solutions themselves differ by up to 1e-3
/// rad/s where a speed limit is active: Clarabel, at its default tolerances, stops
/// just inside it, ours is on it.)
pub const AGREE: f64 = 1e-6;

/// One case: the solvers on the problems of a scene with `obstacles` obstacles.
#[derive(Debug, Clone)]
pub struct QpCase {
    /// Obstacles in the scene.
    pub obstacles: usize,
    /// Ours, ns.
    pub ours: Summary,
    /// Clarabel, ns.
    pub clarabel: Summary,
    /// Problems timed.
    pub problems: usize,
    /// Mean number of constraints per problem.
    pub mean_constraints: f64,
    /// Problems skipped (Clarabel: infeasible, or ours failed).
    pub skipped: usize,
    /// Problems where ours is infeasible or its objective exceeds Clarabel's by more
    /// than [`AGREE`].
    pub disagree: usize,
}

impl QpCase {
    /// `ours / clarabel`, p50.
    pub fn vs_clarabel(&self) -> f64 {
        stats::ratio(self.ours.p50, self.clarabel.p50)
    }

    /// `ours / clarabel`, p99.
    pub fn vs_clarabel_p99(&self) -> f64 {
        stats::ratio(self.ours.p99, self.clarabel.p99)
    }
}

/// Times both solvers on the problems of `ticks` ticks at 4 and 32 obstacles.
pub fn run(ticks: usize) -> [QpCase; 2] {
    [4, MAX_OBSTACLES].map(|n| case(n, ticks))
}

/// Runs the scene with `obstacles` for `ticks` ticks and times both solvers on
/// each tick's problem as it comes (kept one at a time: a problem is 12 KiB).
fn case(obstacles: usize, ticks: usize) -> QpCase {
    let model = ArmModel::paper();
    let lim = limits();
    let dls = DlsParams::default();
    let avoid = AvoidParams::default();
    let mut method = Constrained::new(ConstrainedParams::default());
    let mut scene = TickScene::new(obstacles);
    let (mut ours_h, mut clarabel_h): (Histogram<u64>, Histogram<u64>) =
        (stats::histogram(), stats::histogram());
    let mut solver = Solver::default();
    let (mut skipped, mut disagree, mut constraints) = (0, 0, 0usize);
    for _ in 0..ticks {
        let (q, goal, obs, _) = scene.next_inputs();
        let frames = model.frames(&q);
        let jacobian = model.jacobian(&frames);
        let pose = model.pose(&q);
        let mut dx = (goal.pose - pose) * (GAIN * DT) + goal.velocity * DT;
        dx.z = wrap_angle(goal.pose.z - pose.z) * GAIN * DT + goal.velocity.z * DT;
        let step = Step {
            model: &model,
            frames: &frames,
            jacobian: &jacobian,
            q: &q,
            limits: &lim,
            dls: &dls,
            avoid: &avoid,
            obstacles: obs,
            dt: DT,
        };
        let command = method.track(&step, dx).command;
        scene.apply(command);
        let p = method.problem();
        constraints += p.constraints();
        let t0 = monotonic_ns();
        let ours = solver.solve(std::hint::black_box(p));
        let t1 = monotonic_ns();
        let theirs = clarabel(p);
        let t2 = monotonic_ns();
        let (Ok(_), Some(x)) = (ours, theirs) else {
            skipped += 1;
            continue;
        };
        stats::record(&mut ours_h, t1 - t0);
        stats::record(&mut clarabel_h, t2 - t1);
        if !as_good(p, solver.x(), &x) {
            disagree += 1;
        }
    }
    QpCase {
        obstacles,
        ours: Summary::of(&ours_h),
        clarabel: Summary::of(&clarabel_h),
        problems: ticks - skipped,
        mean_constraints: constraints as f64 / ticks.max(1) as f64,
        skipped,
        disagree,
    }
}

/// Whether `ours` meets every constraint of `p` and its objective is no worse than
/// that of `theirs` (within [`AGREE`]).
fn as_good(p: &Problem, ours: &[f64], theirs: &[f64]) -> bool {
    let n = p.vars();
    let objective = |x: &[f64]| {
        let mut f = 0.0;
        for i in 0..n {
            f += p.a(i) * x[i];
            for k in 0..n {
                f += 0.5 * x[i] * p.g(i, k) * x[k];
            }
        }
        f
    };
    let feasible = (0..p.constraints()).all(|i| {
        let (c, b) = p.constraint(i);
        c.iter().zip(ours).map(|(c, x)| c * x).sum::<f64>() >= b - 1e-9
    });
    let (fo, ft) = (objective(ours), objective(theirs));
    feasible && fo <= ft + AGREE * ft.abs().max(1.0)
}

/// Clarabel's solution of `p` (`c^T x >= b` as `-c^T x + s = -b`, `s >= 0`), built
/// from scratch; `None` unless it solves.
pub fn clarabel(p: &Problem) -> Option<Vec<f64>> {
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .ok()?;
    let mut s = reference::clarabel(p, settings).ok()?;
    s.solve();
    matches!(
        s.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    )
    .then(|| s.solution.x.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_solvers_agree_on_the_scene_problems_and_are_timed() {
        let [four, many] = run(300);
        for c in [&four, &many] {
            assert!(c.problems > 250, "{c:?}");
            assert_eq!(c.disagree, 0, "{c:?}");
            assert!(c.ours.count > 0 && c.clarabel.count > 0);
            assert!(c.ours.p50 > 0.0 && c.ours.p50 <= c.ours.p99 && c.ours.p99 <= c.ours.max);
        }
        // More obstacles, more pairs: more constraints.
        assert!(
            many.mean_constraints > four.mean_constraints,
            "{four:?} {many:?}"
        );
    }
}
