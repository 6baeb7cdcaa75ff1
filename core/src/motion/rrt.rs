//! RRT-Connect (Kuffner and LaValle, ICRA 2000) in joint space, with fixed storage
//! and a seeded generator: two trees, one from the start and one from the goal,
//! each extension checked against the swept obstacles, until they meet; then the
//! path is shortened by random shortcuts.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::params::MotionParams;
use super::shapes::Shapes;
use crate::arm::{ArmModel, JointLimits};
use crate::types::*;

/// Nodes per tree.
pub const MAX_NODES: usize = 2048;
/// Longest path before shortcutting, configurations.
pub const MAX_RAW_PATH: usize = 2 * MAX_NODES;

#[derive(Debug, Clone)]
struct Tree {
    q: Vec<Joints>,
    parent: Vec<u16>,
}

impl Tree {
    fn with_capacity(n: usize) -> Self {
        Self {
            q: Vec::with_capacity(n),
            parent: Vec::with_capacity(n),
        }
    }

    fn reset(&mut self, root: Joints) {
        self.q.clear();
        self.parent.clear();
        self.q.push(root);
        self.parent.push(0);
    }

    fn nearest(&self, x: &Joints) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, q) in self.q.iter().enumerate() {
            let d = (q - x).norm_squared();
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Step {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

/// The planner's storage; built once (allocates), then reused without allocating.
#[derive(Debug, Clone)]
pub struct Rrt {
    a: Tree,
    b: Tree,
    raw: Vec<Joints>,
}

impl Default for Rrt {
    fn default() -> Self {
        Self {
            a: Tree::with_capacity(MAX_NODES),
            b: Tree::with_capacity(MAX_NODES),
            raw: Vec::with_capacity(MAX_RAW_PATH),
        }
    }
}

/// What one query needs.
pub struct Query<'a> {
    pub arm: &'a ArmModel,
    pub limits: &'a JointLimits,
    pub shapes: &'a Shapes,
    pub params: &'a MotionParams,
}

impl Query<'_> {
    fn n(&self) -> usize {
        self.arm.joints()
    }

    /// Whether the configuration keeps `margin_mm` from every capsule.
    pub fn free(&self, q: &Joints) -> bool {
        self.shapes.clearance_at(self.arm, q) >= self.params.margin_mm
    }

    /// Whether the straight joint-space segment `a b` stays free, checked every
    /// `check_rad` of the largest joint change.
    pub fn edge_free(&self, a: &Joints, b: &Joints) -> bool {
        let d = (b - a).abs().max();
        let steps = (d / self.params.check_rad).ceil().max(1.0) as usize;
        (1..=steps).all(|k| self.free(&(a + (b - a) * (k as f64 / steps as f64))))
    }

    pub fn random(&self, rng: &mut ChaCha8Rng) -> Joints {
        let m = self.params.joint_margin_rad;
        let mut q = Joints::zeros();
        for i in 0..self.n() {
            let (lo, hi) = (self.limits.min[i] + m, self.limits.max[i] - m);
            q[i] = if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            };
        }
        q
    }
}

impl Rrt {
    fn extend(q: &Query<'_>, tree: &mut Tree, target: &Joints) -> Step {
        if tree.q.len() >= MAX_NODES {
            return Step::Trapped;
        }
        let near = tree.nearest(target);
        let from = tree.q[near];
        let dir = target - from;
        let d = dir.abs().max();
        let (to, reached) = if d <= q.params.extend_rad {
            (*target, true)
        } else {
            (from + dir * (q.params.extend_rad / d), false)
        };
        if !q.edge_free(&from, &to) {
            return Step::Trapped;
        }
        tree.q.push(to);
        tree.parent.push(near as u16);
        let i = tree.q.len() - 1;
        if reached {
            Step::Reached(i)
        } else {
            Step::Advanced(i)
        }
    }

    fn connect(q: &Query<'_>, tree: &mut Tree, target: &Joints) -> Step {
        loop {
            match Self::extend(q, tree, target) {
                Step::Advanced(_) => continue,
                s => return s,
            }
        }
    }

    /// A free path from `start` to `goal` (both included), shortened, or `None`.
    /// The result is left in [`Rrt::path`].
    pub fn plan(&mut self, q: &Query<'_>, start: &Joints, goal: &Joints, seed: u64) -> bool {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.raw.clear();
        if q.edge_free(start, goal) {
            self.raw.push(*start);
            self.raw.push(*goal);
            return true;
        }
        self.a.reset(*start);
        self.b.reset(*goal);
        let mut a_is_start = true;
        for _ in 0..q.params.max_iterations {
            let (ta, tb) = (&mut self.a, &mut self.b);
            let x = if rng.random_bool(q.params.goal_bias) {
                tb.q[0]
            } else {
                q.random(&mut rng)
            };
            let new = match Self::extend(q, ta, &x) {
                Step::Trapped => None,
                Step::Advanced(i) | Step::Reached(i) => Some(i),
            };
            if let Some(i) = new {
                let xa = ta.q[i];
                if let Step::Reached(j) = Self::connect(q, tb, &xa) {
                    let (start_tree, si, goal_tree, gi) = if a_is_start {
                        (&self.a, i, &self.b, j)
                    } else {
                        (&self.b, j, &self.a, i)
                    };
                    trace(start_tree, si, &mut self.raw);
                    self.raw.reverse();
                    let mut k = gi;
                    loop {
                        // `gi` is the same configuration as `si`: skip it once.
                        if k != gi {
                            self.raw.push(goal_tree.q[k]);
                        }
                        if k == 0 {
                            break;
                        }
                        k = goal_tree.parent[k] as usize;
                    }
                    self.shortcut(q, &mut rng);
                    return true;
                }
            }
            std::mem::swap(&mut self.a, &mut self.b);
            a_is_start = !a_is_start;
        }
        false
    }

    /// The last path found.
    pub fn path(&self) -> &[Joints] {
        &self.raw
    }

    /// Random shortcuts: joins two configurations of the path directly when the
    /// segment between them is free, dropping those in between.
    fn shortcut(&mut self, q: &Query<'_>, rng: &mut ChaCha8Rng) {
        for _ in 0..q.params.shortcut_tries {
            let n = self.raw.len();
            if n <= 2 {
                return;
            }
            let i = rng.random_range(0..n - 2);
            let j = rng.random_range(i + 2..n);
            if q.edge_free(&self.raw[i], &self.raw[j]) {
                self.raw.drain(i + 1..j);
            }
        }
    }
}

/// Appends the configurations from node `i` up to the root of `t`.
fn trace(t: &Tree, mut i: usize, out: &mut Vec<Joints>) {
    loop {
        out.push(t.q[i]);
        if i == 0 {
            return;
        }
        i = t.parent[i] as usize;
    }
}
