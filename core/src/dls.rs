//! Damped least squares (eqs. 1, 4): `dTheta = J^T (J J^T + lambda I)^-1 dX`, and the
//! null-space term of eq. 29, `(I - J* J) g = g - J^T A^-1 (J g)`.
//!
//! **Attitude scaling.** The rows of `J` mix mm and rad (`diag(J J^T)` is about
//! 1e5 mm^2 for position against 6 for attitude), so one `lambda` cannot suit both.
//! We solve in scaled task coordinates: the attitude row of `J` and of `dX` are
//! multiplied by [`DlsParams::attitude_scale_mm`] (a characteristic length, 150 mm,
//! one link), so all three rows are in mm. The solution is the same as weighting the
//! attitude error by that length in the least-squares cost.
//!
//! **Adaptive damping** (least-singular-value form, Maciejewski & Klein / Chiaverini):
//! with `sigma_min` the smallest singular value of the scaled `J`,
//! `lambda = lambda_min + lambda_max (1 - (sigma_min / epsilon)^2)` when
//! `sigma_min < epsilon`, else `lambda_min`. Away from singularities the solution is
//! (almost) the exact pseudo-inverse; near one the damping grows smoothly and bounds
//! the joint step.
//!
//! `A = J J^T + lambda I` is 3 x 3 SPD and is factored in closed form (Cholesky);
//! nothing here touches the heap.

use crate::types::*;
use nalgebra::{Matrix3, Vector3};

/// Parameters of the damped least-squares solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsParams {
    /// Length that turns attitude (rad) into mm in the task space, mm. Typical: 150.
    pub attitude_scale_mm: f64,
    /// Damping always applied, mm^2. Typical: 1.
    pub lambda_min: f64,
    /// Extra damping reached at a singularity, mm^2. Typical: 2500.
    pub lambda_max: f64,
    /// Smallest singular value below which damping grows, mm. Typical: 50.
    pub epsilon: f64,
}

impl Default for DlsParams {
    fn default() -> Self {
        Self {
            attitude_scale_mm: 150.0,
            lambda_min: 1.0,
            lambda_max: 2500.0,
            epsilon: 50.0,
        }
    }
}

/// A factored DLS problem for one Jacobian: solve any number of task steps and
/// project any number of null-space gradients with it.
#[derive(Debug, Clone, Copy)]
pub struct Dls {
    j: Jacobian,
    /// Lower Cholesky factor of `A = J J^T + lambda I` (scaled task space).
    l: Matrix3<f64>,
    lambda: f64,
    sigma_min: f64,
    scale: f64,
}

impl Dls {
    /// Factors `A` for the Jacobian `j` (unscaled: rows x mm, y mm, Psi rad).
    pub fn new(j: &Jacobian, p: &DlsParams) -> Self {
        let mut js = *j;
        for c in 0..MAX_JOINTS {
            js[(2, c)] *= p.attitude_scale_mm;
        }
        let jjt: Matrix3<f64> = js * js.transpose();
        let (lambda, sigma_min) = damping_of(&jjt, p);
        let a = jjt + Matrix3::identity() * lambda;
        Self {
            j: js,
            l: cholesky3(&a),
            lambda,
            sigma_min,
            scale: p.attitude_scale_mm,
        }
    }

    /// The damping used, mm^2.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Smallest singular value of the scaled Jacobian, mm.
    pub fn sigma_min(&self) -> f64 {
        self.sigma_min
    }

    /// `dTheta = J* dX` (eq. 4) for a task step `dx = (dx mm, dy mm, dPsi rad)`.
    pub fn solve(&self, dx: &Pose) -> Joints {
        let ds = Vector3::new(dx.x, dx.y, dx.z * self.scale);
        let y = chol_solve(&self.l, &ds);
        self.j.transpose() * y
    }

    /// `(I - J* J) g` (eq. 29), computed as `g - J^T A^-1 (J g)`: the part of the
    /// joint motion `g` that leaves the end-effector (nearly) still.
    pub fn project_null(&self, g: &Joints) -> Joints {
        let jg = self.j * g;
        g - self.j.transpose() * chol_solve(&self.l, &jg)
    }
}

/// The adaptive damping `lambda` (mm^2) and `sigma_min` (mm) of an already scaled
/// Jacobian `js` (attitude row times [`DlsParams::attitude_scale_mm`]).
pub fn damping(js: &Jacobian, p: &DlsParams) -> (f64, f64) {
    damping_of(&(js * js.transpose()), p)
}

fn damping_of(jjt: &Matrix3<f64>, p: &DlsParams) -> (f64, f64) {
    let sigma_min = smallest_eigenvalue_sym3(jjt).max(0.0).sqrt();
    let mut lambda = p.lambda_min;
    if sigma_min < p.epsilon && p.epsilon > 0.0 {
        let r = sigma_min / p.epsilon;
        lambda += p.lambda_max * (1.0 - r * r);
    }
    (lambda, sigma_min)
}

/// Cholesky factor of a 3 x 3 SPD matrix (lower triangular). Non-positive pivots
/// are floored at a tiny value so the solve stays finite.
fn cholesky3(a: &Matrix3<f64>) -> Matrix3<f64> {
    let tiny = 1e-300;
    let l00 = a[(0, 0)].max(tiny).sqrt();
    let l10 = a[(1, 0)] / l00;
    let l20 = a[(2, 0)] / l00;
    let l11 = (a[(1, 1)] - l10 * l10).max(tiny).sqrt();
    let l21 = (a[(2, 1)] - l20 * l10) / l11;
    let l22 = (a[(2, 2)] - l20 * l20 - l21 * l21).max(tiny).sqrt();
    Matrix3::new(l00, 0.0, 0.0, l10, l11, 0.0, l20, l21, l22)
}

/// Solves `L L^T x = b`.
fn chol_solve(l: &Matrix3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    let y0 = b.x / l[(0, 0)];
    let y1 = (b.y - l[(1, 0)] * y0) / l[(1, 1)];
    let y2 = (b.z - l[(2, 0)] * y0 - l[(2, 1)] * y1) / l[(2, 2)];
    let x2 = y2 / l[(2, 2)];
    let x1 = (y1 - l[(2, 1)] * x2) / l[(1, 1)];
    let x0 = (y0 - l[(1, 0)] * x1 - l[(2, 0)] * x2) / l[(0, 0)];
    Vector3::new(x0, x1, x2)
}

/// Smallest eigenvalue of a symmetric 3 x 3 matrix, closed form (trigonometric
/// solution of the characteristic cubic).
pub fn smallest_eigenvalue_sym3(a: &Matrix3<f64>) -> f64 {
    let p1 = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    let q = a.trace() / 3.0;
    if p1 <= 1e-30 * (q * q).max(1e-300) {
        return a[(0, 0)].min(a[(1, 1)]).min(a[(2, 2)]);
    }
    let p2 = (a[(0, 0)] - q).powi(2) + (a[(1, 1)] - q).powi(2) + (a[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = (a - Matrix3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{ArmModel, joints_from};
    use nalgebra::SymmetricEigen;

    fn q0() -> Joints {
        joints_from(&[0.3, 0.3, 0.6, 0.5, 0.5, 0.8]).unwrap()
    }

    #[test]
    fn smallest_eigenvalue_matches_nalgebra() {
        let m = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 1.0);
        let e = SymmetricEigen::new(m).eigenvalues.min();
        assert!((smallest_eigenvalue_sym3(&m) - e).abs() < 1e-10);
        let d = Matrix3::from_diagonal(&Vector3::new(3.0, 1.0, 2.0));
        assert_eq!(smallest_eigenvalue_sym3(&d), 1.0);
    }

    #[test]
    fn dls_step_matches_the_dense_formula() {
        let arm = ArmModel::paper();
        let j = arm.jacobian(&arm.frames(&q0()));
        let p = DlsParams::default();
        let dls = Dls::new(&j, &p);
        let dx = Pose::new(1.0, -2.0, 0.01);
        let dq = dls.solve(&dx);
        // Dense reference with nalgebra's inverse on the scaled problem.
        let s = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, p.attitude_scale_mm));
        let js = s * j;
        let a = js * js.transpose() + Matrix3::identity() * dls.lambda();
        let reference = js.transpose() * a.try_inverse().unwrap() * (s * dx);
        assert!((dq - reference).norm() < 1e-12);
        // Away from singularity the step reproduces the task motion to first order.
        let moved = j * dq;
        assert!((moved - dx).norm() < 0.05 * dx.norm());
    }

    #[test]
    fn damping_grows_near_singularity() {
        let arm = ArmModel::paper();
        let p = DlsParams::default();
        let straight = Dls::new(&arm.jacobian(&arm.frames(&Joints::zeros())), &p);
        let bent = Dls::new(&arm.jacobian(&arm.frames(&q0())), &p);
        assert!(
            straight.sigma_min() < 1e-3,
            "sigma_min {}",
            straight.sigma_min()
        );
        assert!((straight.lambda() - (p.lambda_min + p.lambda_max)).abs() < 1e-3);
        assert!(bent.lambda() < straight.lambda());
        // Even at the singularity the step is finite and bounded.
        let dq = straight.solve(&Pose::new(10.0, 0.0, 0.0));
        assert!(dq.iter().all(|v| v.is_finite()) && dq.norm() < 1.0);
    }

    #[test]
    fn null_space_term_leaves_end_effector_still_to_first_order() {
        let arm = ArmModel::paper();
        let q = q0();
        let p = DlsParams {
            lambda_min: 1e-6,
            ..DlsParams::default()
        };
        let j = arm.jacobian(&arm.frames(&q));
        let dls = Dls::new(&j, &p);
        let g = joints_from(&[0.3, -0.2, 0.5, 0.1, -0.4, 0.2]).unwrap();
        let pg = dls.project_null(&g);
        assert!(
            pg.norm() > 0.1 * g.norm(),
            "projection should keep most of g"
        );
        let jpg = j * pg;
        assert!(
            jpg.norm() < 1e-6 * (j * g).norm(),
            "J (I - J*J) g = {jpg:?}"
        );
        // Numerically: a small null-space motion moves the end-effector second order only.
        let eps = 1e-4;
        let moved = arm.pose(&(q + pg * eps)) - arm.pose(&q);
        assert!(moved.norm() < 1e-5, "moved {moved:?}");
    }
}
