//! The virtual controller (eqs. 7-10).

use crate::types::Pose;

/// Parameters of the virtual controller (Table 1 by default; Table 5 via [`VirtualParams::table5`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualParams {
    /// Proportional ratio `k_p`. Table 1: 0.016.
    pub k_p: f64,
    /// Integral ratio `k_I`. Table 1: 1e-7.
    pub k_i: f64,
    /// Adaptive-term ratio `k_s`, mm (or rad) per iteration. Table 1: 2.
    pub k_s: f64,
    /// `alpha_0`. Table 1: 0.05.
    pub alpha_0: f64,
    /// `alpha_p` (saturation of f1). Table 1: 0.02.
    pub alpha_p: f64,
    /// `eta_0`. Table 1: 300.
    pub eta_0: f64,
    /// `eta_p` (saturation of f2). Table 1: 100.
    pub eta_p: f64,
    /// `p_1`, s/mm. Table 1: 0.2.
    pub p_1: f64,
    /// `p_2`, s/mm. Table 1: 0.6.
    pub p_2: f64,
    /// Gain `mu` inside the error term, per iteration. Simulation 1: 0.01.
    pub mu: f64,
    /// The paper's iteration period `Delta T`, s. Typical: 0.01.
    pub iteration_period_s: f64,
}

impl Default for VirtualParams {
    fn default() -> Self {
        Self::table1()
    }
}

impl VirtualParams {
    /// Table 1 (Simulations 1 and 2).
    pub fn table1() -> Self {
        Self {
            k_p: 0.016,
            k_i: 1e-7,
            k_s: 2.0,
            alpha_0: 0.05,
            alpha_p: 0.02,
            eta_0: 300.0,
            eta_p: 100.0,
            p_1: 0.2,
            p_2: 0.6,
            mu: 0.01,
            iteration_period_s: 0.01,
        }
    }

    /// Table 5 (Figs. 11 and 12).
    pub fn table5() -> Self {
        Self {
            k_p: 0.005,
            k_i: 1e-7,
            k_s: 1.0,
            alpha_0: 1e-3,
            alpha_p: 1e-2,
            eta_0: 300.0,
            eta_p: 100.0,
            p_1: 0.02,
            p_2: 0.02,
            ..Self::table1()
        }
    }
}

/// The virtual controller's state.
#[derive(Debug, Clone)]
pub struct VirtualController {
    params: VirtualParams,
}

impl VirtualController {
    /// A controller with zeroed state.
    pub fn new(params: VirtualParams) -> Self {
        Self { params }
    }

    /// Zeroes integral and memory.
    pub fn reset(&mut self) {}

    /// `dX_v` (eq. 7) for a tick of `dt` s; `error = X_obj - X`, `v_obj` in mm/s.
    pub fn step(&mut self, error: &Pose, v_obj: f64, dt: f64) -> Pose {
        let _ = (error, v_obj, dt, &self.params);
        todo!("eqs. 7-10")
    }
}
