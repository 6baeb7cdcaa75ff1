//! How `config/scenarios/fig12.toml` was drawn: a seeded random search over
//! layouts in the spirit of Figs. 5 and 12 (an object A and four obstacles B-E
//! moving at 8 mm/s), keeping the layouts where the synthetic algorithm grasps by
//! 10 s with no link touching an obstacle while the direct path (no prediction)
//! does not grasp within 20 s.
//!
//! `cargo run --release -p pursuit-client --example layout_search -- [TRIALS] [SEED]`
//! prints each layout found as a scenario file fragment.

use pursuit_core::scenario::Scenario;
use pursuit_core::scene::Noise;
use pursuit_core::sim;

// The heading ranges are written as ±3.14, not ±PI, so that the trial numbers
// quoted in the scenario files keep reproducing the same layouts.
#[allow(clippy::approx_constant)]
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let trials: usize = args.get(1).map_or(Ok(200), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(1), |s| s.parse())?;
    let base = pursuit_client::scenarios::load("fig12", &[])?;
    let mut rng = Noise::new(seed);
    let mut u = move |lo: f64, hi: f64| {
        lo + (hi - lo) * (0.5 + 0.5 * (rng.gaussian(1.0) / 3.0).clamp(-1.0, 1.0))
    };
    if let Ok(name) = std::env::var("SCENARIO") {
        let s = pursuit_client::scenarios::load(&name, &[])?;
        for prediction in [true, false] {
            let mut cfg = s.sim_config(0.001)?;
            cfg.pipeline.prediction = prediction;
            cfg.record_every = 1;
            let r = sim::run(&cfg)?;
            println!(
                "prediction {prediction}: grasp {:?} path {:?} clearance {:.1}",
                r.t_grasp_s,
                r.path_number(),
                r.min_clearance_mm
            );
            for line in first_touches(&cfg, &r) {
                println!("{line}");
            }
        }
        return Ok(());
    }
    let mut found = 0;
    for trial in 0..trials {
        let ax = u(-500.0, 550.0);
        let ay = u(50.0, 650.0);
        if (ax * ax + ay * ay).sqrt() > 760.0 {
            continue;
        }
        let heading = u(-3.14, 3.14);
        let speed = u(5.0, 25.0);
        let mut text = format!(
            "name = \"search\"\nduration_s = 20.0\n[arm]\nlengths_mm = [150.0, 150.0, 150.0, 150.0, 150.0, 150.0]\ninitial_rad = [0.8, -0.3, 0.6, 0.5, 0.5, 0.8]\n\
             [object]\nmotion = {{ kind = \"line\", start_mm = [{ax:.1}, {ay:.1}], velocity_mm_s = [{:.2}, {:.2}] }}\nattitude = {{ kind = \"constant\", psi_rad = {:.2} }}\n",
            speed * heading.cos(),
            speed * heading.sin(),
            // Grasp along the approach: the gripper (last link) points from the
            // end-effector's start towards the object, give or take 0.3 rad.
            (ay - 628.8).atan2(ax - 78.5) + u(-0.3, 0.3)
        );
        // A drifting wall of four obstacles across the straight line from the
        // end-effector to the object, at fraction `f` of the way.
        let (ex, ey) = (78.5, 628.8);
        let f = u(0.3, 0.7);
        let (mx, my) = (ex + f * (ax - ex), ey + f * (ay - ey));
        let len = ((ax - ex).powi(2) + (ay - ey).powi(2)).sqrt().max(1.0);
        let (px, py) = (-(ay - ey) / len, (ax - ex) / len);
        let spacing = u(110.0, 190.0);
        let offset = u(-150.0, 150.0);
        let drift = u(-3.14, 3.14);
        for (k, name) in ["B", "C", "D", "E"].iter().enumerate() {
            let along = offset + spacing * (k as f64 - 1.5);
            let ox = mx + px * along;
            let oy = my + py * along;
            text.push_str(&format!(
                "[[obstacles]]\nname = \"{name}\"\nradius_mm = 15.0\nmotion = {{ kind = \"line\", start_mm = [{ox:.1}, {oy:.1}], velocity_mm_s = [{:.2}, {:.2}] }}\n",
                8.0 * drift.cos(),
                8.0 * drift.sin()
            ));
        }
        let s = match Scenario::from_toml(&text) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("trial {trial}: {e}");
                continue;
            }
        };
        let mut cfg = s.sim_config(0.001)?;
        // The arm stands still while observing (6 s): no obstacle may run into it.
        let still = cfg.true_arm.frames(&cfg.initial);
        let mut buf = [pursuit_core::Obstacle::still(pursuit_core::Point::zeros(), 0.0);
            pursuit_core::MAX_OBSTACLES];
        let clear_while_still = (0..=60).all(|k| {
            let n = cfg.scene.obstacles_at(k as f64 * 0.1, &mut buf);
            sim::clearance(&still, &buf[..n]) > 40.0
        });
        if !clear_while_still {
            continue;
        }
        cfg.pipeline = base.pipeline()?;
        cfg.stop_at_grasp = true;
        cfg.duration_s = 10.5;
        let with = sim::run(&cfg)?;
        let ok_with = with.t_grasp_s.is_some_and(|t| t <= 10.0)
            && with.collision_ticks == 0
            && with.path_number().is_some_and(|p| p > 1);
        if !ok_with {
            if std::env::var_os("VERBOSE").is_some() {
                for line in first_touches(&cfg, &with) {
                    eprintln!("{line}");
                }
                if std::env::var("DUMP").ok() == Some(trial.to_string()) {
                    println!("{text}");
                }
                eprintln!(
                    "trial {trial}: with prediction: grasp {:?} path {:?} collisions {} final {:.1} mm",
                    with.t_grasp_s,
                    with.path_number(),
                    with.collision_ticks,
                    with.final_position_error_mm
                );
            }
            continue;
        }
        cfg.pipeline.prediction = false;
        cfg.duration_s = 20.0;
        let without = sim::run(&cfg)?;
        if without.grasped {
            if std::env::var_os("VERBOSE").is_some() {
                eprintln!(
                    "trial {trial}: ok with prediction (C{}, {:.2} s) but the direct path grasps too at {:.2} s",
                    with.path_number().unwrap_or(0),
                    with.t_grasp_s.unwrap_or(f64::NAN),
                    without.t_grasp_s.unwrap_or(f64::NAN)
                );
            }
            continue;
        }
        found += 1;
        println!(
            "# trial {trial}: grasp {:.2} s via C{}, clearance {:.1} mm; direct: not grasped, final error {:.1} mm, collisions {}\n{text}",
            with.t_grasp_s.unwrap_or(f64::NAN),
            with.path_number().unwrap_or(0),
            with.min_clearance_mm,
            without.final_position_error_mm,
            without.collision_ticks
        );
    }
    eprintln!("{found} layouts of {trials} trials");
    Ok(())
}

/// Where a run first let a link touch an obstacle: one line per touching
/// (link, obstacle) pair at the first sample with clearance <= 0.
fn first_touches(cfg: &sim::SimConfig, r: &sim::SimResult) -> Vec<String> {
    let Some(sm) = r.samples.iter().find(|s| s.clearance_mm <= 0.0) else {
        return Vec::new();
    };
    let f = cfg.true_arm.frames(&sm.q);
    let mut buf = [pursuit_core::Obstacle::still(pursuit_core::Point::zeros(), 0.0);
        pursuit_core::MAX_OBSTACLES];
    let n = cfg.scene.obstacles_at(sm.t, &mut buf);
    let mut out = Vec::new();
    for k in 1..=f.links() {
        let (a, b) = f.link(k);
        for (j, o) in buf[..n].iter().enumerate() {
            let d = pursuit_core::geometry::segment_point_distance(a, b, o.centre) - o.radius;
            if d <= 0.0 {
                out.push(format!(
                    "  first touch t={:.3} phase {:?} link {k} obstacle {j} depth {d:.1}",
                    sm.t, sm.phase
                ));
            }
        }
    }
    out
}
