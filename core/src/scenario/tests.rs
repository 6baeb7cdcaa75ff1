//! Scenario files: overrides, start geometry, warnings, round trip.

use super::*;

fn fig12() -> &'static str {
    builtin::text("fig12").expect("fig12 is built in")
}

fn set(args: &[&str]) -> Result<Scenario, ScenarioError> {
    let o: Vec<Override> = args
        .iter()
        .map(|a| Override::parse(a).expect("parses"))
        .collect();
    Scenario::from_toml_with(fig12(), &o)
}

#[test]
fn overrides_reach_any_key_by_its_dotted_path() {
    let s = set(&[
        "planner.prediction=false",
        "controller.ee_avoidance=apf",
        "sensor.noise_mm=1.0",
        "obstacles[2].radius_mm=20",
        "arm.initial_rad[0]=0.5",
        "grasp.position_mm = 3",
    ])
    .expect("valid overrides");
    assert!(!s.planner.prediction);
    assert_eq!(s.controller.ee_avoidance, crate::avoid::EeAvoidance::Apf);
    assert_eq!(s.sensor.noise_mm, 1.0);
    assert_eq!(s.obstacles[2].radius_mm, 20.0);
    assert_eq!(s.arm.initial_rad[0], 0.5);
    assert_eq!(s.grasp.position_mm, 3.0);
    // Later overrides win; a table the file lacks is created.
    let text = "name = \"x\"\nduration_s = 5.0\n[arm]\nlengths_mm = [150.0, 150.0, 150.0]\n\
                initial_rad = [0.1, 0.2, 0.3]\n[object]\n\
                motion = { kind = \"static\", at_mm = [200.0, 200.0] }\n\
                attitude = { kind = \"constant\", psi_rad = 0.5 }\n";
    let o = [
        Override::parse("planner.observe_s=2").expect("parses"),
        Override::parse("planner.observe_s=3").expect("parses"),
    ];
    let s = Scenario::from_toml_with(text, &o).expect("valid");
    assert_eq!(s.planner.observe_s, 3.0);
}

#[test]
fn override_errors_name_the_key() {
    let msg = |args: &[&str]| set(args).expect_err("refused").to_string();
    let m = msg(&["planner.predction=false"]);
    assert!(
        m.contains("planner.predction") && m.contains("predction"),
        "{m}"
    );
    let m = msg(&["sensor.noise_mm=abc"]);
    assert!(m.contains("sensor.noise_mm"), "{m}");
    let m = msg(&["sensor.noise_mm=500"]);
    assert!(m.contains("sensor.noise_mm") && m.contains("500"), "{m}");
    let m = msg(&["controller.ee_avoidance=sideways"]);
    assert!(
        m.contains("controller.ee_avoidance") && m.contains("sideways"),
        "{m}"
    );
    let m = msg(&["obstacles[9].radius_mm=20"]);
    assert!(
        m.contains("obstacles[9].radius_mm") && m.contains("4 elements"),
        "{m}"
    );
    let m = msg(&["name.x=1"]);
    assert!(m.contains("name.x") && m.contains("string"), "{m}");
    for bad in ["planner.prediction", "=1", "a..b=1", "a[x]=1", "a[1=2"] {
        assert!(Override::parse(bad).is_err(), "{bad} accepted");
    }
}

#[test]
fn unquoted_text_is_a_string_and_toml_values_keep_their_type() {
    let o = Override::parse("controller.ee_avoidance=apf").expect("parses");
    assert_eq!(o.value, toml::Value::String("apf".into()));
    let o = Override::parse("a=\"apf\"").expect("parses");
    assert_eq!(o.value, toml::Value::String("apf".into()));
    let o = Override::parse("a=1").expect("parses");
    assert_eq!(o.value, toml::Value::Integer(1));
    let o = Override::parse("a=[1.0, 2.5]").expect("parses");
    assert!(matches!(o.value, toml::Value::Array(ref a) if a.len() == 2));
}

#[test]
fn an_obstacle_on_the_arm_at_the_start_is_refused_by_name_and_overlap() {
    let s = Scenario::from_toml(fig12()).expect("fig12");
    let frames = ArmModel::new(&s.arm.lengths_mm)
        .expect("arm")
        .frames(&joints_from(&s.arm.initial_rad).expect("q"));
    let (a, b) = frames.link(3);
    let mid = (a + b) / 2.0;
    let over = format!(
        "obstacles[1].motion={{ kind = \"static\", at_mm = [{}, {}] }}",
        mid.x, mid.y
    );
    let err = set(&[&over]).expect_err("overlap refused");
    match &err {
        ScenarioError::ObstacleOverlapsArm {
            index,
            name,
            overlap_mm,
            ..
        } => {
            assert_eq!(*index, 1);
            assert_eq!(name, "C");
            assert!((overlap_mm - 15.0).abs() < 1e-6, "{overlap_mm}");
        }
        e => panic!("wrong error {e}"),
    }
    assert!(err.to_string().contains("\"C\""), "{err}");
    assert!(err.to_string().contains("15.0 mm"), "{err}");
    // The object inside an obstacle.
    let p = s.object.motion.position(0.0);
    let inside = format!(
        "obstacles[3].motion={{ kind = \"static\", at_mm = [{}, {}] }}",
        p.x + 5.0,
        p.y
    );
    let err = set(&[&inside]).expect_err("object inside refused");
    assert!(
        matches!(&err, ScenarioError::ObjectInsideObstacle { index: 3, name, depth_mm } if name == "E" && (depth_mm - 10.0).abs() < 1e-6),
        "{err}"
    );
}

#[test]
fn an_object_out_of_reach_gets_a_warning_with_its_closest_distance() {
    let s = set(&[
        "object.motion={ kind = \"line\", start_mm = [2000.0, 0.0], velocity_mm_s = [-10.0, 0.0] }",
    ])
    .expect("runs");
    let w = s.warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    let ScenarioWarning::ObjectOutOfReach {
        closest_mm, at_s, ..
    } = w[0];
    assert!((closest_mm - 1880.0).abs() < 1e-6, "{closest_mm}");
    assert!((at_s - 12.0).abs() < 1e-9);
    assert!(
        Scenario::from_toml(fig12())
            .expect("fig12")
            .warnings()
            .is_empty()
    );
}

#[test]
fn every_builtin_round_trips_through_to_toml() {
    for (name, text) in builtin::BUILTIN {
        let s = Scenario::from_toml(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let back = Scenario::from_toml(&s.to_toml()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s, back, "{name}");
    }
}

#[test]
fn planner_mode_is_a_named_predictor_and_the_former_best_still_parses() {
    use crate::predict::PredictMode;
    let mode_of = |v: &str| set(&[&format!("planner.mode={v}")]).map(|s| s.planner.mode);
    assert_eq!(mode_of("multi"), Ok(PredictMode::Multi));
    assert_eq!(mode_of("poly"), Ok(PredictMode::Poly));
    assert_eq!(mode_of("best"), Ok(PredictMode::Poly));
    let e = mode_of("kalman").expect_err("unknown mode").to_string();
    assert!(
        e.contains("kalman") && e.contains("multi") && e.contains("poly"),
        "{e}"
    );
    let p = set(&["planner.mode=paper"])
        .expect("valid")
        .pipeline()
        .expect("valid");
    assert_eq!(p.predict.mode, PredictMode::Paper);
    // A file without the key gets the default predictor.
    let text: String = fig12()
        .lines()
        .filter(|l| !l.trim_start().starts_with("mode ="))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(
        Scenario::from_toml(&text).map(|s| s.planner.mode),
        Ok(PredictMode::Multi)
    );
}
