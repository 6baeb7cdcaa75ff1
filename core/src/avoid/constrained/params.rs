//! Parameters of the constrained method, with units and their ranges.

use serde::{Deserialize, Serialize};

/// Most pairs constrained in one tick.
pub const MAX_PAIRS: usize = 64;

/// Parameters of the constrained method (a scenario's `[controller.constrained]`,
/// every key optional).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConstrainedParams {
    /// Stopping distance `d_s`: the constraints keep every link at least this far
    /// from every obstacle's surface, mm. Typical: 5.
    pub stop_distance_mm: f64,
    /// Influence distance `d_i`: a link and an obstacle closer than this get a
    /// constraint, mm. Typical: 60.
    pub influence_mm: f64,
    /// `xi`: the fastest a link may close on an obstacle at the influence distance,
    /// mm/s (falls linearly to 0 at `d_s`). Typical: 200.
    pub approach_mm_s: f64,
    /// Most link-obstacle constraints per tick, the nearest pairs first (at most
    /// [`MAX_PAIRS`]). Typical: 32.
    pub max_pairs: usize,
    /// Margin kept from each joint limit, rad. Typical: 0.02.
    pub joint_margin_rad: f64,
    /// In the observation phase and in a hold, the rate at which the arm returns to
    /// its hold posture, 1/s. Typical: 2.
    pub return_gain: f64,
    /// A tick is blocked when a pair's constraint is active and the end-effector
    /// moves by less than this fraction of the asked task motion, dimensionless.
    /// Typical: 0.1.
    pub blocked_progress: f64,
    /// Task speeds below this do not count as asking for motion (blocked needs
    /// them), mm/s. Typical: 5.
    pub blocked_min_speed_mm_s: f64,
    /// Comfort distance: within it a link is asked (softly, in the cost) to move
    /// away from an obstacle, the more the nearer, mm. Typical: 100.
    pub comfort_mm: f64,
    /// The speed away asked at the stopping distance, falling linearly to 0 at the
    /// comfort distance, mm/s. Typical: 40.
    pub comfort_speed_mm_s: f64,
    /// Within this of a joint limit the joint is asked (softly) to move away from
    /// it, rad. Typical: 0.5.
    pub limit_band_rad: f64,
    /// The speed away from a joint limit asked at the limit, rad/s. Typical: 1.
    pub limit_speed_rad_s: f64,
    /// Weight of a pair's wish at the stopping distance against the task
    /// (dimensionless: both are squared speeds in mm/s); it falls linearly to 0 at
    /// the comfort distance. Typical: 0.05.
    pub comfort_weight: f64,
    /// Weight of a joint's wish at its limit, mm^2 (rad/s against mm/s; the task's
    /// weights are the squared lever arms, 1e4 to 1e6 mm^2, so it acts mostly in the
    /// null space). Typical: 200.
    pub limit_weight: f64,
    /// A gap between two obstacles that a link crosses counts when its surfaces
    /// will be `2 d_s` apart (at their closing speed) within the time the arm
    /// beyond the crossing takes to come back through at `gap_thread_mm_s`, plus
    /// this margin, s (0: gaps are not looked at). Typical: 2.
    pub gap_warn_s: f64,
    /// The speed at which the arm is taken to thread back out of a gap, for the
    /// warning time (slower than `gap_speed_mm_s`: the dampers and the joint
    /// limits slow it), mm/s. Typical: 100.
    pub gap_thread_mm_s: f64,
    /// The speed asked of the crossing link's distal end back along the link,
    /// mm/s. Typical: 300.
    pub gap_speed_mm_s: f64,
    /// How far past the crossing (to the base's side) that end is asked to go,
    /// mm. Typical: 30.
    pub gap_past_mm: f64,
    /// Weight of that wish against the task (per (mm/s)^2, like the task's), at
    /// half the warning time and less; it falls to 0 at the warning time.
    /// Typical: 30.
    pub gap_weight: f64,
    /// Horizon of the guard for link 1 ([`super::base_guard`]): obstacles carried
    /// straight on this long, s (0: no guard; at most 20). Typical: 10.
    pub base_guard_s: f64,
    /// The guard's alarm margin: the alarm is up when joint 1 has no way that keeps
    /// link 1 this far clear to the horizon at `base_guard_speed_rad_s`, mm.
    /// Typical: 10.
    pub base_guard_margin_mm: f64,
    /// The joint-1 speed the alarm sweep allows, rad/s (at most joint 1's limit;
    /// at least one grid cell per sweep step, 0.2 rad/s). Typical: 0.3.
    pub base_guard_speed_rad_s: f64,
    /// The share of joint 1's speed limit an escape may use (its clearance is the
    /// stopping distance plus 1 mm), dimensionless, in (0, 1]. Typical: 0.8.
    pub base_escape_speed_share: f64,
    /// Weight of the escape's wish on joint 1, mm^2 per (rad/s)^2 (the task's
    /// weights are the squared lever arms, 1e4 to 1e6 mm^2). Typical: 1e6.
    pub base_escape_weight: f64,
}

impl Default for ConstrainedParams {
    fn default() -> Self {
        Self {
            stop_distance_mm: 5.0,
            influence_mm: 60.0,
            approach_mm_s: 200.0,
            max_pairs: 32,
            joint_margin_rad: 0.02,
            return_gain: 2.0,
            blocked_progress: 0.1,
            blocked_min_speed_mm_s: 5.0,
            comfort_mm: 100.0,
            comfort_speed_mm_s: 40.0,
            limit_band_rad: 0.5,
            limit_speed_rad_s: 1.0,
            comfort_weight: 0.05,
            limit_weight: 200.0,
            gap_warn_s: 2.0,
            gap_thread_mm_s: 100.0,
            gap_speed_mm_s: 300.0,
            gap_past_mm: 30.0,
            gap_weight: 30.0,
            base_guard_s: 10.0,
            base_guard_margin_mm: 10.0,
            base_guard_speed_rad_s: 0.3,
            base_escape_speed_share: 0.8,
            base_escape_weight: 1e6,
        }
    }
}

/// Why constrained parameters were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what} is {value}: {why}")]
pub struct ParamError {
    /// The field.
    pub what: &'static str,
    /// Its value.
    pub value: f64,
    /// The rule it breaks.
    pub why: &'static str,
}

impl ConstrainedParams {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let e = |what, value, why| Err(ParamError { what, value, why });
        let p = self;
        if !(p.stop_distance_mm.is_finite() && p.stop_distance_mm >= 0.0) {
            return e(
                "stop_distance_mm",
                p.stop_distance_mm,
                "must be finite and >= 0",
            );
        }
        if !(p.influence_mm.is_finite() && p.influence_mm > p.stop_distance_mm) {
            return e(
                "influence_mm",
                p.influence_mm,
                "must be finite and > stop_distance_mm",
            );
        }
        if !(p.approach_mm_s.is_finite() && p.approach_mm_s > 0.0) {
            return e("approach_mm_s", p.approach_mm_s, "must be finite and > 0");
        }
        if !(1..=MAX_PAIRS).contains(&p.max_pairs) {
            return e("max_pairs", p.max_pairs as f64, "must be 1 to 64");
        }
        if !(p.joint_margin_rad.is_finite() && (0.0..0.5).contains(&p.joint_margin_rad)) {
            return e(
                "joint_margin_rad",
                p.joint_margin_rad,
                "must be in [0, 0.5)",
            );
        }
        if !(p.return_gain.is_finite() && p.return_gain >= 0.0) {
            return e("return_gain", p.return_gain, "must be finite and >= 0");
        }
        if !(p.blocked_progress.is_finite() && (0.0..=1.0).contains(&p.blocked_progress)) {
            return e("blocked_progress", p.blocked_progress, "must be in [0, 1]");
        }
        for (what, v) in [
            ("comfort_mm", p.comfort_mm),
            ("comfort_speed_mm_s", p.comfort_speed_mm_s),
            ("limit_band_rad", p.limit_band_rad),
            ("limit_speed_rad_s", p.limit_speed_rad_s),
            ("comfort_weight", p.comfort_weight),
            ("limit_weight", p.limit_weight),
            ("gap_warn_s", p.gap_warn_s),
            ("gap_speed_mm_s", p.gap_speed_mm_s),
            ("gap_thread_mm_s", p.gap_thread_mm_s),
            ("gap_past_mm", p.gap_past_mm),
            ("gap_weight", p.gap_weight),
            ("base_guard_margin_mm", p.base_guard_margin_mm),
            ("base_escape_weight", p.base_escape_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return e(what, v, "must be finite and >= 0");
            }
        }
        if !(p.base_guard_s.is_finite() && (0.0..=20.0).contains(&p.base_guard_s)) {
            return e("base_guard_s", p.base_guard_s, "must be in [0, 20]");
        }
        if !(p.base_guard_speed_rad_s.is_finite() && p.base_guard_speed_rad_s > 0.0) {
            return e(
                "base_guard_speed_rad_s",
                p.base_guard_speed_rad_s,
                "must be finite and > 0",
            );
        }
        if !(p.base_escape_speed_share > 0.0 && p.base_escape_speed_share <= 1.0) {
            return e(
                "base_escape_speed_share",
                p.base_escape_speed_share,
                "must be in (0, 1]",
            );
        }
        if !(p.blocked_min_speed_mm_s.is_finite() && p.blocked_min_speed_mm_s >= 0.0) {
            return e(
                "blocked_min_speed_mm_s",
                p.blocked_min_speed_mm_s,
                "must be finite and >= 0",
            );
        }
        Ok(())
    }
}
