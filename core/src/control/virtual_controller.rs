//! The virtual controller (eqs. 7-10), as READING.md reads it.
//!
//! Per paper iteration `i` (period `Delta T`), with `e = X_obj - X`:
//!
//! - `dX_r,i = mu e` (eq. 5 with the virtual controller's `mu`),
//! - `D_i = dX_r,i - dX_r,i-1` (the derivative term, written as a dotted delta),
//! - `xi_i = eta dX_r,i + D_i` (eq. 8),
//! - `gamma_i^j = (1 - e^{-alpha xi^j}) / (1 + e^{-alpha xi^j}) = tanh(alpha xi^j / 2)` (eq. 8),
//! - `dX_v = k_p xi_i + k_I sum_{j<=i} xi_j + k_s gamma_i` (eq. 7),
//! - `alpha = alpha_0 + alpha_p (1 - e^{-p_1 v})`, `eta = eta_0 + eta_p (1 - e^{-p_2 v})`
//!   (eqs. 9-10, `v` the object speed in mm/s).
//!
//! With `k_s = k_I = 0`, `v = 0` and a steady error, `dX_v = k_p eta_0 mu e`; Table 1
//! gives `k_p eta_0 mu = 0.016 * 300 * 0.01 = 0.048`, the common method's `mu`.
//!
//! **Attitude scaling.** The same `alpha` on mm and rad is not meaningful, so all
//! three components are computed in mm: the attitude error is multiplied by
//! [`VirtualParams::attitude_scale_mm`] (150 mm, one link, the same length the DLS
//! uses) before the law and the attitude output divided by it after. The linear
//! parts (`k_p`, `k_I`) are unchanged by this; the adaptive term saturates at `k_s`
//! mm per iteration in position and `k_s / attitude_scale_mm` rad in attitude.
//!
//! **Tick rate.** At a tick of `dt` s, with `r = dt / Delta T`: the output is
//! multiplied by `r`, the integral accumulates `r xi`, and `D` is the per-tick
//! difference of `dX_r` divided by `r` (a per-iteration difference). The closed loop
//! in seconds then barely depends on `dt`.
//!
//! **Anti-windup.** The integral term's contribution `k_I |sum xi|` is clamped per
//! component to [`VirtualParams::integral_step_limit_mm`].

use crate::types::Pose;

/// Parameters of the virtual controller (Table 1 by default; Table 5 via [`VirtualParams::table5`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualParams {
    /// Proportional ratio `k_p`. Table 1: 0.016.
    pub k_p: f64,
    /// Integral ratio `k_I`. Table 1: 1e-7.
    pub k_i: f64,
    /// Adaptive-term ratio `k_s`, mm per iteration (attitude: `k_s / attitude_scale_mm`
    /// rad per iteration). Table 1: 2.
    pub k_s: f64,
    /// `alpha_0`, 1/mm. Table 1: 0.05.
    pub alpha_0: f64,
    /// `alpha_p` (saturation of f1), 1/mm. Table 1: 0.02.
    pub alpha_p: f64,
    /// `eta_0`, dimensionless. Table 1: 300.
    pub eta_0: f64,
    /// `eta_p` (saturation of f2), dimensionless. Table 1: 100.
    pub eta_p: f64,
    /// `p_1`, s/mm. Table 1: 0.2.
    pub p_1: f64,
    /// `p_2`, s/mm. Table 1: 0.6.
    pub p_2: f64,
    /// Gain `mu` inside the error term, per iteration. Simulation 1: 0.01.
    pub mu: f64,
    /// The paper's iteration period `Delta T`, s. Typical: 0.01.
    pub iteration_period_s: f64,
    /// Length that turns the attitude (rad) into mm before the law and back after,
    /// mm. Typical: 150 (one link; the DLS uses the same). Not in the paper.
    pub attitude_scale_mm: f64,
    /// Anti-windup: the most the integral term `k_I sum xi` may contribute per
    /// component, mm per iteration (attitude at `attitude_scale_mm`). Typical: 0.5
    /// (50 mm/s at `Delta T` = 0.01 s); with `k_I = 1e-7` it is reached only after
    /// about a minute of a 300 mm error. Not in the paper.
    pub integral_step_limit_mm: f64,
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
            attitude_scale_mm: 150.0,
            integral_step_limit_mm: 0.5,
        }
    }

    /// Table 5 (Figs. 11 and 12). The paper gives no `mu` there; we keep 0.01.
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

    /// `alpha = alpha_0 + alpha_p (1 - e^{-p_1 v})` (eqs. 9-10), `v` in mm/s
    /// (negative speeds count as 0).
    pub fn alpha(&self, v_obj: f64) -> f64 {
        self.alpha_0 + self.alpha_p * (1.0 - (-self.p_1 * v_obj.max(0.0)).exp())
    }

    /// `eta = eta_0 + eta_p (1 - e^{-p_2 v})` (eqs. 9-10), `v` in mm/s.
    pub fn eta(&self, v_obj: f64) -> f64 {
        self.eta_0 + self.eta_p * (1.0 - (-self.p_2 * v_obj.max(0.0)).exp())
    }

    /// The common method's `mu` whose step equals this law's proportional part at
    /// zero speed and steady error: `k_p eta_0 mu` (0.048 for Table 1, 0.015 for
    /// Table 5).
    pub fn equivalent_common_mu(&self) -> f64 {
        self.k_p * self.eta_0 * self.mu
    }
}

/// `gamma = (1 - e^{-alpha xi}) / (1 + e^{-alpha xi}) = tanh(alpha xi / 2)` (eq. 8):
/// odd, in (-1, 1), with the sign of `xi`.
pub fn gamma(alpha: f64, xi: f64) -> f64 {
    (0.5 * alpha * xi).tanh()
}

/// The three terms of eq. 7 for one tick (already scaled by `dt / Delta T`; mm, mm,
/// rad). Their sum is `dX_v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualTerms {
    /// `k_p xi`.
    pub proportional: Pose,
    /// `k_I sum xi` (after the anti-windup clamp).
    pub integral: Pose,
    /// `k_s gamma`.
    pub adaptive: Pose,
}

impl VirtualTerms {
    fn zero() -> Self {
        Self {
            proportional: Pose::zeros(),
            integral: Pose::zeros(),
            adaptive: Pose::zeros(),
        }
    }

    /// `dX_v`, the sum of the three terms.
    pub fn total(&self) -> Pose {
        self.proportional + self.integral + self.adaptive
    }
}

/// The virtual controller's state.
#[derive(Debug, Clone)]
pub struct VirtualController {
    params: VirtualParams,
    /// `sum xi`, scaled units (mm, mm, mm), in paper iterations.
    integral: Pose,
    /// `dX_r` of the previous tick, scaled units; `None` after a reset.
    previous_dxr: Option<Pose>,
}

impl VirtualController {
    /// A controller with zeroed state.
    pub fn new(params: VirtualParams) -> Self {
        Self {
            params,
            integral: Pose::zeros(),
            previous_dxr: None,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &VirtualParams {
        &self.params
    }

    /// `sum xi` so far (mm, mm, and attitude in mm at `attitude_scale_mm`).
    pub fn integral(&self) -> Pose {
        self.integral
    }

    /// Zeroes integral and memory.
    pub fn reset(&mut self) {
        self.integral = Pose::zeros();
        self.previous_dxr = None;
    }

    /// `dX_v` (eq. 7) for a tick of `dt` s; `error = X_obj - X` (attitude wrapped),
    /// `v_obj` in mm/s. See [`VirtualController::step_terms`].
    pub fn step(&mut self, error: &Pose, v_obj: f64, dt: f64) -> Pose {
        self.step_terms(error, v_obj, dt).total()
    }

    /// The three terms of eq. 7 for a tick of `dt` s.
    ///
    /// A non-finite error or speed, `dt <= 0`, or unusable parameters give zero
    /// terms and leave the state untouched. The first tick after a reset has `D = 0`.
    ///
    /// Bound, per component in scaled units (attitude times `attitude_scale_mm`),
    /// with `r = dt / Delta T`, `e'` the previous tick's error (`e' = e` on the first
    /// tick) and `eta_max = eta_0 + eta_p`:
    /// `|dX_v,j| <= k_p mu (r eta_max |e_j| + |e_j - e'_j|) + r (integral_step_limit_mm + k_s)`.
    pub fn step_terms(&mut self, error: &Pose, v_obj: f64, dt: f64) -> VirtualTerms {
        let p = &self.params;
        let usable = dt.is_finite()
            && dt > 0.0
            && p.iteration_period_s.is_finite()
            && p.iteration_period_s > 0.0
            && p.attitude_scale_mm.is_finite()
            && p.attitude_scale_mm > 0.0
            && v_obj.is_finite()
            && error.iter().all(|v| v.is_finite());
        if !usable {
            return VirtualTerms::zero();
        }
        let r = dt / p.iteration_period_s;
        let l = p.attitude_scale_mm;
        let e = Pose::new(error.x, error.y, error.z * l);
        let alpha = p.alpha(v_obj); // eqs. 9-10
        let eta = p.eta(v_obj);
        let dxr = e * p.mu; // eq. 5 inside eq. 8
        // D_i as a per-iteration difference: the per-tick difference over r.
        let d = match self.previous_dxr {
            Some(prev) => (dxr - prev) / r,
            None => Pose::zeros(),
        };
        let xi = dxr * eta + d; // eq. 8
        let mut integral = self.integral + xi * r;
        if p.k_i != 0.0 {
            let cap = (p.integral_step_limit_mm / p.k_i).abs();
            integral = integral.map(|s| s.clamp(-cap, cap));
        } else {
            integral = Pose::zeros();
        }
        let g = xi.map(|x| gamma(alpha, x)); // eq. 8
        let unscale = Pose::new(r, r, r / l);
        let terms = VirtualTerms {
            proportional: (xi * p.k_p).component_mul(&unscale), // eq. 7
            integral: (integral * p.k_i).component_mul(&unscale),
            adaptive: (g * p.k_s).component_mul(&unscale),
        };
        let finite = |v: &Pose| v.iter().all(|x| x.is_finite());
        if !(finite(&terms.proportional)
            && finite(&terms.integral)
            && finite(&terms.adaptive)
            && finite(&integral))
        {
            return VirtualTerms::zero();
        }
        self.integral = integral;
        self.previous_dxr = Some(dxr);
        terms
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::CommonParams;
    use proptest::prelude::*;

    fn p_only() -> VirtualParams {
        VirtualParams {
            k_s: 0.0,
            k_i: 0.0,
            ..VirtualParams::table1()
        }
    }

    #[test]
    fn proportional_part_equals_the_common_method_at_steady_error() {
        let vp = p_only();
        let cp = CommonParams {
            mu: vp.equivalent_common_mu(),
            iteration_period_s: vp.iteration_period_s,
        };
        assert!((cp.mu - 0.048).abs() < 1e-15);
        let mut vc = VirtualController::new(vp);
        let e = Pose::new(12.0, -7.0, 0.3);
        for dt in [0.01, 0.001, 0.01] {
            // Steady error: D = 0 (first tick has no history, later ticks repeat e).
            let v = vc.step(&e, 0.0, dt);
            let c = cp.step(&e, dt);
            assert!((v - c).norm() < 1e-12 * c.norm(), "{v:?} vs {c:?}");
        }
        assert!((VirtualParams::table5().equivalent_common_mu() - 0.015).abs() < 1e-15);
    }

    #[test]
    fn derivative_term_is_the_per_iteration_change_of_dxr() {
        let vp = p_only();
        let mut vc = VirtualController::new(vp);
        let e0 = Pose::new(10.0, 0.0, 0.0);
        let e1 = Pose::new(9.0, 0.0, 0.0);
        vc.step(&e0, 0.0, 0.001);
        let s = vc.step(&e1, 0.0, 0.001);
        // xi = eta mu e1 + mu (e1 - e0) / r with e1 - e0 = -1 mm, output = r k_p xi.
        let r = 0.1;
        let want = r * vp.k_p * (vp.eta_0 * vp.mu * 9.0 - vp.mu / r);
        assert!((s.x - want).abs() < 1e-12, "{} vs {want}", s.x);
    }

    #[test]
    fn gamma_has_the_sign_of_xi_and_saturates_at_k_s() {
        for xi in [-1e4, -30.0, -0.1, 0.1, 30.0, 1e4] {
            let g = gamma(0.05, xi);
            assert!(g * xi > 0.0 && g.abs() < 1.0 + 1e-15);
            let literal = (1.0 - (-0.05 * xi).exp()) / (1.0 + (-0.05 * xi).exp());
            if xi.abs() < 100.0 {
                assert!((g - literal).abs() < 1e-12);
            }
        }
        assert_eq!(gamma(0.05, 0.0), 0.0);
        // The adaptive term of a huge error is k_s per iteration (k_s / L in attitude).
        let vp = VirtualParams::table1();
        let mut vc = VirtualController::new(vp);
        let t = vc.step_terms(&Pose::new(1e5, -1e5, 3.0), 50.0, vp.iteration_period_s);
        assert!((t.adaptive.x - vp.k_s).abs() < 1e-9);
        assert!((t.adaptive.y + vp.k_s).abs() < 1e-9);
        assert!((t.adaptive.z - vp.k_s / vp.attitude_scale_mm).abs() < 1e-9);
    }

    #[test]
    fn alpha_and_eta_grow_with_speed_and_saturate() {
        for vp in [VirtualParams::table1(), VirtualParams::table5()] {
            assert_eq!(vp.alpha(0.0), vp.alpha_0);
            assert_eq!(vp.eta(0.0), vp.eta_0);
            assert!(vp.alpha(10.0) > vp.alpha(1.0) && vp.eta(10.0) > vp.eta(1.0));
            assert!((vp.alpha(1e6) - (vp.alpha_0 + vp.alpha_p)).abs() < 1e-15);
            assert!((vp.eta(1e6) - (vp.eta_0 + vp.eta_p)).abs() < 1e-12);
            assert!(vp.alpha(1e3) <= vp.alpha_0 + vp.alpha_p);
            assert_eq!(vp.alpha(-5.0), vp.alpha_0);
        }
    }

    #[test]
    fn integral_is_clamped() {
        let vp = VirtualParams {
            k_i: 1e-3,
            integral_step_limit_mm: 0.2,
            ..VirtualParams::table1()
        };
        let mut vc = VirtualController::new(vp);
        let mut last = VirtualTerms::zero();
        for _ in 0..10_000 {
            last = vc.step_terms(&Pose::new(100.0, -100.0, 0.5), 0.0, 0.01);
        }
        assert!((last.integral.x - 0.2).abs() < 1e-12, "{:?}", last.integral);
        assert!((last.integral.y + 0.2).abs() < 1e-12);
        assert!((last.integral.z - 0.2 / vp.attitude_scale_mm).abs() < 1e-12);
    }

    /// Open loop: the same smooth error signal fed at 1 ms and 10 ms ticks gives
    /// (almost) the same accumulated output in mm after 1 s.
    #[test]
    fn accumulated_output_barely_depends_on_the_tick() {
        let vp = VirtualParams {
            k_i: 1e-3, // make the integral visible
            ..VirtualParams::table1()
        };
        let err = |t: f64| {
            Pose::new(
                40.0 * (-2.0 * t).exp(),
                -25.0 * (1.0 + 0.5 * (3.0 * t).cos()),
                0.2 * (-t).exp(),
            )
        };
        let run = |dt: f64| {
            let mut vc = VirtualController::new(vp);
            let n = (1.0 / dt).round() as usize;
            let mut sum = Pose::zeros();
            for k in 0..n {
                sum += vc.step(&err(k as f64 * dt), 60.0, dt);
            }
            sum
        };
        let fine = run(0.001);
        let coarse = run(0.01);
        for j in 0..3 {
            let rel = (fine[j] - coarse[j]).abs() / fine[j].abs();
            assert!(rel < 0.03, "component {j}: {} vs {}", fine[j], coarse[j]);
        }
    }

    #[test]
    fn reset_clears_the_state() {
        let vp = VirtualParams::table1();
        let mut vc = VirtualController::new(vp);
        let e = Pose::new(5.0, 3.0, 0.1);
        let first = vc.step(&e, 20.0, 0.001);
        vc.step(&Pose::new(50.0, 1.0, 0.0), 20.0, 0.001);
        assert!(vc.integral().norm() > 0.0);
        vc.reset();
        assert_eq!(vc.integral(), Pose::zeros());
        assert_eq!(vc.step(&e, 20.0, 0.001), first);
    }

    #[test]
    fn unusable_inputs_give_zero_and_keep_the_state() {
        let mut vc = VirtualController::new(VirtualParams::table1());
        let e = Pose::new(5.0, 3.0, 0.1);
        vc.step(&e, 20.0, 0.001);
        let saved = vc.clone();
        let nan = Pose::new(f64::NAN, 0.0, 0.0);
        assert_eq!(vc.step(&nan, 20.0, 0.001), Pose::zeros());
        assert_eq!(vc.step(&e, f64::NAN, 0.001), Pose::zeros());
        assert_eq!(vc.step(&e, f64::INFINITY, 0.001), Pose::zeros());
        assert_eq!(vc.step(&e, 20.0, 0.0), Pose::zeros());
        assert_eq!(vc.step(&e, 20.0, -1.0), Pose::zeros());
        assert_eq!(vc.step(&e, 20.0, f64::NAN), Pose::zeros());
        assert_eq!(vc.integral(), saved.integral());
        let mut fresh = saved.clone();
        assert_eq!(vc.step(&e, 20.0, 0.001), fresh.step(&e, 20.0, 0.001));
    }

    proptest! {
        #[test]
        fn finite_inputs_give_finite_bounded_steps(
            e0 in prop::array::uniform3(-1e5f64..1e5),
            e1 in prop::array::uniform3(-1e5f64..1e5),
            v in -10.0f64..1e4,
            dt in 1e-6f64..0.1,
            table5 in any::<bool>(),
        ) {
            let vp = if table5 { VirtualParams::table5() } else { VirtualParams::table1() };
            let mut vc = VirtualController::new(vp);
            let mut a = Pose::from(e0);
            a.z = a.z.clamp(-3.2, 3.2);
            let mut b = Pose::from(e1);
            b.z = b.z.clamp(-3.2, 3.2);
            let r = dt / vp.iteration_period_s;
            let l = vp.attitude_scale_mm;
            let eta_max = vp.eta_0 + vp.eta_p;
            let scale = Pose::new(1.0, 1.0, l);
            let mut prev = a;
            for e in [a, b, a] {
                let s = vc.step(&e, v, dt);
                for j in 0..3 {
                    prop_assert!(s[j].is_finite());
                    let bound = vp.k_p * vp.mu
                        * (r * eta_max * (e[j] * scale[j]).abs() + ((e[j] - prev[j]) * scale[j]).abs())
                        + r * (vp.integral_step_limit_mm + vp.k_s);
                    prop_assert!((s[j] * scale[j]).abs() <= bound * (1.0 + 1e-9) + 1e-12,
                        "component {} step {} bound {}", j, s[j] * scale[j], bound);
                }
                prev = e;
            }
            prop_assert!(vc.integral().iter().all(|x| x.is_finite()));
        }
    }
}
