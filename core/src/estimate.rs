//! Short-window estimates of a tracked body's pose and velocity from noisy,
//! slower observations, extrapolated to any tick time.
//!
//! Each estimate is a least-squares straight line `x(t) = a + b (t - t_mean)` over
//! the last [`WINDOW`] observations (per coordinate; the attitude is unwrapped
//! first). The fit is made once per observation ([`TrackEstimator::push`]); each tick
//! only evaluates it ([`TrackEstimator::at`]). At 50 Hz and 0.5 mm noise the
//! velocity noise is about 3 mm/s and the lag for uniform motion is zero.
//! Nothing here allocates.

use crate::types::*;

/// Observations kept per body.
pub const WINDOW: usize = 16;

/// Pose and velocity estimate of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackEstimator {
    t: [f64; WINDOW],
    x: [Pose; WINDOW],
    head: usize,
    len: usize,
    fit_t: f64,
    fit_a: Pose,
    fit_b: Pose,
}

impl Default for TrackEstimator {
    fn default() -> Self {
        Self {
            t: [0.0; WINDOW],
            x: [Pose::zeros(); WINDOW],
            head: 0,
            len: 0,
            fit_t: 0.0,
            fit_a: Pose::zeros(),
            fit_b: Pose::zeros(),
        }
    }
}

impl TrackEstimator {
    /// Forgets everything.
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// Observations held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No observation yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Time of the newest observation, s.
    pub fn last_time(&self) -> Option<f64> {
        (self.len > 0).then(|| self.t[(self.head + WINDOW - 1) % WINDOW])
    }

    /// Adds an observation at `t` (s, increasing). Non-finite or out-of-order
    /// observations are ignored (returns false).
    pub fn push(&mut self, t: f64, pose: Pose) -> bool {
        if !(t.is_finite() && pose.iter().all(|v| v.is_finite())) {
            return false;
        }
        let mut pose = pose;
        if let Some(last_t) = self.last_time() {
            if t <= last_t {
                return false;
            }
            let last = self.x[(self.head + WINDOW - 1) % WINDOW];
            pose.z = last.z + wrap_angle(pose.z - last.z);
        }
        self.t[self.head] = t;
        self.x[self.head] = pose;
        self.head = (self.head + 1) % WINDOW;
        self.len = (self.len + 1).min(WINDOW);
        self.refit();
        true
    }

    fn refit(&mut self) {
        let n = self.len as f64;
        let idx = |k: usize| (self.head + WINDOW - self.len + k) % WINDOW;
        let tm = (0..self.len).map(|k| self.t[idx(k)]).sum::<f64>() / n;
        let mut xm = Pose::zeros();
        for k in 0..self.len {
            xm += self.x[idx(k)];
        }
        xm /= n;
        let (mut stt, mut stx) = (0.0, Pose::zeros());
        for k in 0..self.len {
            let dt = self.t[idx(k)] - tm;
            stt += dt * dt;
            stx += (self.x[idx(k)] - xm) * dt;
        }
        self.fit_t = tm;
        self.fit_a = xm;
        self.fit_b = if stt > 0.0 { stx / stt } else { Pose::zeros() };
    }

    /// Estimated pose and velocity at `t` (attitude wrapped), or `None` before the
    /// first observation.
    pub fn at(&self, t: f64) -> Option<(Pose, Pose)> {
        if self.len == 0 {
            return None;
        }
        let mut p = self.fit_a + self.fit_b * (t - self.fit_t);
        p.z = wrap_angle(p.z);
        Some((p, self.fit_b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Noise;

    #[test]
    fn uniform_motion_is_recovered_and_extrapolated() {
        let mut e = TrackEstimator::default();
        assert!(e.at(0.0).is_none());
        for k in 0..40 {
            let t = k as f64 * 0.02;
            assert!(e.push(t, Pose::new(10.0 + 63.0 * t, -5.0 * t, 3.1 + 0.2 * t)));
        }
        let (p, v) = e.at(1.0).unwrap();
        assert!(
            (p - Pose::new(73.0, -5.0, wrap_angle(3.3))).norm() < 1e-9,
            "{p:?}"
        );
        assert!((v - Pose::new(63.0, -5.0, 0.2)).norm() < 1e-9);
    }

    #[test]
    fn noise_is_averaged_and_bad_input_ignored() {
        let mut e = TrackEstimator::default();
        let mut n = Noise::new(3);
        let mut worst_v: f64 = 0.0;
        for k in 0..500 {
            let t = k as f64 * 0.02;
            let q = n.point(0.5);
            e.push(t, Pose::new(30.0 * t + q.x, q.y, 0.0));
            if k > WINDOW {
                let (_, v) = e.at(t).unwrap();
                worst_v = worst_v.max((v.x - 30.0).abs()).max(v.y.abs());
            }
        }
        assert!(worst_v < 15.0, "velocity error {worst_v} mm/s");
        assert!(!e.push(f64::NAN, Pose::zeros()));
        assert!(!e.push(0.5, Pose::zeros()), "out of order");
        assert!(!e.push(20.0, Pose::new(f64::INFINITY, 0.0, 0.0)));
    }
}
