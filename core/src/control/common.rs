//! The common method (eq. 5): `dX_r = mu (X_obj - X)`, `mu = K Delta T`.
//!
//! The paper applies eq. 5 once per iteration of period `Delta T`. A tick of `dt`
//! seconds takes the fraction `dt / Delta T` of that step,
//! `dX_r = mu (dt / Delta T) (X_obj - X)`, so the closed loop is the same first-order
//! system `de/dt = -(mu / Delta T) e = -K e` whatever the tick rate.

use crate::types::Pose;

/// Parameters of the common method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommonParams {
    /// Gain per paper iteration, dimensionless. Simulation 1: 0.048.
    pub mu: f64,
    /// The paper's iteration period `Delta T`, s. Typical: 0.01.
    pub iteration_period_s: f64,
}

impl Default for CommonParams {
    fn default() -> Self {
        Self {
            mu: 0.048,
            iteration_period_s: 0.01,
        }
    }
}

impl CommonParams {
    /// `dX_r` for a tick of `dt` s (eq. 5, scaled by `dt / Delta T`).
    ///
    /// `error = X_obj - X` (mm, mm, rad, attitude already wrapped). A non-finite
    /// error, `dt <= 0` or non-finite, or an unusable `Delta T` gives a zero step.
    /// Bound: `|dX_r,j| = mu (dt / Delta T) |e_j|` exactly.
    pub fn step(&self, error: &Pose, dt: f64) -> Pose {
        let usable = dt.is_finite()
            && dt > 0.0
            && self.iteration_period_s.is_finite()
            && self.iteration_period_s > 0.0
            && error.iter().all(|v| v.is_finite());
        if !usable {
            return Pose::zeros();
        }
        let out = error * (self.mu * dt / self.iteration_period_s);
        if out.iter().all(|v| v.is_finite()) {
            out
        } else {
            Pose::zeros()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn one_paper_iteration_is_mu_times_the_error() {
        let p = CommonParams::default();
        let e = Pose::new(10.0, -4.0, 0.2);
        let s = p.step(&e, p.iteration_period_s);
        assert!((s - e * 0.048).norm() < 1e-15, "{s:?}");
    }

    #[test]
    fn tick_takes_its_fraction_of_the_iteration() {
        let p = CommonParams::default();
        let e = Pose::new(10.0, -4.0, 0.2);
        let ten_ticks = p.step(&e, 0.001) * 10.0;
        assert!((ten_ticks - p.step(&e, 0.01)).norm() < 1e-15);
        assert!((p.step(&e, 0.001) - e * 0.0048).norm() < 1e-15);
    }

    #[test]
    fn unusable_inputs_give_a_zero_step() {
        let p = CommonParams::default();
        let e = Pose::new(1.0, 2.0, 0.1);
        assert_eq!(p.step(&Pose::new(f64::NAN, 0.0, 0.0), 0.001), Pose::zeros());
        assert_eq!(
            p.step(&Pose::new(f64::INFINITY, 0.0, 0.0), 0.001),
            Pose::zeros()
        );
        assert_eq!(p.step(&e, 0.0), Pose::zeros());
        assert_eq!(p.step(&e, -0.001), Pose::zeros());
        assert_eq!(p.step(&e, f64::NAN), Pose::zeros());
        let bad = CommonParams {
            iteration_period_s: 0.0,
            ..p
        };
        assert_eq!(bad.step(&e, 0.001), Pose::zeros());
    }

    proptest! {
        #[test]
        fn finite_inputs_give_finite_bounded_steps(
            x in -1e6f64..1e6, y in -1e6f64..1e6, a in -4.0f64..4.0, dt in 1e-6f64..0.1
        ) {
            let p = CommonParams::default();
            let e = Pose::new(x, y, a);
            let s = p.step(&e, dt);
            let r = dt / p.iteration_period_s;
            for j in 0..3 {
                prop_assert!(s[j].is_finite());
                prop_assert!(s[j].abs() <= p.mu * r * e[j].abs() * (1.0 + 1e-12));
                // The step points at the target.
                prop_assert!(s[j] * e[j] >= 0.0);
            }
        }
    }
}
