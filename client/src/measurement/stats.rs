//! Latency histograms (HdrHistogram, ns) and their summaries for `pursuit bench`.

use hdrhistogram::Histogram;
use serde_json::{Value, json};

/// Highest value a bench histogram holds, ns (10 s; larger values saturate).
pub const MAX_NS: u64 = 10_000_000_000;

/// A preallocated histogram of 1 ns .. [`MAX_NS`] at 3 significant digits.
/// Recording into it never allocates.
pub fn histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, MAX_NS, 3).expect("constant bounds 1..10 s, 3 digits are valid")
}

/// Records `ns` (0 is recorded as 1 ns: the histogram's lowest bucket).
pub fn record(h: &mut Histogram<u64>, ns: u64) {
    h.saturating_record(ns.max(1));
}

/// The percentiles a section reports, ns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Samples recorded.
    pub count: u64,
    /// Median, ns.
    pub p50: f64,
    /// 99th percentile, ns.
    pub p99: f64,
    /// 99.9th percentile, ns.
    pub p999: f64,
    /// Largest sample, ns.
    pub max: f64,
}

impl Summary {
    /// The summary of `h` (all zeros when it is empty).
    pub fn of(h: &Histogram<u64>) -> Self {
        if h.is_empty() {
            return Self {
                count: 0,
                p50: 0.0,
                p99: 0.0,
                p999: 0.0,
                max: 0.0,
            };
        }
        Self {
            count: h.len(),
            p50: h.value_at_quantile(0.50) as f64,
            p99: h.value_at_quantile(0.99) as f64,
            p999: h.value_at_quantile(0.999) as f64,
            max: h.max() as f64,
        }
    }

    /// `{p50_ns, p99_ns}`.
    pub fn json_ns(&self) -> Value {
        json!({ "p50_ns": self.p50, "p99_ns": self.p99 })
    }

    /// `{p50_us, p99_us}`.
    pub fn json_us2(&self) -> Value {
        json!({ "p50_us": us(self.p50), "p99_us": us(self.p99) })
    }

    /// `{p50_us, p99_us, p999_us, max_us}`.
    pub fn json_us4(&self) -> Value {
        json!({
            "p50_us": us(self.p50),
            "p99_us": us(self.p99),
            "p999_us": us(self.p999),
            "max_us": us(self.max),
        })
    }
}

/// ns to us.
pub fn us(ns: f64) -> f64 {
    ns / 1000.0
}

/// `a / b`, or NaN when `b` is not positive (shown as such, never hidden).
pub fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { f64::NAN }
}

/// The percentile curve of `h` in HdrHistogram style: points
/// `(1 / (1 - p), value in us)` for `p` on a logarithmic grid (ten points per
/// decade of `1 / (1 - p)`) up to the last percentile the sample count resolves
/// (`1 - 1/count`), then the maximum at `x = count`.
pub fn percentile_curve(h: &Histogram<u64>) -> Vec<(f64, f64)> {
    let n = h.len();
    if n == 0 {
        return Vec::new();
    }
    let x_max = n as f64;
    let mut out = Vec::new();
    let mut k = 0;
    loop {
        let x = 10f64.powf(f64::from(k) / 10.0);
        if x >= x_max {
            break;
        }
        let p = 1.0 - 1.0 / x;
        out.push((x, us(h.value_at_quantile(p) as f64)));
        k += 1;
    }
    out.push((x_max.max(1.0), us(h.max() as f64)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_matches_a_known_distribution() {
        let mut h = histogram();
        for v in 1..=1000u64 {
            record(&mut h, v * 1000);
        }
        let s = Summary::of(&h);
        assert_eq!(s.count, 1000);
        assert!((s.p50 - 500_000.0).abs() / 500_000.0 < 2e-3, "{s:?}");
        assert!((s.p99 - 990_000.0).abs() / 990_000.0 < 2e-3, "{s:?}");
        assert!((s.max - 1_000_000.0).abs() / 1e6 < 2e-3, "{s:?}");
        assert_eq!(Summary::of(&histogram()).count, 0);
    }

    #[test]
    fn curve_rises_and_ends_at_the_maximum() {
        let mut h = histogram();
        for v in 1..=10_000u64 {
            record(&mut h, v);
        }
        let c = percentile_curve(&h);
        assert!(c.len() > 30, "{} points", c.len());
        assert!(c.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 >= w[0].1));
        let last = c.last().expect("points");
        assert_eq!(last.0, 10_000.0);
        assert!((last.1 - 10.0).abs() < 0.02, "{last:?}");
        // x = 100 is the 99th percentile.
        let p99 = c
            .iter()
            .find(|(x, _)| (x - 100.0).abs() < 1e-6)
            .expect("x=100");
        assert!((p99.1 - 9.9).abs() < 0.02, "{p99:?}");
    }

    #[test]
    fn ratio_of_zero_is_nan() {
        assert!(ratio(1.0, 0.0).is_nan());
        assert_eq!(ratio(1.0, 4.0), 0.25);
    }
}
