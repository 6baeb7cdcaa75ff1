//! The bench's figures: latency percentile curves in HdrHistogram style
//! (x = `1 / (1 - p)` on a log scale, so 10 is p90, 100 p99, 1000 p99.9; y = the
//! latency in us), ours against the floor and the alternatives.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use hdrhistogram::Histogram;

use super::stats::percentile_curve;
use crate::plot::{Figure, Legend, palette};

/// The x-axis label of every percentile figure.
pub const X_LABEL: &str = "percentile: 1/(1-p)  (10 = p90, 100 = p99, 1000 = p99.9)";

/// Writes one percentile figure of `curves` (label, histogram in ns) to `dir/file`.
pub fn percentiles(
    dir: &Path,
    file: &str,
    title: &str,
    curves: &[(&str, &Histogram<u64>)],
) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let path = dir.join(file);
    let mut fig = Figure::new(title, X_LABEL, "latency (us)")
        .log_x(true)
        .legend(Legend::UpperLeft);
    for (i, (label, h)) in curves.iter().enumerate() {
        fig.line(label, palette(i), percentile_curve(h));
    }
    fig.write_svg(&path)?;
    Ok(path)
}
