//! The run's SVG figures: the arm's path among the obstacles, the errors over time,
//! and the latency percentiles of the final status.

use std::path::{Path, PathBuf};

use anyhow::Result;
use pursuit_interface::{DaemonStatus, LatencyMetric};

use super::record::Recorder;
use crate::plot::{Figure, Legend, PlotError, Rgb, palette};

/// Writes a figure, or skips it (`Ok(None)`) when it has no data.
fn write(fig: &Figure, path: PathBuf) -> Result<Option<PathBuf>> {
    match fig.write_svg(&path) {
        Ok(()) => Ok(Some(path)),
        Err(PlotError::Empty { .. }) => Ok(None),
        Err(e) => Err(e.into()),
    }
}

const GREY: Rgb = Rgb(190, 190, 190);

/// `path.svg`: end-effector and object paths, obstacle tracks, obstacles at the start
/// and at the end, the arm once a second and at the end.
pub fn path_figure(dir: &Path, rec: &Recorder, title: &str) -> Result<Option<PathBuf>> {
    let s = rec.samples();
    let mut fig = Figure::new(title, "x (mm)", "y (mm)")
        .equal_aspect(true)
        .legend(Legend::UpperRight);
    let n = rec.arm_snapshots.len();
    if n > 1 {
        fig.polylines(
            "arm, every second",
            GREY,
            rec.arm_snapshots[..n - 1].to_vec(),
        );
    }
    if let Some(last) = rec.arm_snapshots.last() {
        fig.line("arm at the end", palette(7), last.clone());
    }
    let k = rec.obstacle_snapshots.first().map_or(0, Vec::len);
    if k > 0 && rec.obstacle_snapshots.iter().all(|o| o.len() == k) {
        let tracks: Vec<Vec<(f64, f64)>> = (0..k)
            .map(|i| rec.obstacle_snapshots.iter().map(|o| o[i].0).collect())
            .collect();
        fig.polylines("", palette(3), tracks);
    }
    if let Some(first) = rec.obstacle_snapshots.first() {
        fig.circles("obstacles at the start", palette(1), first.clone());
    }
    if rec.obstacle_snapshots.len() > 1
        && let Some(last) = rec.obstacle_snapshots.last()
    {
        fig.circles("obstacles at the end", palette(3), last.clone());
    }
    fig.line(
        "object",
        palette(2),
        s.iter().map(|x| (x.object[0], x.object[1])).collect(),
    );
    fig.line(
        "end-effector",
        palette(0),
        s.iter().map(|x| (x.ee[0], x.ee[1])).collect(),
    );
    write(&fig, dir.join("path.svg"))
}

/// `errors.svg`: position error, orientation error (x 100) and clearance over time.
pub fn errors_figure(dir: &Path, rec: &Recorder, title: &str) -> Result<Option<PathBuf>> {
    let s = rec.samples();
    let mut fig = Figure::new(title, "t (s)", "mm (rad x 100)").legend(Legend::UpperRight);
    fig.line(
        "position error (mm)",
        palette(0),
        s.iter().map(|x| (x.t_s, x.position_error_mm)).collect(),
    );
    fig.line(
        "orientation error (rad x 100)",
        palette(1),
        s.iter()
            .map(|x| (x.t_s, 100.0 * x.orientation_error_rad))
            .collect(),
    );
    fig.line(
        "clearance (mm)",
        palette(2),
        s.iter().map(|x| (x.t_s, x.clearance_mm)).collect(),
    );
    write(&fig, dir.join("errors.svg"))
}

/// The x position of a percentile on the latency figure: -log10(1 - q), with the
/// maximum drawn at 4.
pub const PERCENTILE_X: [(&str, f64); 4] =
    [("p50", 0.301), ("p99", 2.0), ("p99.9", 3.0), ("max", 4.0)];

/// `latency.svg`: p50, p99, p99.9 and max of each latency metric, on a log scale
/// (the metrics span 1 us to a few ms).
pub fn latency_figure(dir: &Path, status: &DaemonStatus, title: &str) -> Result<Option<PathBuf>> {
    let mut fig = Figure::new(
        title,
        "-log10(1 - percentile): p50, p99, p99.9; 4 = max",
        "log10(latency / 1 us): 0 = 1 us, 3 = 1 ms",
    )
    .legend(Legend::UpperLeft);
    for (i, m) in LatencyMetric::ALL.iter().enumerate() {
        let l = status.latency_for(*m);
        if l.count == 0 {
            continue;
        }
        let v = [l.p50_ns, l.p99_ns, l.p999_ns, l.max_ns];
        let pts: Vec<(f64, f64)> = PERCENTILE_X
            .iter()
            .zip(v)
            .map(|((_, x), ns)| (*x, (ns.max(1) as f64 / 1e3).log10()))
            .collect();
        fig.line(m.name(), palette(i), pts.clone());
        fig.points("", palette(i), pts);
    }
    write(&fig, dir.join("latency.svg"))
}
