//! The similarity degree SSI (eq. 31).

use crate::types::Point;

/// Similarity between a predicted and a true path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ssi {
    /// Mean of `SSI_j` over the predicted points (eq. 31's SSI).
    pub mean: f64,
    /// `SSI_k` of the last predicted point.
    pub last: f64,
}

/// `SSI_j = max(0, 1 - (d_j / r_s)^2)` with `d_j` the distance between the
/// predicted and the true point at the same step (eq. 31; the paper's `r_s` is
/// 20 mm, the largest allowed deviation). Eq. 31 does not clamp, but says SSI
/// ranges from 0 to 1, so a point further than `r_s` counts 0.
///
/// Compares the first `min(pred.len(), truth.len())` points; with none (or a
/// non-positive or non-finite `r_s`) both figures are 0. A non-finite distance
/// counts 0.
pub fn ssi(pred: &[Point], truth: &[Point], r_s_mm: f64) -> Ssi {
    let k = pred.len().min(truth.len());
    if k == 0 || !(r_s_mm > 0.0 && r_s_mm.is_finite()) {
        return Ssi {
            mean: 0.0,
            last: 0.0,
        };
    }
    let one = |j: usize| {
        let d = (pred[j] - truth[j]).norm() / r_s_mm;
        let s = 1.0 - d * d;
        if s.is_finite() { s.max(0.0) } else { 0.0 }
    };
    let sum: f64 = (0..k).map(one).sum();
    Ssi {
        mean: sum / k as f64,
        last: one(k - 1),
    }
}
