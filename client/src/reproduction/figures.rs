//! Figures shared by the closed-loop sections: errors over time, arm snapshots
//! among the obstacles, joint angles.

use super::figure_path;
use crate::plot::{Figure, Legend, palette};
use anyhow::Result;
use pursuit_core::sim::{SimConfig, SimResult};
use pursuit_core::types::MAX_OBSTACLES;
use pursuit_core::{Obstacle, Point};
use std::path::{Path, PathBuf};

/// Position and attitude error against time, one curve per run.
pub fn error_curves(
    dir: &Path,
    tag: &str,
    runs: &[(String, &SimResult)],
    _dt: f64,
) -> Result<Vec<PathBuf>> {
    let mut pos = Figure::new(
        &format!("{tag}: position error"),
        "t [s]",
        "|X_obj - X| [mm]",
    )
    .legend(Legend::UpperRight);
    let mut att = Figure::new(
        &format!("{tag}: attitude error"),
        "t [s]",
        "|Psi_obj - Psi| [rad]",
    )
    .legend(Legend::UpperRight);
    for (i, (label, r)) in runs.iter().enumerate() {
        pos.line(
            label,
            palette(i),
            r.samples
                .iter()
                .map(|s| (s.t, s.position_error_mm))
                .collect(),
        );
        att.line(
            label,
            palette(i),
            r.samples
                .iter()
                .map(|s| (s.t, s.attitude_error_rad))
                .collect(),
        );
    }
    let p1 = figure_path(dir, &format!("{tag}_position_error.svg"))?;
    pos.write_svg(&p1)?;
    let p2 = figure_path(dir, &format!("{tag}_attitude_error.svg"))?;
    att.write_svg(&p2)?;
    Ok(vec![p1, p2])
}

/// The arm at a dozen instants, the end-effector's and the object's paths, the
/// obstacles at the start and at the end, and the predicted paths if any.
pub fn arm_snapshots(
    dir: &Path,
    tag: &str,
    cfg: &SimConfig,
    r: &SimResult,
) -> Result<Vec<PathBuf>> {
    let mut f = Figure::new(
        &format!("{tag}: arm among the obstacles"),
        "x [mm]",
        "y [mm]",
    )
    .equal_aspect(true)
    .legend(Legend::UpperLeft);
    // Up to the grasp (the run's point), snapshots while the arm moves.
    let end = r.t_grasp_s.map_or(r.samples.len(), |t| {
        r.samples
            .iter()
            .position(|s| s.t >= t)
            .map_or(r.samples.len(), |i| i + 1)
    });
    let samples = &r.samples[..end.max(1)];
    let first_move = samples
        .iter()
        .position(|s| s.q != samples[0].q)
        .unwrap_or(0)
        .saturating_sub(1);
    let moving = &samples[first_move..];
    let n = moving.len();
    let picks: Vec<usize> = (0..12).map(|k| k * (n.saturating_sub(1)) / 11).collect();
    let arms: Vec<Vec<(f64, f64)>> = picks
        .iter()
        .map(|&i| {
            cfg.true_arm
                .frames(&moving[i].q)
                .points()
                .iter()
                .map(|p| (p.x, p.y))
                .collect()
        })
        .collect();
    f.polylines("arm", palette(7), arms);
    f.line(
        "end-effector",
        palette(0),
        samples.iter().map(|s| (s.ee.x, s.ee.y)).collect(),
    );
    f.line(
        "object",
        palette(1),
        samples.iter().map(|s| (s.object.x, s.object.y)).collect(),
    );
    let mut buf = [Obstacle::still(Point::zeros(), 0.0); MAX_OBSTACLES];
    let t_move = moving.first().map_or(0.0, |s| s.t);
    let t_end = samples.last().map_or(0.0, |s| s.t);
    for (label, t, c) in [
        ("obstacles when the arm starts", t_move, 2),
        ("obstacles at the end", t_end, 3),
    ] {
        let k = cfg.scene.obstacles_at(t, &mut buf);
        if k > 0 {
            f.circles(
                label,
                palette(c),
                buf[..k]
                    .iter()
                    .map(|o| ((o.centre.x, o.centre.y), o.radius))
                    .collect(),
            );
        }
    }
    for (i, path) in r.predicted_paths.iter().enumerate() {
        let label = if i == 0 {
            "predicted object path"
        } else {
            "predicted obstacle paths"
        };
        f.points(
            if i <= 1 { label } else { "" },
            palette(if i == 0 { 4 } else { 5 }),
            path.iter().map(|p| (p.x, p.y)).collect(),
        );
    }
    let p = figure_path(dir, &format!("{tag}_arm.svg"))?;
    f.write_svg(&p)?;
    Ok(vec![p])
}

/// Joint angles against time.
pub fn joint_angles(dir: &Path, tag: &str, r: &SimResult) -> Result<Vec<PathBuf>> {
    let mut f = Figure::new(&format!("{tag}: joint angles"), "t [s]", "theta [rad]")
        .legend(Legend::UpperRight);
    let joints = r.samples.first().map_or(0, |_| 12);
    for j in 0..joints {
        if r.samples.iter().all(|s| s.q[j] == 0.0) {
            continue;
        }
        f.line(
            &format!("theta_{}", j + 1),
            palette(j),
            r.samples.iter().map(|s| (s.t, s.q[j])).collect(),
        );
    }
    let p = figure_path(dir, &format!("{tag}_joints.svg"))?;
    f.write_svg(&p)?;
    Ok(vec![p])
}
