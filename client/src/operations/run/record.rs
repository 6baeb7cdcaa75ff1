//! The run's trajectory, sampled from `GroundTruth`, `JointState` and `DaemonStatus`
//! at a fixed period (default 10 ms) into a preallocated `Vec`, and written as CSV.
//! The end-effector comes from the scenario's true arm and the measured joints
//! (forward kinematics); the errors, clearances and collisions are the scene's own
//! evaluation.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use pursuit_core::arm::{ArmModel, joints_from};
use pursuit_interface::scene_to_client::{
    EVAL_ARM_KNOWN, EVAL_CLEARANCE_VALID, EVAL_GRASPED, TRUE_OBSTACLE_VALID, TRUTH_OBJECT_PRESENT,
};
use pursuit_interface::{DaemonStatus, GroundTruth, MAX_JOINTS, ValidJointState};

use crate::operations::status::phase_name;

/// Sampling period of the trajectory, s (100 Hz).
pub const SAMPLE_PERIOD_S: f64 = 0.01;
/// Period of the arm and obstacle snapshots drawn in the path figure, s.
pub const SNAPSHOT_PERIOD_S: f64 = 1.0;
/// Most samples kept (a cap on the preallocation: 3 h at 100 Hz).
pub const MAX_SAMPLES: usize = 1_080_000;

/// One row of the trajectory. NaN where the source was missing.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    /// Scene time (or run time without a scene), s.
    pub t_s: f64,
    /// Daemon phase (wire value).
    pub phase: u32,
    /// Chosen path `C_k`, 0 none.
    pub path: u32,
    /// Measured joint angles, rad (the first `joints` used).
    pub q: [f64; MAX_JOINTS],
    /// End-effector x, y (mm) and orientation (rad), from the joints.
    pub ee: [f64; 3],
    /// True object x, y (mm), psi (rad).
    pub object: [f64; 3],
    /// End-effector to object distance, mm.
    pub position_error_mm: f64,
    /// Orientation error, rad.
    pub orientation_error_rad: f64,
    /// Arm-to-obstacle clearance now, mm.
    pub clearance_mm: f64,
    /// Smallest clearance so far, mm.
    pub min_clearance_mm: f64,
    /// Collisions so far.
    pub collisions: u64,
    /// Grasped.
    pub grasped: bool,
}

/// Obstacles at one moment: (centre, radius), mm.
pub type Circles = Vec<((f64, f64), f64)>;

/// Trajectory recorder.
#[derive(Debug)]
pub struct Recorder {
    arm: ArmModel,
    joints: usize,
    samples: Vec<Sample>,
    next_sample_s: f64,
    next_snapshot_s: f64,
    /// Arm polylines (base to end-effector), one per snapshot.
    pub arm_snapshots: Vec<Vec<(f64, f64)>>,
    /// Obstacles, one set per snapshot.
    pub obstacle_snapshots: Vec<Circles>,
}

impl Recorder {
    /// A recorder for `arm` with room for `duration_s` of samples.
    pub fn new(arm: ArmModel, duration_s: f64) -> Self {
        let n = ((duration_s.max(0.0) / SAMPLE_PERIOD_S).ceil() as usize + 200).min(MAX_SAMPLES);
        let snaps = (duration_s.max(0.0) / SNAPSHOT_PERIOD_S).ceil() as usize + 4;
        Self {
            arm,
            joints: arm.joints(),
            samples: Vec::with_capacity(n),
            next_sample_s: f64::NEG_INFINITY,
            next_snapshot_s: f64::NEG_INFINITY,
            arm_snapshots: Vec::with_capacity(snaps),
            obstacle_snapshots: Vec::with_capacity(snaps),
        }
    }

    /// The samples so far.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Records a sample at time `t_s` when a sample period has passed since the last
    /// one (`force` records regardless, e.g. the final state). Returns whether it did.
    pub fn record(
        &mut self,
        t_s: f64,
        status: Option<&DaemonStatus>,
        truth: Option<&GroundTruth>,
        joints: Option<&ValidJointState>,
        force: bool,
    ) -> bool {
        if !(force || t_s >= self.next_sample_s) || self.samples.len() >= MAX_SAMPLES {
            return false;
        }
        // On a fixed grid while the data keeps up (100 Hz on average), restarting
        // from now after a gap.
        self.next_sample_s = if t_s - self.next_sample_s < SAMPLE_PERIOD_S {
            self.next_sample_s + SAMPLE_PERIOD_S
        } else {
            t_s + SAMPLE_PERIOD_S
        };
        let nan = f64::NAN;
        let mut s = Sample {
            t_s,
            phase: status.map_or(0, |s| s.phase),
            path: status.map_or(0, |s| s.path),
            q: [nan; MAX_JOINTS],
            ee: [nan; 3],
            object: [nan; 3],
            position_error_mm: nan,
            orientation_error_rad: nan,
            clearance_mm: nan,
            min_clearance_mm: nan,
            collisions: 0,
            grasped: false,
        };
        let mut arm_line = None;
        if let Some(j) = joints {
            let n = j.joint_count.min(MAX_JOINTS);
            s.q[..n].copy_from_slice(&j.position_rad[..n]);
            if n == self.joints
                && let Ok(q) = joints_from(&j.position_rad[..n])
            {
                let frames = self.arm.frames(&q);
                let pose = frames.pose();
                s.ee = [pose.x, pose.y, pose.z];
                arm_line = Some(frames.points().iter().map(|p| (p.x, p.y)).collect());
            }
        }
        let mut circles = None;
        if let Some(g) = truth {
            if g.flags & TRUTH_OBJECT_PRESENT != 0 {
                s.object = g.object_pose;
            }
            let e = &g.evaluation;
            if e.flags & EVAL_ARM_KNOWN != 0 {
                s.position_error_mm = e.ee_position_error_mm;
                s.orientation_error_rad = e.ee_orientation_error_rad;
            }
            if e.flags & EVAL_CLEARANCE_VALID != 0 {
                s.clearance_mm = e.clearance_mm;
                s.min_clearance_mm = e.min_clearance_mm;
            }
            s.collisions = e.collisions;
            s.grasped = e.flags & EVAL_GRASPED != 0;
            circles = Some(obstacles_of(g));
        }
        self.push(s, arm_line, circles, force);
        true
    }

    /// Appends a sample made elsewhere (the offline simulator's), taking a snapshot
    /// of `arm_line` and `circles` once a snapshot period has passed (or `force`).
    pub fn push(
        &mut self,
        s: Sample,
        arm_line: Option<Vec<(f64, f64)>>,
        circles: Option<Circles>,
        force: bool,
    ) {
        if self.samples.len() >= MAX_SAMPLES {
            return;
        }
        if force || s.t_s >= self.next_snapshot_s {
            self.next_snapshot_s = s.t_s + SNAPSHOT_PERIOD_S;
            if let Some(a) = arm_line {
                self.arm_snapshots.push(a);
            }
            if let Some(c) = circles {
                self.obstacle_snapshots.push(c);
            }
        }
        self.samples.push(s);
    }

    /// The CSV text: a header, then one row per sample.
    pub fn csv(&self) -> String {
        let mut o = String::with_capacity(64 + self.samples.len() * (40 + 12 * self.joints));
        o.push_str("t_s,phase,path");
        for i in 1..=self.joints {
            let _ = write!(o, ",q{i}_rad");
        }
        o.push_str(
            ",ee_x_mm,ee_y_mm,ee_psi_rad,object_x_mm,object_y_mm,object_psi_rad,\
             position_error_mm,orientation_error_rad,clearance_mm,min_clearance_mm,collisions,grasped\n",
        );
        let num = |o: &mut String, x: f64, d: usize| {
            if x.is_finite() {
                let _ = write!(o, ",{x:.d$}");
            } else {
                o.push(',');
            }
        };
        for s in &self.samples {
            let _ = write!(o, "{:.4},{},{}", s.t_s, phase_name(s.phase), s.path);
            for i in 0..self.joints {
                num(&mut o, s.q[i], 6);
            }
            for v in s.ee.iter().chain(&s.object) {
                num(&mut o, *v, 4);
            }
            num(&mut o, s.position_error_mm, 4);
            num(&mut o, s.orientation_error_rad, 6);
            num(&mut o, s.clearance_mm, 4);
            num(&mut o, s.min_clearance_mm, 4);
            let _ = writeln!(o, ",{},{}", s.collisions, u8::from(s.grasped));
        }
        o
    }

    /// Writes [`Recorder::csv`] to `path`.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.csv()).with_context(|| format!("cannot write {}", path.display()))
    }
}

/// The valid obstacles of a ground truth as circles.
pub fn obstacles_of(g: &GroundTruth) -> Circles {
    let n = (g.obstacle_count as usize).min(g.obstacles.len());
    g.obstacles[..n]
        .iter()
        .filter(|o| o.flags & TRUE_OBSTACLE_VALID != 0)
        .map(|o| ((o.x_mm, o.y_mm), o.radius_mm))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::Header;
    use pursuit_interface::scene_to_client::TrueObstacle;

    fn joints(q: &[f64]) -> ValidJointState {
        let mut js = pursuit_interface::JointState {
            header: Header::new(1, 1, 0),
            joint_count: q.len() as u32,
            ..Default::default()
        };
        for (i, v) in q.iter().enumerate() {
            js.position_rad[i] = *v;
            js.position_min_rad[i] = -3.0;
            js.position_max_rad[i] = 3.0;
            js.velocity_max_rad_s[i] = 2.0;
        }
        js.validate(0, &Default::default(), None).expect("valid")
    }

    #[test]
    fn samples_at_the_period_with_forward_kinematics_and_evaluation() {
        let arm = ArmModel::new(&[100.0, 100.0, 100.0]).expect("arm");
        let mut r = Recorder::new(arm, 1.0);
        let cap = r.samples.capacity();
        let mut g = GroundTruth {
            flags: TRUTH_OBJECT_PRESENT,
            obstacle_count: 1,
            object_pose: [250.0, 10.0, 0.5],
            ..GroundTruth::default()
        };
        g.obstacles[0] = TrueObstacle {
            x_mm: 50.0,
            y_mm: 80.0,
            radius_mm: 15.0,
            flags: TRUE_OBSTACLE_VALID,
            ..TrueObstacle::default()
        };
        g.evaluation.flags = EVAL_ARM_KNOWN | EVAL_CLEARANCE_VALID;
        g.evaluation.ee_position_error_mm = 50.0;
        g.evaluation.clearance_mm = 12.5;
        let q = joints(&[0.0, 0.0, 0.0]);
        let mut taken = 0;
        for k in 0..100 {
            // 1 ms steps: a sample every 10 ms.
            if r.record(k as f64 * 1e-3, None, Some(&g), Some(&q), false) {
                taken += 1;
            }
        }
        assert_eq!(taken, 10);
        assert_eq!(r.samples.capacity(), cap, "no reallocation");
        let s = r.samples()[3];
        // Straight arm along x: end-effector at (300, 0), orientation 0.
        assert!(
            (s.ee[0] - 300.0).abs() < 1e-9 && s.ee[1].abs() < 1e-9,
            "{:?}",
            s.ee
        );
        assert_eq!(s.object, [250.0, 10.0, 0.5]);
        assert_eq!(s.clearance_mm, 12.5);
        assert_eq!(r.arm_snapshots.len(), 1, "one snapshot per second");
        assert_eq!(r.obstacle_snapshots[0], vec![((50.0, 80.0), 15.0)]);
        let csv = r.csv();
        let mut lines = csv.lines();
        let header = lines.next().expect("header");
        assert!(header.starts_with("t_s,phase,path,q1_rad,q2_rad,q3_rad,ee_x_mm"));
        let cols = header.split(',').count();
        let row: Vec<&str> = lines.next().expect("a row").split(',').collect();
        assert_eq!(row.len(), cols);
        assert_eq!(row[1], "waiting");
        assert_eq!(csv.lines().count(), 11);
    }

    #[test]
    fn data_slightly_faster_than_the_period_still_gives_100_hz() {
        let arm = ArmModel::new(&[100.0, 100.0, 100.0]).expect("arm");
        let mut r = Recorder::new(arm, 2.0);
        let q = joints(&[0.0, 0.0, 0.0]);
        // Arrivals every 9.7 ms for 1 s: restarting the period at each sample would
        // take every second one (about 52).
        let n = (0..104)
            .filter(|k| r.record(*k as f64 * 9.7e-3, None, None, Some(&q), false))
            .count();
        assert!((95..=101).contains(&n), "{n} samples");
        // After a gap the grid restarts instead of bursting.
        assert!(r.record(5.0, None, None, Some(&q), false));
        assert!(!r.record(5.005, None, None, Some(&q), false));
        assert!(r.record(5.0101, None, None, Some(&q), false));
    }

    #[test]
    fn missing_sources_leave_empty_cells_and_a_wrong_joint_count_no_kinematics() {
        let arm = ArmModel::new(&[100.0, 100.0, 100.0]).expect("arm");
        let mut r = Recorder::new(arm, 1.0);
        let q = joints(&[0.1, 0.2]);
        assert!(r.record(0.0, None, None, Some(&q), false));
        let s = r.samples()[0];
        assert_eq!(s.q[1], 0.2);
        assert!(s.ee[0].is_nan());
        assert!(r.arm_snapshots.is_empty());
        let csv = r.csv();
        let row = csv.lines().nth(1).expect("row");
        assert!(row.contains("0.100000,0.200000,,"), "{row}");
    }
}
