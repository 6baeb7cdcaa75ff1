//! Would a guard for link 1 that extrapolates each obstacle at its current velocity
//! have seen a trap coming? For each run (a scene file and the `trajectory.csv` of
//! its `pursuit simulate --out`), every 0.5 s: from joint 1's angle then, is there a
//! motion of joint 1 (within its limits less the controller's 0.02 rad margin, at up
//! to `speed` rad/s) that keeps link 1 `margin` mm clear for `horizon` s, with every
//! obstacle carried on at its true velocity of that instant (an ideal velocity
//! estimate)? Prints the first time there is none: when such a guard would have
//! raised the alarm. A measurement for the README ("When the way closed"), not part
//! of the controller.
//!
//! `cargo run --release -p pursuit-core --example link1_guard -- HORIZON_S MARGIN_MM
//! SPEED_RAD_S SCENE.toml TRAJECTORY.csv [SCENE.toml TRAJECTORY.csv ...]`

use pursuit_core::geometry::segment_point_distance;
use pursuit_core::scenario::Scenario;
use pursuit_core::types::Point;

/// Grid step of joint 1, rad; time step, s; joint margin, rad.
const H: f64 = 0.01;
const STEP: f64 = 0.05;
const JOINT_MARGIN: f64 = 0.02;

struct Guard {
    horizon: f64,
    margin: f64,
    speed: f64,
}

impl Guard {
    /// Whether, at `t0` with joint 1 at `q0`, no extrapolated motion stays clear.
    fn alarms(&self, s: &Scenario, t0: f64, q0: f64) -> bool {
        let l1 = s.arm.lengths_mm[0];
        let (lo, hi) = (
            s.arm.joint_min_rad + JOINT_MARGIN,
            s.arm.joint_max_rad - JOINT_MARGIN,
        );
        let n = ((hi - lo) / H).ceil() as usize + 1;
        let h = (hi - lo) / (n - 1) as f64;
        let reach = (self.speed * STEP / h).floor().max(1.0) as usize;
        let now: Vec<(Point, Point, f64)> = s
            .obstacles
            .iter()
            .map(|o| (o.motion.position(t0), o.motion.velocity(t0), o.radius_mm))
            .collect();
        let free = |k: usize, i: usize| {
            let dt = k as f64 * STEP;
            let a = lo + h * i as f64;
            let tip = Point::new(a.cos(), a.sin()) * l1;
            now.iter().all(|&(c, v, r)| {
                let c = c + v * dt;
                c.norm() - r > l1 + self.margin
                    || segment_point_distance(Point::zeros(), tip, c) - r > self.margin
            })
        };
        let start = (((q0 - lo) / h).round().max(0.0) as usize).min(n - 1);
        if !free(0, start) {
            return true;
        }
        let mut reachable = vec![false; n];
        reachable[start] = true;
        for k in 1..=(self.horizon / STEP).ceil() as usize {
            let next: Vec<bool> = (0..n)
                .map(|i| {
                    let (a, b) = (i.saturating_sub(reach), (i + reach).min(n - 1));
                    reachable[a..=b].iter().any(|&r| r) && free(k, i)
                })
                .collect();
            if !next.iter().any(|&r| r) {
                return true;
            }
            reachable = next;
        }
        false
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 5 || (args.len() - 3) % 2 != 0 {
        eprintln!(
            "usage: link1_guard HORIZON_S MARGIN_MM SPEED_RAD_S (SCENE.toml TRAJECTORY.csv)..."
        );
        std::process::exit(2);
    }
    let number = |i: usize| -> f64 { args[i].parse().expect("a number") };
    let guard = Guard {
        horizon: number(0),
        margin: number(1),
        speed: number(2),
    };
    for pair in args[3..].chunks(2) {
        let text = std::fs::read_to_string(&pair[0]).expect("the scene file");
        let s = Scenario::from_toml(&text).expect("a valid scene");
        let csv = std::fs::read_to_string(&pair[1]).expect("the trajectory");
        // Columns t_s, phase, path, q1_rad, ...: every 50th sample (0.5 s).
        let first = csv
            .lines()
            .skip(1)
            .step_by(50)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let t: f64 = f[0].parse().expect("t_s");
                let q1: f64 = f[3].parse().expect("q1_rad");
                (t, q1)
            })
            .find(|&(t, q1)| guard.alarms(&s, t, q1))
            .map(|(t, _)| t);
        match first {
            Some(t) => println!("{}: alarm at {t:.1} s", s.name),
            None => println!("{}: no alarm", s.name),
        }
    }
}
