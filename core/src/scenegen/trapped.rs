//! Whether link 1 can stay clear at all: the exclusion [`super::Exclusion::BaseLinkTrapped`].
//!
//! Link 1 turns about the fixed base and nothing else moves it: its whole state is
//! joint 1's angle. So whether *some* motion keeps it clear of every obstacle for the
//! whole scene is a question in one dimension, answered exactly (up to the grid's
//! tolerance) by a sweep over time. An obstacle that circles the base inside link 1's
//! reach, or that drives link 1 into a joint limit, makes every motion of every
//! controller touch it; such a scene says nothing about a controller and is drawn
//! again. The rest of the arm is not looked at: a scene this check passes may still
//! have no clear motion for the whole arm, so it is a necessary condition only.
//!
//! **Sound for exclusion.** The grid over-approximates the clear motions, so a scene
//! is excluded only when no continuous motion exists:
//! - a cell `(t_k, theta_i)` is free when link 1 at `theta_i` is clearer than
//!   `-L_1 h / 2` (`h` the grid step): a clear angle within `h / 2` of `theta_i`
//!   moves no point of the link by more than that;
//! - from one sample to the next, joint 1 may move by its speed limit times the time
//!   step, plus one grid step for the rounding at both ends (so the check lets it
//!   move up to 0.5 rad/s faster than it can: 2.5 rad/s at the usual 2);
//! - the obstacles are looked at only at the samples (between them a motion could
//!   only be harder);
//! - joint 1 may use its whole range, to the limits (the controller keeps a margin).

use crate::geometry::segment_point_distance;
use crate::scenario::Scenario;
use crate::types::Point;

/// Grid step of joint 1's angle, rad (0.75 mm at the end of a 150 mm link 1).
const ANGLE_STEP_RAD: f64 = 0.01;

/// Time between the samples, s.
const STEP_S: f64 = 0.02;

/// The grid of joint-1 angles over a scene's time, and which cells are clear.
struct Grid<'a> {
    s: &'a Scenario,
    l1: f64,
    lo: f64,
    h: f64,
    cells: usize,
    steps: usize,
    /// Cells joint 1 may move per sample.
    reach: usize,
    tolerance: f64,
    /// The obstacles within link 1's reach at the sample last placed.
    discs: Vec<(Point, f64)>,
    /// Scratch of [`Grid::step`]: for each cell, the nearest set cell at or left of it.
    left: Vec<Option<usize>>,
}

impl<'a> Grid<'a> {
    fn new(s: &'a Scenario) -> Option<Self> {
        let l1 = *s.arm.lengths_mm.first()?;
        let (lo, hi) = (s.arm.joint_min_rad, s.arm.joint_max_rad);
        if !(hi > lo && l1 > 0.0 && s.duration_s >= 0.0) {
            return None;
        }
        let cells = ((hi - lo) / ANGLE_STEP_RAD).ceil() as usize + 1;
        let h = (hi - lo) / (cells - 1) as f64;
        Some(Self {
            s,
            l1,
            lo,
            h,
            cells,
            steps: (s.duration_s / STEP_S).ceil() as usize,
            // A true motion moves at most `w dt`; rounding both ends to the grid
            // adds at most one step.
            reach: (s.arm.max_velocity_rad_s.max(0.0) * STEP_S / h + 1.0).floor() as usize,
            tolerance: l1 * h / 2.0,
            discs: Vec::with_capacity(s.obstacles.len()),
            left: vec![None; cells],
        })
    }

    fn time(&self, k: usize) -> f64 {
        (k as f64 * STEP_S).min(self.s.duration_s)
    }

    /// The sample nearest `t`.
    fn sample(&self, t: f64) -> usize {
        ((t / STEP_S).round().max(0.0) as usize).min(self.steps)
    }

    /// The cell nearest `q`.
    fn cell(&self, q: f64) -> usize {
        (((q - self.lo) / self.h).round().max(0.0) as usize).min(self.cells - 1)
    }

    fn place(&mut self, k: usize) {
        let t = self.time(k);
        let reach = self.l1 + self.tolerance;
        self.discs.clear();
        self.discs.extend(
            self.s
                .obstacles
                .iter()
                .map(|o| (o.motion.position(t), o.radius_mm))
                .filter(|&(c, r)| c.norm() - r <= reach),
        );
    }

    /// Whether link 1 at cell `i` is clear (to the tolerance) at the sample placed.
    fn free(&self, i: usize) -> bool {
        let a = self.lo + self.h * i as f64;
        let tip = Point::new(a.cos(), a.sin()) * self.l1;
        self.discs
            .iter()
            .all(|&(c, r)| segment_point_distance(Point::zeros(), tip, c) - r > -self.tolerance)
    }

    /// `to[i]`: cell `i` is free at sample `k` and within `reach` of a set cell of
    /// `from`. Returns whether any is.
    fn step(&mut self, k: usize, from: &[bool], to: &mut [bool]) -> bool {
        self.place(k);
        let mut nearest = None;
        for (i, l) in self.left.iter_mut().enumerate() {
            if from[i] {
                nearest = Some(i);
            }
            *l = nearest;
        }
        let mut nearest_right = None;
        let mut any = false;
        for i in (0..self.cells).rev() {
            if from[i] {
                nearest_right = Some(i);
            }
            let by_left = self.left[i].is_some_and(|j| i - j <= self.reach);
            let by_right = nearest_right.is_some_and(|j| j - i <= self.reach);
            to[i] = (by_left || by_right) && self.free(i);
            any |= to[i];
        }
        any
    }
}

/// Whether no motion of joint 1, within its limits and speed limit and starting at
/// its initial angle, keeps link 1 clear of every obstacle over the scene. `false`
/// when the scene has no link (nothing to trap). About 10 ms for 16 obstacles.
pub fn base_link_trapped(s: &Scenario) -> bool {
    let (Some(mut g), Some(&q0)) = (Grid::new(s), s.arm.initial_rad.first()) else {
        return false;
    };
    let mut now = vec![false; g.cells];
    let mut next = vec![false; g.cells];
    g.place(0);
    let start = g.cell(q0);
    if !g.free(start) {
        return true;
    }
    now[start] = true;
    for k in 1..=g.steps {
        if !g.step(k, &now, &mut next) {
            return true;
        }
        std::mem::swap(&mut now, &mut next);
    }
    false
}

/// For a run's joint-1 angles `q1` (time, s; angle, rad; in time order), the last
/// time before `before` at which some motion of joint 1 from where it was could
/// still keep link 1 clear to the end of the scene (with the tolerances of
/// [`base_link_trapped`]). None when there was none: the run began trapped. After
/// it, link 1 could not avoid a contact, whatever the controller did.
pub fn base_link_clear_way_until(s: &Scenario, q1: &[(f64, f64)], before: f64) -> Option<f64> {
    let mut g = Grid::new(s)?;
    // viable[k]: the cells from which a clear motion lasts from sample k to the end.
    let mut viable = vec![vec![false; g.cells]; g.steps + 1];
    g.place(g.steps);
    for i in 0..g.cells {
        viable[g.steps][i] = g.free(i);
    }
    for k in (0..g.steps).rev() {
        let (head, tail) = viable.split_at_mut(k + 1);
        // (Reaching back is symmetric: within `reach` of a cell viable at k + 1.)
        g.step(k, &tail[0], &mut head[k]);
    }
    q1.iter()
        .rev()
        .filter(|&&(t, _)| t < before)
        .find(|&&(t, q)| viable[g.sample(t)][g.cell(q)])
        .map(|&(t, _)| t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A 4-link arm, link 1 150 mm long starting at `q1`, with one obstacle of radius
    /// 25 mm moving as `motion` (a TOML inline table).
    fn scene(q1: f64, motion: &str) -> Scenario {
        try_scene(q1, motion).expect("a valid test scenario")
    }

    fn try_scene(q1: f64, motion: &str) -> Result<Scenario, crate::scenario::ScenarioError> {
        Scenario::from_toml(&format!(
            r#"
            name = "trapped"
            duration_s = 20.0
            [arm]
            lengths_mm = [150.0, 150.0, 150.0, 100.0]
            initial_rad = [{q1}, 0.0, 0.0, 0.0]
            [object]
            motion = {{ kind = "static", at_mm = [300.0, 0.0] }}
            attitude = {{ kind = "constant", psi_rad = 0.0 }}
            [[obstacles]]
            name = "B"
            radius_mm = 25.0
            motion = {motion}
            "#
        ))
    }

    /// Circling the base at 80 mm, `w` rad/s, starting half a turn from link 1.
    fn orbit(w: f64, radius: f64) -> String {
        format!(
            r#"{{ kind = "circle", centre_mm = [0.0, 0.0], radius_mm = {radius}, angular_speed_rad_s = {w}, phase_rad = 3.14159 }}"#
        )
    }

    #[test]
    fn an_obstacle_circling_the_base_within_link_1_traps_it_either_way_round() {
        for w in [0.5, -0.5] {
            assert!(base_link_trapped(&scene(0.0, &orbit(w, 80.0))), "w {w}");
        }
    }

    #[test]
    fn an_obstacle_circling_beyond_link_1_does_not() {
        // 190 mm: its surface stays 15 mm beyond the end of link 1.
        assert!(!base_link_trapped(&scene(0.0, &orbit(0.5, 190.0))));
    }

    #[test]
    fn a_slow_circle_that_link_1_can_run_ahead_of_until_the_scene_ends_does_not() {
        // 0.05 rad/s for 20 s is one radian: link 1 runs ahead of it within its range.
        assert!(!base_link_trapped(&scene(0.0, &orbit(0.05, 80.0))));
    }

    #[test]
    fn an_obstacle_sweeping_link_1_into_its_joint_limit_traps_it_and_not_away_from_it() {
        // A line 80 mm from the base, going anticlockwise round it (along +y at x = 80),
        // from where it comes within link 1's reach: it crosses the bearings from
        // -1.1 to 1.1 rad within that reach.
        let sweep = r#"{ kind = "line", start_mm = [80.0, -160.0], velocity_mm_s = [0.0, 40.0] }"#;
        // Link 1 starts just ahead of it at -0.5 rad and can run ahead to +pi/2 and
        // beyond: clear.
        assert!(!base_link_trapped(&scene(-0.5, sweep)));
        // The same sweep downwards, with link 1 at 0.9 rad: it runs ahead
        // clockwise, from pi/2 to -pi/2, with room: clear.
        let down = r#"{ kind = "line", start_mm = [80.0, 160.0], velocity_mm_s = [0.0, -40.0] }"#;
        assert!(!base_link_trapped(&scene(0.9, down)));
        // Joint limits at +-0.9 rad: link 1 must stay ahead of the upward sweep
        // until it leaves its reach, near 1.1 rad, and cannot.
        let mut s = scene(-0.5, sweep);
        s.arm.joint_min_rad = -0.9;
        s.arm.joint_max_rad = 0.9;
        assert!(base_link_trapped(&s));
        // ... nor, within its range, when it is too slow to keep ahead: 120 mm/s at
        // 80 mm is 1.5 rad/s.
        let fast = r#"{ kind = "line", start_mm = [80.0, -160.0], velocity_mm_s = [0.0, 120.0] }"#;
        assert!(!base_link_trapped(&scene(-0.5, fast)));
        let mut s = scene(-0.5, fast);
        s.arm.max_velocity_rad_s = 0.2;
        assert!(base_link_trapped(&s));
    }

    #[test]
    fn a_start_inside_an_obstacle_is_trapped() {
        // (A scenario file with it is refused; the generator checks it first.)
        let on_link = r#"{ kind = "static", at_mm = [100.0, 0.0] }"#;
        let mut s = scene(1.0, on_link);
        assert!(!base_link_trapped(&s));
        s.arm.initial_rad[0] = 0.0;
        assert!(base_link_trapped(&s));
    }

    #[test]
    fn the_clear_way_ends_seconds_before_a_held_link_1_is_hit() {
        // The upward sweep from out of reach, joint 1 allowed only up to 0.9 rad:
        // link 1, ahead of it at -0.5 rad, has to get behind it (clockwise) while
        // the obstacle is still beyond its end, about 1 s in.
        let sweep = r#"{ kind = "line", start_mm = [80.0, -200.0], velocity_mm_s = [0.0, 40.0] }"#;
        let mut s = scene(-0.5, sweep);
        s.arm.joint_max_rad = 0.9;
        assert!(!base_link_trapped(&s));
        let times = (0..2000).map(|k| k as f64 * 0.01);
        // Held still, it is hit about 3 s in; its clear way ended two seconds before.
        let tip = Point::new((-0.5f64).cos(), (-0.5f64).sin()) * 150.0;
        let hit = times
            .clone()
            .find(|&t| {
                let c = s.obstacles[0].motion.position(t);
                segment_point_distance(Point::zeros(), tip, c) <= 25.0
            })
            .expect("the still link is hit");
        assert!(hit > 2.5 && hit < 3.5, "{hit}");
        let still: Vec<(f64, f64)> = times.clone().map(|t| (t, -0.5)).collect();
        let until = base_link_clear_way_until(&s, &still, hit).expect("clear at the start");
        assert!(until > 0.3 && until < 1.5, "{until}");
        // Turning behind it at once (at 1 rad/s, to -1.6 rad) keeps the way clear.
        let behind: Vec<(f64, f64)> = times.map(|t| (t, (-0.5 - t).max(-1.6))).collect();
        let until = base_link_clear_way_until(&s, &behind, 20.0).expect("clear");
        assert!(until > 19.9, "{until}");
        // Only the samples before `before` count.
        assert_eq!(base_link_clear_way_until(&s, &behind, 0.0), None);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Sound for exclusion: when holding joint 1 still keeps link 1 clear all
        /// scene long, a clear motion exists and the scene is not trapped.
        #[test]
        fn a_scene_link_1_can_wait_out_still_is_never_trapped(
            q1 in -2.8f64..2.8,
            x in -300.0f64..300.0,
            y in -300.0f64..300.0,
            vx in -30.0f64..30.0,
            vy in -30.0f64..30.0,
        ) {
            let s = try_scene(q1, &format!(
                r#"{{ kind = "line", start_mm = [{x}, {y}], velocity_mm_s = [{vx}, {vy}] }}"#
            ));
            // (Refused when the obstacle starts on the arm.)
            prop_assume!(s.is_ok());
            let s = s.unwrap();
            let tip = Point::new(q1.cos(), q1.sin()) * 150.0;
            let mut t = 0.0;
            let mut still_clear = true;
            while t <= s.duration_s {
                let c = s.obstacles[0].motion.position(t);
                still_clear &= segment_point_distance(Point::zeros(), tip, c) > 25.0;
                t += 0.001;
            }
            prop_assume!(still_clear);
            prop_assert!(!base_link_trapped(&s));
        }
    }
}
