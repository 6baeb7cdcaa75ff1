//! `pursuit simulate` and `pursuit suite`: the offline yardstick. Same seed, same
//! bytes; `simulate` with the paper's keys set takes the path `reproduce synthetic`
//! takes; `--set` and refused
//! scenes name what is wrong; every suite row reruns alone.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use pursuit_client::reproduction::{PAPER_METHOD, synthetic};
use pursuit_client::score::output::ScoreOutput;
use pursuit_client::score::{scene, suite};
use pursuit_core::scenario::Override;
use serde_json::Value;

/// A scene's results that a suite row and a rerun of it with `simulate` share.
const RESULT_KEYS: [&str; 6] = [
    "grasped",
    "t_grasp_s",
    "path",
    "min_clearance_mm",
    "collisions",
    "first_contact",
];

fn pursuit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pursuit"))
        .args(args)
        .output()
        .expect("run pursuit")
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pursuit-score-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn refused(o: &Output) -> String {
    assert!(
        !o.status.success(),
        "accepted: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn simulate_fig12_is_reproduce_synthetic_and_the_same_bytes_twice() {
    let rows = synthetic::rows().expect("reproduce synthetic");
    let with = rows
        .iter()
        .find(|r| r.prediction)
        .expect("the prediction row");
    // fig12 runs the default method; `reproduce synthetic` pins the paper's, so
    // `simulate` with the paper's keys set is the same loop, sample for sample.
    let paper = PAPER_METHOD.map(|s| Override::parse(s).expect("override parses"));
    let run = scene::run(&pursuit_client::scenarios::load("fig12", &paper).expect("fig12"))
        .expect("runs");
    assert_eq!(run.result.t_grasp_s, with.result.t_grasp_s);
    assert_eq!(run.result.path_number(), with.result.path_number());
    assert_eq!(run.result.samples, with.result.samples);

    let d = temp_dir("twice");
    let (a, b) = (d.join("a"), d.join("b"));
    for dir in [&a, &b] {
        let mut args = vec!["simulate", "--scenario", "fig12", "--json"];
        for set in PAPER_METHOD {
            args.extend(["--set", set]);
        }
        args.extend(["--out", dir.to_str().expect("utf-8")]);
        let out = ok(&pursuit(&args));
        let v: Value = serde_json::from_str(&out).expect("one JSON object");
        assert_eq!(v["scenario"], "fig12");
        assert_eq!(v["grasped"], true);
        assert_eq!(
            v["path"],
            format!("C{}", with.result.path_number().expect("a plan"))
        );
        let t = v["t_grasp_s"].as_f64().expect("a grasp time");
        assert!(
            (t - with.result.t_grasp_s.expect("grasped")).abs() < 1e-3,
            "{t}"
        );
        for key in [
            "min_clearance_mm",
            "collisions",
            "final_position_error_mm",
            "final_orientation_error_rad",
            "first_contact",
        ] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
        let files: Vec<&str> = v["files"]
            .as_array()
            .expect("files")
            .iter()
            .filter_map(Value::as_str)
            .collect();
        for f in [
            "summary.json",
            "trajectory.csv",
            "path.svg",
            "errors.svg",
            "scenario.toml",
        ] {
            assert!(files.contains(&f), "{f} not in {files:?}");
        }
    }
    for f in ["summary.json", "trajectory.csv", "path.svg", "errors.svg"] {
        assert_eq!(
            read(&a.join(f)),
            read(&b.join(f)),
            "{f} differs between two runs"
        );
    }
    // 100 Hz samples of a 12 s scene.
    let csv = String::from_utf8(read(&a.join("trajectory.csv"))).expect("utf-8");
    assert_eq!(csv.lines().count(), 1 + 1201, "header and 1201 rows");
    std::fs::remove_dir_all(&d).expect("cleanup");
}

#[test]
fn set_errors_name_the_key_and_the_process_exits_non_zero() {
    let e = refused(&pursuit(&["simulate", "--set", "planner.predction=false"]));
    assert!(e.contains("planner.predction"), "{e}");
    let e = refused(&pursuit(&["simulate", "--set", "sensor.noise_mm=lots"]));
    assert!(e.contains("sensor.noise_mm"), "{e}");
    let e = refused(&pursuit(&[
        "suite",
        "--count",
        "2",
        "--set",
        "controller.ee_avoidance=sideways",
    ]));
    assert!(
        e.contains("controller.ee_avoidance") && e.contains("sideways"),
        "{e}"
    );
    let e = refused(&pursuit(&["suite", "--count", "2", "--set", "nothing"]));
    assert!(e.contains("KEY=VALUE"), "{e}");
    for bad in [["--count", "0"], ["--jobs", "0"]] {
        let e = refused(&pursuit(&["suite", bad[0], bad[1]]));
        assert!(e.contains(bad[0]), "{e}");
    }
    // An accepted override changes the run.
    let out = ok(&pursuit(&[
        "simulate",
        "--set",
        "planner.prediction=false",
        "--json",
        "--out",
        temp_dir("set").to_str().expect("utf-8"),
    ]));
    let v: Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["path"], "C1");
}

#[test]
fn a_scene_with_an_obstacle_on_the_arm_is_refused_naming_it() {
    let d = temp_dir("refused");
    let f = d.join("overlap.toml");
    std::fs::write(
        &f,
        "name = \"overlap\"\nduration_s = 5.0\n[arm]\nlengths_mm = [150.0, 150.0, 150.0]\n\
         initial_rad = [0.0, 0.0, 0.0]\n[object]\n\
         motion = { kind = \"static\", at_mm = [200.0, 200.0] }\n\
         attitude = { kind = \"constant\", psi_rad = 0.5 }\n\
         [[obstacles]]\nname = \"Wall\"\nradius_mm = 20.0\n\
         motion = { kind = \"static\", at_mm = [225.0, 5.0] }\n",
    )
    .expect("write");
    let e = refused(&pursuit(&[
        "simulate",
        "--scenario",
        f.to_str().expect("utf-8"),
    ]));
    assert!(
        e.contains("\"Wall\"") && e.contains("link 2") && e.contains("15.0 mm"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).expect("cleanup");
}

fn strip_timing(mut v: Value) -> Value {
    for k in ["elapsed_s", "scenes_per_s", "jobs"] {
        v.as_object_mut().expect("object").remove(k);
    }
    v
}

#[test]
fn same_seed_same_scoreboard_whatever_the_jobs_and_rows_rerun_alone() {
    let args = |jobs: usize| suite::SuiteArgs {
        count: 12,
        seed: 5,
        output: ScoreOutput {
            json: true,
            ..Default::default()
        },
        distribution: None,
        jobs: Some(jobs),
    };
    let a = suite::run(&args(1)).expect("suite");
    let b = suite::run(&args(2)).expect("suite");
    assert_eq!(strip_timing(a.to_json()), strip_timing(b.to_json()));
    let c = suite::run(&suite::SuiteArgs { seed: 6, ..args(2) }).expect("suite");
    assert_ne!(strip_timing(a.to_json()), strip_timing(c.to_json()));
    let j = a.to_json();
    assert_eq!(j["count"], 12);
    let rows = j["scenes"].as_array().expect("rows");
    assert_eq!(rows.len(), 12);
    for k in std::iter::once("name").chain(RESULT_KEYS) {
        let key = if k == "name" { "scenario" } else { k };
        assert!(rows[0].get(key).is_some(), "row lacks {key}");
    }
    let grasped = rows.iter().filter(|r| r["grasped"] == true).count();
    assert_eq!(j["grasped"], grasped);

    // The CLI writes every scene; one of them, rerun alone, gives its row.
    let d = temp_dir("suite");
    let out = ok(&pursuit(&[
        "suite",
        "--count",
        "3",
        "--seed",
        "5",
        "--json",
        "--out",
        d.to_str().expect("utf-8"),
    ]));
    let v: Value = serde_json::from_str(&out).expect("json");
    assert!(d.join("overview.svg").is_file() && d.join("suite.json").is_file());
    let row = &v["scenes"][2];
    let name = row["scenario"].as_str().expect("name");
    assert_eq!(
        row, &rows[2],
        "a 3-scene suite's row 2 is the 12-scene suite's row 2"
    );
    let file = d.join("scenes").join(format!("{name}.toml"));
    let again: Value = serde_json::from_str(&ok(&pursuit(&[
        "simulate",
        "--scenario",
        file.to_str().expect("utf-8"),
        "--json",
        "--out",
        d.join("rerun").to_str().expect("utf-8"),
    ])))
    .expect("json");
    for k in RESULT_KEYS {
        assert_eq!(again[k], row[k], "{k}");
    }
    std::fs::remove_dir_all(&d).expect("cleanup");
}

#[test]
fn a_distribution_file_shapes_the_scenes_is_written_back_and_bad_ones_are_refused() {
    let dir = temp_dir("distribution");
    let file = dir.join("four_joints.toml");
    std::fs::write(
        &file,
        "joint_counts = [4]\nobstacle_count = [3, 3]\nobstacle_speed_mm_s = [30, 40]\n",
    )
    .expect("write");
    let out = dir.join("suite");
    let text = ok(&pursuit(&[
        "suite",
        "--count",
        "4",
        "--jobs",
        "2",
        "--json",
        "--distribution",
        file.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]));
    let j: Value = serde_json::from_str(&text).expect("json");
    let rows = j["scenes"].as_array().expect("rows");
    assert_eq!(rows.len(), 4);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["scenario"], format!("suite-four_joints-1-{i:04}"), "{r}");
        assert_eq!(r["joints"], 4, "{r}");
        assert_eq!(r["obstacles"], 3, "{r}");
    }
    assert_eq!(
        j["distribution"]["obstacle_count"],
        serde_json::json!([3, 3])
    );
    let changed: Vec<&str> = j["distribution_changed"]
        .as_array()
        .expect("changed")
        .iter()
        .map(|v| v.as_str().expect("str"))
        .collect();
    assert_eq!(changed.len(), 3, "{changed:?}");
    assert!(changed.iter().any(|c| c.starts_with("joint_counts")));
    // The written distribution reads back to the same scoreboard.
    let again = ok(&pursuit(&[
        "suite",
        "--count",
        "4",
        "--jobs",
        "1",
        "--json",
        "--distribution",
        out.join("distribution.toml").to_str().expect("utf-8"),
    ]));
    let again: Value = serde_json::from_str(&again).expect("json");
    let rows_again = again["scenes"].as_array().expect("rows");
    assert_eq!(rows_again.len(), rows.len());
    for (a, b) in rows.iter().zip(rows_again) {
        // The same scene under the written file's name.
        let unnamed = |r: &Value| {
            let mut r = r.clone();
            r["scenario"] = Value::Null;
            r
        };
        assert_eq!(unnamed(a), unnamed(b));
        let name = b["scenario"].as_str().expect("name");
        assert!(name.starts_with("suite-distribution-1-"), "{name}");
    }
    // Without the file the scenes are the default distribution's.
    let default: Value = serde_json::from_str(&ok(&pursuit(&[
        "suite", "--count", "4", "--jobs", "2", "--json",
    ])))
    .expect("json");
    assert_ne!(
        strip_timing(default)["scenes"],
        strip_timing(j.clone())["scenes"]
    );

    for (body, names) in [
        ("obstacle_count = [3, 1]\n", "`obstacle_count`: is [3, 1]"),
        ("obstacle_count = [1, 40]\n", "<= 32"),
        ("joint_counts = [4, 13]\n", "`joint_counts`: has 13"),
        ("obstacle_cnt = [1, 2]\n", "unknown field `obstacle_cnt`"),
        ("reach_mm = [900, 800]\n", "`reach_mm`"),
        ("joint_limit_rad = 1.0\n", "`start_base_rad`"),
        ("reach_mm = 800\n", "reach_mm"),
    ] {
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, body).expect("write");
        let e = refused(&pursuit(&[
            "suite",
            "--count",
            "2",
            "--distribution",
            bad.to_str().expect("utf-8"),
        ]));
        assert!(e.contains(names) && e.contains("bad.toml"), "{body}: {e}");
    }
    let e = refused(&pursuit(&[
        "suite",
        "--distribution",
        "/nonexistent/d.toml",
    ]));
    assert!(
        e.contains("cannot read distribution file /nonexistent/d.toml"),
        "{e}"
    );
}

#[test]
fn the_shipped_distributions_load_and_each_differs_from_the_default() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/distributions");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("config/distributions") {
        let p = e.expect("entry").path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        let d = suite::load_distribution(&p).unwrap_or_else(|e| panic!("{}: {e:#}", p.display()));
        assert!(
            !suite::changed_keys(&d).is_empty(),
            "{} is the default distribution",
            p.display()
        );
        n += 1;
    }
    assert!(n >= 4, "{n} distribution files in {}", dir.display());
}

/// Until 2026-12-24 a scene of a distribution file was renamed only after it had
/// been built, so a bad `--set` refused with `--distribution` named the default
/// distribution's scene (`suite-1-0000`), not the one the suite would run.
#[test]
fn a_bad_override_names_the_scene_of_the_distribution_file() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/distributions/crowded.toml");
    let d = suite::load_distribution(&file).expect("crowded loads");
    let source = suite::Source::of(Some(&file));
    let bad = [Override::parse("controller.constrained.stop_distance_mm=-1").expect("parses")];
    let e = format!(
        "{:#}",
        suite::scene(&d, &source, 1, 0, &bad).expect_err("refused")
    );
    assert!(
        e.contains("suite-crowded-1-0000") && e.contains("stop_distance_mm"),
        "{e}"
    );
    // Good overrides keep the name; the default distribution keeps its own names.
    let (s, _, _) = suite::scene(&d, &source, 1, 3, &[]).expect("scene");
    assert_eq!(s.name, "suite-crowded-1-0003");
    assert!(
        s.description.contains("from distribution"),
        "{}",
        s.description
    );
    let (s, _, _) =
        suite::scene(&Default::default(), &suite::Source::default(), 1, 3, &[]).expect("scene");
    assert_eq!(s.name, "suite-1-0003");
}
