//! Obstacle avoidance: LRCM for the end-effector (eqs. 23-28), the null space of
//! the DLS solution for the arms (eqs. 29-30), and the artificial potential field
//! baseline (eq. 32). Distances are to obstacle centres, mm.

pub mod apf;
pub mod lrcm;
pub mod nullspace;

/// How the end-effector avoids obstacles near it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EeAvoidance {
    /// The local rotation coordinate method (the paper's).
    #[default]
    Lrcm,
    /// The artificial potential field baseline (eq. 32), for comparison.
    Apf,
    /// None.
    Off,
}

/// Parameters shared by the avoidance methods (Table 4 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidParams {
    /// Radius of the safe area around an obstacle centre, mm. Table 4: 80.
    pub r_safe: f64,
    /// Minimum distance between an obstacle centre and the arm, mm. Table 4: 30.
    pub d_min: f64,
    /// LRCM scale factor `K_B`. Table 4: 5.
    pub k_b: f64,
    /// Upper bound on the LRCM sideways step as a multiple of the forward step
    /// (eq. 23 reaches `4 K_B` at `d_min`). Typical: 4.
    pub lrcm_max_ratio: f64,
    /// Null-space gain `k_j` of eq. 29, rad per (mm of gradient) per second. Typical: see `nullspace`.
    pub null_gain: f64,
    /// Potential-field gain `k_r` (eq. 32), mm^3 * (mm/s). Table 4: 1e7.
    pub k_r: f64,
}

impl Default for AvoidParams {
    fn default() -> Self {
        Self {
            r_safe: 80.0,
            d_min: 30.0,
            k_b: 5.0,
            lrcm_max_ratio: 4.0,
            null_gain: 0.0,
            k_r: 1e7,
        }
    }
}
