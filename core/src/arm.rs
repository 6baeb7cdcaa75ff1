//! Planar N-joint kinematics (Fig. 1b, eq. 1): forward kinematics, the 3 x N
//! Jacobian, critical points (Fig. 7a) and their 2 x N Jacobians, joint limits.
//!
//! `phi_k = theta_1 + ... + theta_k`, `O_0 = (0, 0)`,
//! `O_k = O_{k-1} + l_k (cos phi_k, sin phi_k)`, `X = (O_n.x, O_n.y, phi_n)`.

use crate::types::*;
use thiserror::Error;

/// Why an arm description was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArmError {
    /// Joint count outside [`MIN_JOINTS`]..=[`MAX_JOINTS`].
    #[error("an arm needs {min} to {max} joints, got {got}")]
    JointCount { got: usize, min: usize, max: usize },
    /// A link length that is not a positive finite number of mm.
    #[error("link {index} has length {length} mm; lengths must be finite and > 0")]
    LinkLength { index: usize, length: f64 },
    /// A joint limit pair that is not `min < max`, or a velocity limit that is not > 0.
    #[error(
        "joint {index}: limits [{min}, {max}] rad, velocity limit {max_velocity} rad/s are not valid"
    )]
    Limits {
        index: usize,
        min: f64,
        max: f64,
        max_velocity: f64,
    },
}

/// Link lengths of a planar arm, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmModel {
    n: usize,
    lengths: [f64; MAX_JOINTS],
}

/// Joint origins `O_0 .. O_n` (`O_n` is the end-effector), mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames {
    n: usize,
    points: [Point; MAX_JOINTS + 1],
    /// Absolute link angles `phi_1 .. phi_n`, rad.
    phis: [f64; MAX_JOINTS],
}

impl Frames {
    /// Number of links.
    pub fn links(&self) -> usize {
        self.n
    }
    /// `O_0 ..= O_n`.
    pub fn points(&self) -> &[Point] {
        &self.points[..=self.n]
    }
    /// `O_k` (0 is the base, `n` the end-effector).
    pub fn origin(&self, k: usize) -> Point {
        self.points[k]
    }
    /// End-effector position `O_n`.
    pub fn end_effector(&self) -> Point {
        self.points[self.n]
    }
    /// End-effector pose `(x, y, phi_n)`.
    pub fn pose(&self) -> Pose {
        let e = self.end_effector();
        Pose::new(
            e.x,
            e.y,
            if self.n == 0 {
                0.0
            } else {
                self.phis[self.n - 1]
            },
        )
    }
    /// Segment of link `k` (1-based, as the paper numbers links): `(O_{k-1}, O_k)`.
    pub fn link(&self, k: usize) -> (Point, Point) {
        (self.points[k - 1], self.points[k])
    }
}

/// A critical point on a link (Fig. 7a): its position and the link it lies on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalPoint {
    /// Position, mm.
    pub position: Point,
    /// Link index, 1-based (the point moves with joints `1..=link`).
    pub link: usize,
}

impl ArmModel {
    /// An arm with the given link lengths (mm), 3 to 12 links.
    pub fn new(lengths: &[f64]) -> Result<Self, ArmError> {
        if !(MIN_JOINTS..=MAX_JOINTS).contains(&lengths.len()) {
            return Err(ArmError::JointCount {
                got: lengths.len(),
                min: MIN_JOINTS,
                max: MAX_JOINTS,
            });
        }
        let mut l = [0.0; MAX_JOINTS];
        for (i, &len) in lengths.iter().enumerate() {
            if !(len.is_finite() && len > 0.0) {
                return Err(ArmError::LinkLength {
                    index: i,
                    length: len,
                });
            }
            l[i] = len;
        }
        Ok(Self {
            n: lengths.len(),
            lengths: l,
        })
    }

    /// Table 2's true arm: six links of 150 mm.
    pub fn paper() -> Self {
        Self {
            n: 6,
            lengths: pad(&[150.0; 6]),
        }
    }

    /// Table 2's model with length errors `l^_p` (140, 150, 160, 141, 155, 149) mm.
    pub fn paper_perturbed() -> Self {
        Self {
            n: 6,
            lengths: pad(&[140.0, 150.0, 160.0, 141.0, 155.0, 149.0]),
        }
    }

    /// Number of joints (= links).
    pub fn joints(&self) -> usize {
        self.n
    }

    /// Link lengths, mm.
    pub fn lengths(&self) -> &[f64] {
        &self.lengths[..self.n]
    }

    /// Total reach `sum l_p`, mm.
    pub fn reach(&self) -> f64 {
        self.lengths().iter().sum()
    }

    /// Forward kinematics: all joint origins.
    pub fn frames(&self, q: &Joints) -> Frames {
        let mut points = [Point::zeros(); MAX_JOINTS + 1];
        let mut phis = [0.0; MAX_JOINTS];
        let mut phi = 0.0;
        for k in 0..self.n {
            phi += q[k];
            phis[k] = phi;
            points[k + 1] = points[k] + self.lengths[k] * Point::new(phi.cos(), phi.sin());
        }
        Frames {
            n: self.n,
            points,
            phis,
        }
    }

    /// End-effector pose `X = (x, y, Psi)`.
    pub fn pose(&self, q: &Joints) -> Pose {
        self.frames(q).pose()
    }

    /// The 3 x N Jacobian of `X`: column i is `(-(y - O_{i-1}.y), x - O_{i-1}.x, 1)`.
    pub fn jacobian(&self, frames: &Frames) -> Jacobian {
        let e = frames.end_effector();
        let mut j = Jacobian::zeros();
        for i in 0..self.n {
            let o = frames.points[i];
            j[(0, i)] = -(e.y - o.y);
            j[(1, i)] = e.x - o.x;
            j[(2, i)] = 1.0;
        }
        j
    }

    /// The 2 x N Jacobian of a point `p` attached to link `link` (1-based):
    /// columns `(-(p.y - O_{i-1}.y), p.x - O_{i-1}.x)` for joints `i <= link`, 0 after.
    pub fn point_jacobian(&self, frames: &Frames, link: usize, p: Point) -> PointJacobian {
        let mut j = PointJacobian::zeros();
        for i in 0..link.min(self.n) {
            let o = frames.points[i];
            j[(0, i)] = -(p.y - o.y);
            j[(1, i)] = p.x - o.x;
        }
        j
    }

    /// The critical points: five per link at fractions 1/5 .. 5/5 of its length.
    /// Writes `5 n` points into `out` and returns how many.
    pub fn critical_points(
        &self,
        frames: &Frames,
        out: &mut [CriticalPoint; CRITICAL_POINTS_PER_LINK * MAX_JOINTS],
    ) -> usize {
        let mut c = 0;
        for k in 1..=self.n {
            let (a, b) = frames.link(k);
            for s in 1..=CRITICAL_POINTS_PER_LINK {
                let f = s as f64 / CRITICAL_POINTS_PER_LINK as f64;
                out[c] = CriticalPoint {
                    position: a + (b - a) * f,
                    link: k,
                };
                c += 1;
            }
        }
        c
    }
}

/// Smallest distance from any link of the arm at `frames` to any obstacle surface, mm.
pub fn clearance(frames: &Frames, obstacles: &[Obstacle]) -> f64 {
    nearest_pair(frames, obstacles).0
}

/// The smallest link-to-obstacle-surface distance (mm), with its link (1-based) and
/// obstacle index; `(inf, 0, 0)` without obstacles.
pub fn nearest_pair(frames: &Frames, obstacles: &[Obstacle]) -> (f64, usize, usize) {
    let mut best = (f64::INFINITY, 0, 0);
    for k in 1..=frames.links() {
        let (a, b) = frames.link(k);
        for (j, o) in obstacles.iter().enumerate() {
            let d = crate::geometry::segment_point_distance(a, b, o.centre) - o.radius;
            if d < best.0 {
                best = (d, k, j);
            }
        }
    }
    best
}

fn pad(l: &[f64]) -> [f64; MAX_JOINTS] {
    let mut out = [0.0; MAX_JOINTS];
    out[..l.len()].copy_from_slice(l);
    out
}

/// Builds a [`Joints`] from a slice (missing entries zero, extra entries refused).
pub fn joints_from(values: &[f64]) -> Result<Joints, ArmError> {
    if values.len() > MAX_JOINTS {
        return Err(ArmError::JointCount {
            got: values.len(),
            min: MIN_JOINTS,
            max: MAX_JOINTS,
        });
    }
    let mut q = Joints::zeros();
    for (i, v) in values.iter().enumerate() {
        q[i] = *v;
    }
    Ok(q)
}

/// Joint position and velocity limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Joints in use.
    pub n: usize,
    /// Lower position limit per joint, rad. Typical: -2.9.
    pub min: Joints,
    /// Upper position limit per joint, rad. Typical: 2.9.
    pub max: Joints,
    /// Speed limit per joint, rad/s. Typical: 2.0.
    pub max_velocity: Joints,
}

impl JointLimits {
    /// The same limits on every joint.
    pub fn uniform(n: usize, min: f64, max: f64, max_velocity: f64) -> Result<Self, ArmError> {
        if !(MIN_JOINTS..=MAX_JOINTS).contains(&n) {
            return Err(ArmError::JointCount {
                got: n,
                min: MIN_JOINTS,
                max: MAX_JOINTS,
            });
        }
        let mut l = Self {
            n,
            min: Joints::zeros(),
            max: Joints::zeros(),
            max_velocity: Joints::zeros(),
        };
        for i in 0..n {
            l.min[i] = min;
            l.max[i] = max;
            l.max_velocity[i] = max_velocity;
        }
        l.validate()?;
        Ok(l)
    }

    /// Checks `min < max` and `max_velocity > 0`, all finite, for each joint in use.
    pub fn validate(&self) -> Result<(), ArmError> {
        for i in 0..self.n {
            let (lo, hi, v) = (self.min[i], self.max[i], self.max_velocity[i]);
            if !(lo.is_finite() && hi.is_finite() && v.is_finite() && lo < hi && v > 0.0) {
                return Err(ArmError::Limits {
                    index: i,
                    min: lo,
                    max: hi,
                    max_velocity: v,
                });
            }
        }
        Ok(())
    }

    /// The command reached from `q` by `dq` in `dt` seconds, limited to the velocity
    /// and position limits. Non-finite entries of `dq` are treated as 0 (hold).
    /// Returns the command and whether anything was clamped.
    pub fn clamp_step(&self, q: &Joints, dq: &Joints, dt: f64) -> (Joints, bool) {
        let mut out = Joints::zeros();
        let mut clamped = false;
        for i in 0..self.n {
            let vmax = self.max_velocity[i] * dt;
            let mut d = if dq[i].is_finite() { dq[i] } else { 0.0 };
            if d > vmax {
                d = vmax;
                clamped = true;
            } else if d < -vmax {
                d = -vmax;
                clamped = true;
            }
            let mut t = q[i] + d;
            if t > self.max[i] {
                t = self.max[i];
                clamped = true;
            } else if t < self.min[i] {
                t = self.min[i];
                clamped = true;
            }
            out[i] = if t.is_finite() {
                t
            } else {
                q[i].clamp(self.min[i], self.max[i])
            };
        }
        (out, clamped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q0() -> Joints {
        joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).unwrap()
    }

    #[test]
    fn straight_arm_reaches_sum_of_lengths() {
        let arm = ArmModel::paper();
        let p = arm.pose(&Joints::zeros());
        assert!((p.x - 900.0).abs() < 1e-9 && p.y.abs() < 1e-9 && p.z.abs() < 1e-12);
        assert_eq!(arm.reach(), 900.0);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for arm in [
            ArmModel::paper(),
            ArmModel::paper_perturbed(),
            ArmModel::new(&[100.0, 80.0, 60.0]).unwrap(),
        ] {
            let q = q0();
            let j = arm.jacobian(&arm.frames(&q));
            let h = 1e-6;
            for i in 0..arm.joints() {
                let mut qp = q;
                let mut qm = q;
                qp[i] += h;
                qm[i] -= h;
                let fd = (arm.pose(&qp) - arm.pose(&qm)) / (2.0 * h);
                for r in 0..3 {
                    assert!(
                        (fd[r] - j[(r, i)]).abs() < 1e-5,
                        "J[{r},{i}] = {} vs fd {}",
                        j[(r, i)],
                        fd[r]
                    );
                }
            }
            for i in arm.joints()..MAX_JOINTS {
                assert_eq!(j.column(i).norm(), 0.0);
            }
        }
    }

    #[test]
    fn critical_point_jacobian_matches_finite_differences() {
        let arm = ArmModel::paper_perturbed();
        let q = q0();
        let f = arm.frames(&q);
        let mut cps = [CriticalPoint {
            position: Point::zeros(),
            link: 0,
        }; CRITICAL_POINTS_PER_LINK * MAX_JOINTS];
        let n = arm.critical_points(&f, &mut cps);
        assert_eq!(n, 30);
        let h = 1e-6;
        for (ci, cp) in cps[..n].iter().enumerate() {
            let jc = arm.point_jacobian(&f, cp.link, cp.position);
            for i in 0..arm.joints() {
                let mut qp = q;
                let mut qm = q;
                qp[i] += h;
                qm[i] -= h;
                let mut a = [CriticalPoint {
                    position: Point::zeros(),
                    link: 0,
                }; CRITICAL_POINTS_PER_LINK * MAX_JOINTS];
                let mut b = a;
                arm.critical_points(&arm.frames(&qp), &mut a);
                arm.critical_points(&arm.frames(&qm), &mut b);
                let fd = (a[ci].position - b[ci].position) / (2.0 * h);
                assert!((fd - jc.column(i)).norm() < 1e-5, "cp {ci} joint {i}");
            }
        }
        // The last critical point of the last link is the end-effector.
        assert!((cps[n - 1].position - f.end_effector()).norm() < 1e-12);
    }

    #[test]
    fn bad_arms_are_refused_with_the_numbers() {
        assert_eq!(
            ArmModel::new(&[1.0, 2.0]),
            Err(ArmError::JointCount {
                got: 2,
                min: 3,
                max: 12
            })
        );
        assert!(matches!(
            ArmModel::new(&[1.0, -2.0, 3.0]),
            Err(ArmError::LinkLength { index: 1, .. })
        ));
        assert!(matches!(
            ArmModel::new(&[1.0, f64::NAN, 3.0]),
            Err(ArmError::LinkLength { index: 1, .. })
        ));
        assert!(ArmModel::new(&[10.0; 13]).is_err());
    }

    #[test]
    fn clamp_step_respects_limits_and_refuses_nan() {
        let lim = JointLimits::uniform(3, -1.0, 1.0, 2.0).unwrap();
        let q = joints_from(&[0.9, 0.0, -0.5]).unwrap();
        let dq = joints_from(&[0.5, f64::NAN, -0.001]).unwrap();
        let (c, clamped) = lim.clamp_step(&q, &dq, 0.01);
        assert!(clamped);
        assert!((c[0] - 0.92).abs() < 1e-12); // velocity limit 2 rad/s * 10 ms
        assert_eq!(c[1], 0.0); // NaN -> hold
        assert!((c[2] + 0.501).abs() < 1e-12);
    }
}
