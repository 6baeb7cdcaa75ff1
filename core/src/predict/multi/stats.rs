//! The chi-square survival function for the likelihood-ratio tests.

use std::f64::consts::PI;

/// `P(X > x)` for `X ~ chi-square` with `df >= 1` degrees of freedom (closed
/// forms: a finite series times `e^{-x/2}`, plus `erfc` for odd `df`); 1 for
/// `x <= 0` or NaN, 0 for `df = 0` and `x > 0`.
pub fn chi2_sf(x: f64, df: usize) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return 1.0;
    }
    if df == 0 {
        return 0.0;
    }
    let half = x / 2.0;
    let damp = (-half).exp();
    if df % 2 == 0 {
        // sum_{k < df/2} (x/2)^k / k!
        let (mut term, mut sum) = (1.0, 1.0);
        for k in 1..df / 2 {
            term *= half / k as f64;
            sum += term;
        }
        (damp * sum).min(1.0)
    } else {
        // erfc(sqrt(x/2)) + sqrt(2x/pi) e^{-x/2} sum_{k=1}^{(df-1)/2} x^{k-1} / (1 3 ... (2k-1))
        let (mut term, mut sum) = (1.0, 0.0);
        for k in 1..=(df - 1) / 2 {
            if k > 1 {
                term *= x / (2 * k - 1) as f64;
            }
            sum += term;
        }
        (erfc(half.sqrt()) + (2.0 * x / PI).sqrt() * damp * sum).min(1.0)
    }
}

/// The complementary error function (Chebyshev fit, relative error below
/// 1.2e-7 everywhere: Press et al., Numerical Recipes, `erfcc`).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_tabulated_quantiles() {
        // Upper 1 % and 5 % points of chi-square with 1, 2, 3 degrees of freedom.
        for (x, df, p) in [
            (6.634_897, 1, 0.01),
            (3.841_459, 1, 0.05),
            (9.210_340, 2, 0.01),
            (5.991_465, 2, 0.05),
            (11.344_867, 3, 0.01),
            (7.814_728, 3, 0.05),
            (13.276_704, 4, 0.01),
            (15.086_272, 5, 0.01),
        ] {
            let got = chi2_sf(x, df);
            assert!((got - p).abs() < 1e-6, "df {df} x {x}: {got}");
        }
        assert_eq!(chi2_sf(0.0, 2), 1.0);
        assert_eq!(chi2_sf(f64::NAN, 1), 1.0);
        assert!((erfc(0.0) - 1.0).abs() < 1e-7);
        assert!((erfc(-1.0) - 1.842_700_79).abs() < 1e-6);
    }
}
