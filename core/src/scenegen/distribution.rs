//! The distribution `pursuit suite` draws from: every key with its unit and its
//! default, and the checks a distribution read from a file passes
//! (`pursuit suite --distribution FILE`, any subset of the keys, the rest default).

use serde::{Deserialize, Serialize};

use crate::types::{MAX_JOINTS, MAX_OBSTACLES};

/// Most draws of one scene a distribution may ask for.
pub const MAX_DRAWS: usize = 1_000_000;

/// The distribution of random scenes. All lengths mm, speeds mm/s, angles rad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Distribution {
    /// Joint counts, one drawn uniformly. Typical: 4, 6, 8.
    pub joint_counts: Vec<usize>,
    /// Total reach (sum of the link lengths), uniform in `[min, max]`, mm. Typical: 700 to 1000.
    pub reach_mm: (f64, f64),
    /// Each link's share of the reach varies by up to this fraction around an equal
    /// share (then normalised), dimensionless. Typical: 0.3.
    pub link_spread: f64,
    /// Symmetric joint limit, rad (the scenario's `joint_min_rad = -x`, `joint_max_rad = x`). Typical: 2.9.
    pub joint_limit_rad: f64,
    /// Joint speed limit, rad/s. Typical: 2.
    pub max_velocity_rad_s: f64,
    /// Start pose: the base joint uniform in `[-x, x]`, rad. Typical: 2.9 (the limit).
    pub start_base_rad: f64,
    /// Start pose: every other joint uniform in `[-x, x]`, rad. Typical: 1.2.
    pub start_joint_rad: f64,
    /// Run length, s. Typical: 20.
    pub duration_s: f64,
    /// The object's speed along its path, uniform in `[min, max]`, mm/s. Typical: 5 to 25.
    pub object_speed_mm_s: (f64, f64),
    /// The object stays, for the whole scene, between these fractions of the reach
    /// from the base, dimensionless. Typical: 0.3 to 0.85.
    pub object_annulus: (f64, f64),
    /// The object's attitude is the bearing of its path's midpoint from the base
    /// plus a uniform offset in `[-x, x]`, rad. Typical: 0.8.
    pub attitude_spread_rad: f64,
    /// The wrist must stay within this fraction of the other links' reach, dimensionless. Typical: 0.95.
    pub wrist_reach_fraction: f64,
    /// Number of obstacles, uniform in `[min, max]`. Typical: 1 to 8.
    pub obstacle_count: (usize, usize),
    /// Obstacle radius, uniform in `[min, max]`, mm. Typical: 10 to 40.
    pub obstacle_radius_mm: (f64, f64),
    /// Speed of a moving obstacle, uniform in `[min, max]`, mm/s. Typical: 2 to 20.
    pub obstacle_speed_mm_s: (f64, f64),
    /// Fraction of the obstacles placed "in the way": at [`Self::in_the_way_at_s`]
    /// near the straight line from the end-effector's start to the object. The
    /// rest are placed uniformly over the disc of 1.1 times the reach. Typical: 0.5.
    pub in_the_way_fraction: f64,
    /// When an "in the way" obstacle is on that line, s. Typical: 6 (the end of the
    /// default observation phase).
    pub in_the_way_at_s: f64,
    /// How far to either side of that line an "in the way" obstacle may be, mm. Typical: 120.
    pub in_the_way_offset_mm: f64,
    /// An obstacle whose surface comes this close to the base is excluded, mm. Typical: 10.
    pub base_margin_mm: f64,
    /// Draws of one scene before giving up (then the last draw is kept and marked). Typical: 10000.
    pub max_draws: usize,
}

impl Default for Distribution {
    fn default() -> Self {
        Self {
            joint_counts: vec![4, 6, 8],
            reach_mm: (700.0, 1000.0),
            link_spread: 0.3,
            joint_limit_rad: 2.9,
            max_velocity_rad_s: 2.0,
            start_base_rad: 2.9,
            start_joint_rad: 1.2,
            duration_s: 20.0,
            object_speed_mm_s: (5.0, 25.0),
            object_annulus: (0.3, 0.85),
            attitude_spread_rad: 0.8,
            wrist_reach_fraction: 0.95,
            obstacle_count: (1, 8),
            obstacle_radius_mm: (10.0, 40.0),
            obstacle_speed_mm_s: (2.0, 20.0),
            in_the_way_fraction: 0.5,
            in_the_way_at_s: 6.0,
            in_the_way_offset_mm: 120.0,
            base_margin_mm: 10.0,
            max_draws: 10_000,
        }
    }
}

/// A distribution key whose value cannot be drawn from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: {reason}")]
pub struct DistributionError {
    /// The key, as in the file.
    pub key: &'static str,
    /// What is wrong, with the value.
    pub reason: String,
}

fn refuse(key: &'static str, reason: String) -> Result<(), DistributionError> {
    Err(DistributionError { key, reason })
}

/// `x` finite and within `[lo, hi]`.
fn within(key: &'static str, x: f64, lo: f64, hi: f64) -> Result<(), DistributionError> {
    if x.is_finite() && (lo..=hi).contains(&x) {
        Ok(())
    } else {
        refuse(
            key,
            format!("is {x}, must be finite and within [{lo}, {hi}]"),
        )
    }
}

/// `x` finite and within `(lo, hi]`.
fn above_within(key: &'static str, x: f64, lo: f64, hi: f64) -> Result<(), DistributionError> {
    if x.is_finite() && x > lo && x <= hi {
        Ok(())
    } else {
        refuse(
            key,
            format!("is {x}, must be finite, above {lo} and at most {hi}"),
        )
    }
}

/// `x` finite and > 0.
fn positive(key: &'static str, x: f64) -> Result<(), DistributionError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        refuse(key, format!("is {x}, must be finite and > 0"))
    }
}

/// A range `[min, max]` with `0 < min <= max`, finite.
fn range(key: &'static str, (min, max): (f64, f64)) -> Result<(), DistributionError> {
    if min.is_finite() && max.is_finite() && min > 0.0 && min <= max {
        Ok(())
    } else {
        refuse(
            key,
            format!("is [{min}, {max}], must be finite with 0 < the first <= the second"),
        )
    }
}

impl Distribution {
    /// Checks every key, naming the first that cannot be drawn from. The scenes
    /// drawn are checked again as scenarios ([`crate::scenario::Scenario::validate`]).
    pub fn validate(&self) -> Result<(), DistributionError> {
        if self.joint_counts.is_empty() {
            return refuse("joint_counts", "is empty, needs at least one count".into());
        }
        if let Some(n) = self
            .joint_counts
            .iter()
            .find(|n| !(2..=MAX_JOINTS).contains(n))
        {
            return refuse(
                "joint_counts",
                format!("has {n}, each must be 2 to {MAX_JOINTS}"),
            );
        }
        range("reach_mm", self.reach_mm)?;
        within("link_spread", self.link_spread, 0.0, 0.9)?;
        above_within(
            "joint_limit_rad",
            self.joint_limit_rad,
            0.0,
            std::f64::consts::PI,
        )?;
        positive("max_velocity_rad_s", self.max_velocity_rad_s)?;
        for (key, x) in [
            ("start_base_rad", self.start_base_rad),
            ("start_joint_rad", self.start_joint_rad),
        ] {
            if !(x.is_finite() && (0.0..=self.joint_limit_rad).contains(&x)) {
                return refuse(
                    key,
                    format!(
                        "is {x}, must be within [0, joint_limit_rad = {}] (the start pose within the limits)",
                        self.joint_limit_rad
                    ),
                );
            }
        }
        positive("duration_s", self.duration_s)?;
        range("object_speed_mm_s", self.object_speed_mm_s)?;
        let (a, b) = self.object_annulus;
        if !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b && b <= 1.0) {
            return refuse(
                "object_annulus",
                format!(
                    "is [{a}, {b}], must be fractions of the reach with 0 <= the first < the second <= 1"
                ),
            );
        }
        within(
            "attitude_spread_rad",
            self.attitude_spread_rad,
            0.0,
            std::f64::consts::PI,
        )?;
        above_within("wrist_reach_fraction", self.wrist_reach_fraction, 0.0, 1.0)?;
        let (lo, hi) = self.obstacle_count;
        if lo > hi || hi > MAX_OBSTACLES {
            return refuse(
                "obstacle_count",
                format!("is [{lo}, {hi}], must be 0 <= the first <= the second <= {MAX_OBSTACLES}"),
            );
        }
        range("obstacle_radius_mm", self.obstacle_radius_mm)?;
        range("obstacle_speed_mm_s", self.obstacle_speed_mm_s)?;
        within("in_the_way_fraction", self.in_the_way_fraction, 0.0, 1.0)?;
        within("in_the_way_at_s", self.in_the_way_at_s, 0.0, f64::MAX)?;
        within(
            "in_the_way_offset_mm",
            self.in_the_way_offset_mm,
            0.0,
            f64::MAX,
        )?;
        within("base_margin_mm", self.base_margin_mm, 0.0, f64::MAX)?;
        if !(1..=MAX_DRAWS).contains(&self.max_draws) {
            return refuse(
                "max_draws",
                format!("is {}, must be 1 to {MAX_DRAWS}", self.max_draws),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_valid_and_reads_back_from_its_own_toml() {
        let d = Distribution::default();
        d.validate().expect("default");
        let text = toml::to_string(&d).expect("to toml");
        assert_eq!(toml::from_str::<Distribution>(&text).expect("from toml"), d);
        // Any subset of the keys; the rest default. Integers read as floats.
        let some: Distribution =
            toml::from_str("obstacle_count = [4, 12]\nreach_mm = [800, 900]").expect("subset");
        assert_eq!(some.obstacle_count, (4, 12));
        assert_eq!(some.reach_mm, (800.0, 900.0));
        assert_eq!(some.joint_counts, d.joint_counts);
    }

    #[test]
    fn a_bad_key_is_named() {
        let bad = |f: fn(&mut Distribution)| {
            let mut d = Distribution::default();
            f(&mut d);
            d.validate().map_err(|e| e.key)
        };
        assert_eq!(bad(|d| d.joint_counts = vec![]), Err("joint_counts"));
        assert_eq!(bad(|d| d.joint_counts = vec![4, 13]), Err("joint_counts"));
        assert_eq!(bad(|d| d.reach_mm = (900.0, 800.0)), Err("reach_mm"));
        assert_eq!(bad(|d| d.reach_mm = (0.0, 800.0)), Err("reach_mm"));
        assert_eq!(bad(|d| d.obstacle_count = (3, 1)), Err("obstacle_count"));
        assert_eq!(
            bad(|d| d.obstacle_count = (1, MAX_OBSTACLES + 1)),
            Err("obstacle_count")
        );
        assert_eq!(
            bad(|d| d.obstacle_speed_mm_s = (-1.0, 5.0)),
            Err("obstacle_speed_mm_s")
        );
        assert_eq!(
            bad(|d| d.object_annulus = (0.5, 0.5)),
            Err("object_annulus")
        );
        assert_eq!(
            bad(|d| d.in_the_way_fraction = 1.5),
            Err("in_the_way_fraction")
        );
        assert_eq!(bad(|d| d.start_base_rad = 3.0), Err("start_base_rad"));
        assert_eq!(bad(|d| d.duration_s = f64::NAN), Err("duration_s"));
        assert_eq!(bad(|d| d.max_draws = 0), Err("max_draws"));
        assert_eq!(bad(|d| d.joint_limit_rad = 0.0), Err("joint_limit_rad"));
        assert_eq!(bad(|d| d.joint_limit_rad = 3.2), Err("joint_limit_rad"));
        assert_eq!(
            bad(|d| d.wrist_reach_fraction = 0.0),
            Err("wrist_reach_fraction")
        );
        assert_eq!(
            bad(|d| d.wrist_reach_fraction = 1.01),
            Err("wrist_reach_fraction")
        );
        assert_eq!(bad(|_| {}), Ok(()));
        let e = toml::from_str::<Distribution>("obstacle_speeds = [1, 2]").unwrap_err();
        assert!(e.to_string().contains("obstacle_speeds"), "{e}");
    }
}
