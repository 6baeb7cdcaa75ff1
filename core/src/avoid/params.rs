//! Parameters shared by the avoidance methods (Table 4), and the ramp of eqs. 23
//! and 30.

/// How the end-effector avoids obstacles near it (scenario: `"lrcm"`, `"apf"`, `"off"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EeAvoidance {
    /// The local rotation coordinate method (the paper's).
    #[default]
    Lrcm,
    /// The artificial potential field baseline (eq. 32), for comparison.
    Apf,
    /// None.
    Off,
}

/// Which way LRCM goes round an obstacle (the sign `(-1)^tau` of eq. 23).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LrcmSide {
    /// Eq. 25 with `u = A - O_6`, `w = B - O_6`: `tau = 1` (clockwise, to the right
    /// of the step) when `(u x w)_z >= 0`, i.e. the obstacle is on the left of the
    /// line to the target (or on it): always away from the obstacle, the shorter
    /// way round.
    #[default]
    Shorter,
    /// Eq. 24 literally: `tau = 1` when `x_A - x_{O_6} > 0`. Only fits the paper's
    /// layout (world x-axis); kept for comparison.
    Paper,
}

/// Parameters shared by the avoidance methods (Table 4 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidParams {
    /// Radius of the safe area around an obstacle centre, mm. Table 4: 80.
    pub r_safe: f64,
    /// Minimum distance between an obstacle centre and the arm, mm. Table 4: 30.
    pub d_min: f64,
    /// LRCM scale factor `K_B`, dimensionless. Table 4: 5.
    pub k_b: f64,
    /// Upper bound on the LRCM sideways step `|dy_B|` as a multiple of the forward
    /// step `dx_B`, dimensionless (eq. 23 alone reaches `4 K_B = 20` at `d_min`).
    /// Typical: 4 (the step turns by at most atan 4 = 76 deg and grows at most
    /// sqrt(17) = 4.1 times).
    pub lrcm_max_ratio: f64,
    /// Which way LRCM goes round. Typical: [`LrcmSide::Shorter`].
    pub lrcm_side: LrcmSide,
    /// LRCM deflects only for an obstacle lying between the end-effector and the
    /// target along the line `O_6 A` (its projection on `u = A - O_6` is in
    /// `(0, |u|)`); an obstacle behind the end-effector or beyond the target is not
    /// on the way and the step is left alone (except for the push-out inside
    /// `d_min`). `false` deflects for any obstacle inside `r_safe`, as the paper's
    /// text literally reads. Typical: true.
    pub lrcm_ahead_only: bool,
    /// Null-space gain `k_j` of eq. 29, (rad/s) per mm: [`super::nullspace::gradient`]
    /// returns `sum_j k(d_j) k_j J_c^T n_j` in rad/s, and `J_c^T n_j` is in mm (the
    /// lever arms). Typical: 1e-2 (on the paper's arm an obstacle 35 mm beside any
    /// of links 1-5 is pushed to 40-60 mm in 1 s at under 0.6 rad/s, the
    /// end-effector holding within 0.01 mm; most of `J_c^T n` lies in the row
    /// space of `J` and is removed by the projection).
    pub null_gain: f64,
    /// Attitude rate that turns the last link away from an obstacle at `d_min`
    /// (weight 2 of eq. 30), rad/s; see [`super::last_link`]. 0 turns it off. Typical: 1.
    pub last_link_gain: f64,
    /// Potential-field gain `k_r` (eq. 32), mm^3 * (mm/s): the force is read as a
    /// velocity in mm/s (30 mm/s at 50 mm, 231 mm/s at `d_min` = 30 mm,
    /// 937 mm/s at 20 mm). Table 4: 1e7.
    pub k_r: f64,
    /// Cap on the magnitude of the potential-field velocity, mm/s (ours, not the
    /// paper's: eq. 32 grows as `1/d^3`). Typical: 2000.
    pub apf_max_speed: f64,
}

impl Default for AvoidParams {
    fn default() -> Self {
        Self {
            r_safe: 80.0,
            d_min: 30.0,
            k_b: 5.0,
            lrcm_max_ratio: 4.0,
            lrcm_side: LrcmSide::Shorter,
            lrcm_ahead_only: true,
            null_gain: 1e-2,
            last_link_gain: 3.0,
            k_r: 1e7,
            apf_max_speed: 2000.0,
        }
    }
}

/// The bracket shared by eqs. 23 and 30: `cos(pi (d - d_min) / (R_safe - d_min)) + 1`
/// with the ratio clamped to `[0, 1]`, so 2 at and inside `d_min`, 0 at and beyond
/// `r_safe`, a smooth cosine between. A degenerate band (`r_safe <= d_min`) gives a
/// step: 2 for `d <= d_min`, else 0. Non-finite `d` gives 0.
pub(crate) fn cos_ramp(d: f64, d_min: f64, r_safe: f64) -> f64 {
    if d.is_nan() || d >= r_safe {
        return 0.0;
    }
    if d <= d_min {
        return 2.0;
    }
    let band = r_safe - d_min;
    if band.is_nan() || band <= 0.0 {
        return 0.0;
    }
    let r = ((d - d_min) / band).clamp(0.0, 1.0);
    (std::f64::consts::PI * r).cos() + 1.0
}

/// `(a x b)_z` of two plane vectors.
pub(crate) fn cross(a: crate::types::Point, b: crate::types::Point) -> f64 {
    a.x * b.y - a.y * b.x
}
