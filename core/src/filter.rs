//! The spline filter (eqs. 12-13; ISO 16610-22, open profile): `(I + beta^4 Q) w = z`.

/// `beta = 1 / (2 sin(pi dx / lambda_c))` (eq. 13).
pub fn beta(dx: f64, cutoff: f64) -> f64 {
    1.0 / (2.0 * (std::f64::consts::PI * dx / cutoff).sin())
}
