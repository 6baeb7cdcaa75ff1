//! The per-tick cost of the guard for link 1 (`avoid::constrained::base_guard`):
//! `BaseGuard::advance` timed over 200 000 ticks of one still state, with no
//! obstacle near the base and with one crossing near it (its sweep then does the
//! trigonometry of the blocked sectors). A measurement for the README, not a test.
//!
//! `cargo run --release -p pursuit-core --example base_guard_cost`

use pursuit_core::arm::{ArmModel, JointLimits, joints_from};
use pursuit_core::avoid::constrained::ConstrainedParams;
use pursuit_core::avoid::constrained::base_guard::BaseGuard;
use pursuit_core::avoid::{AvoidParams, Step};
use pursuit_core::dls::DlsParams;
use pursuit_core::types::*;

fn main() {
    let model = ArmModel::new(&[170.0, 284.0, 188.0, 292.0]).expect("arm");
    let limits = JointLimits::uniform(4, -2.9, 2.9, 2.0).expect("limits");
    let q = joints_from(&[1.47, -0.72, 0.393, 0.2]).expect("joints");
    let frames = model.frames(&q);
    let j = model.jacobian(&frames);
    let (dls, avoid) = (DlsParams::default(), AvoidParams::default());
    let crossing = Obstacle {
        centre: Point::new(150.0, 100.0),
        radius: 20.0,
        velocity: Point::new(-20.0, -20.0),
    };
    for obstacles in [vec![], vec![crossing]] {
        let s = Step {
            model: &model,
            frames: &frames,
            jacobian: &j,
            q: &q,
            limits: &limits,
            dls: &dls,
            avoid: &avoid,
            obstacles: &obstacles,
            dt: 0.001,
        };
        let p = ConstrainedParams::default();
        let mut g = BaseGuard::new();
        let n = 200_000;
        let t = std::time::Instant::now();
        for _ in 0..n {
            g.advance(&s, &p);
        }
        let ns = t.elapsed().as_nanos() as f64 / n as f64;
        println!(
            "{} obstacle(s) near the base: {ns:.0} ns per tick",
            obstacles.len()
        );
    }
}
