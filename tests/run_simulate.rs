//! `pursuit run --scenario FILE` agrees with `pursuit simulate` on the same file: on
//! generated suite scenes, three real processes over iceoryx2 grasp on the same path
//! and within 0.5 s of the offline closed loop.
//!
//! The scenes are the first three of `pursuit suite --seed 1` that the offline loop
//! grasps at least 3 s before the scene ends (a grasp is what there is to compare;
//! a later one could fall either side of the scene's end in real time) without
//! working against the avoidance constraints (never blocked, every link at least
//! [`CLEAR_MM`] from every obstacle) and on one path (no path change: when to change
//! is decided on the planner's clock, and a change a few hundred ms apart in the run
//! gave a grasp 3.5 s later in one CI run). Where the arm slides along a constraint
//! a few millimetres from an obstacle, the run and the offline loop part ways:
//! the run's estimates lag by an observation period, and which way the arm slips
//! round an obstacle decides the rest (README "Run and simulate": measured there).
//!
//! Both run with the joint-space motion planner off (`planner.motion = false`): it
//! grows a random tree, and from obstacle estimates a few millimetres and one
//! observation period apart (the run plans at 6.02 s, the offline loop at 6.00 s)
//! it grows another tree, so another path round the same obstacles and a grasp
//! about 0.6 s apart on a scene both grasp (suite-1-0001: 10.9 s or 11.6 s in the
//! run, 11.0 s offline). What is compared here is the real-time pipeline against
//! the offline one; with the planner on, the two are compared in the README.

mod common;

use pursuit_client::score::{scene, suite};
use pursuit_core::scenario::Override;
use pursuit_core::scenegen::Distribution;

/// Scenes compared.
const SCENES: usize = 3;
/// Scene indices looked through for them.
const LOOK_AT: u64 = 40;
/// Least clearance, mm, of a scene compared (the constraints act within 60 mm;
/// their stopping distance is 5 mm).
const CLEAR_MM: f64 = 20.0;

#[test]
fn run_agrees_with_simulate_on_generated_scenes() {
    let d = Distribution::default();
    let dir = common::temp_dir("simulate");
    let mut compared = 0;
    let no_motion = [Override::parse("planner.motion=false").expect("override")];
    for i in 0..LOOK_AT {
        if compared == SCENES {
            break;
        }
        let (s, _, _) =
            suite::scene(&d, &suite::Source::default(), 1, i, &no_motion).expect("scene");
        let offline = scene::summary(&scene::run(&s).expect("simulate"));
        let Some(t_sim) = offline.t_grasp_s.filter(|t| *t < s.duration_s - 3.0) else {
            continue;
        };
        if offline.blocked_s > 0.0
            || offline.path_changes > 0
            || offline.min_clearance_mm.is_none_or(|c| c < CLEAR_MM)
        {
            continue;
        }
        compared += 1;
        let file = dir.join(format!("{}.toml", s.name));
        std::fs::write(&file, s.to_toml()).expect("write scene");
        let prefix = common::prefix("simulate");
        let out = dir.join(&s.name);
        let (status, stdout, stderr) = common::pursuit(&[
            "run",
            "--json",
            "--prefix",
            &prefix,
            "--scenario",
            file.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ]);
        assert!(status.success(), "{}: pursuit run failed: {stderr}", s.name);
        let v: serde_json::Value = serde_json::from_str(&stdout)
            .unwrap_or_else(|e| panic!("{}: run --json: {e}: {stdout}", s.name));
        assert_eq!(
            v["grasped"], true,
            "{}: not grasped in the run: {v}",
            s.name
        );
        let t = v["t_grasp_s"].as_f64().expect("t_grasp_s");
        assert!(
            (t - t_sim).abs() <= 0.5,
            "{}: grasped at {t} s in the run, {t_sim} s offline",
            s.name
        );
        assert_eq!(
            v["path"].as_str(),
            offline.path.as_deref(),
            "{}: path in the run vs offline",
            s.name
        );
        assert!(
            common::shm_files(&prefix).is_empty(),
            "shared memory left: {:?}",
            common::shm_files(&prefix)
        );
        common::remove_shm(&prefix);
    }
    assert_eq!(
        compared, SCENES,
        "too few grasped scenes in the first {LOOK_AT}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
