//! The `pursuit` binary itself: arguments, exit codes, JSON shape.

use std::process::Command;

fn pursuit(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pursuit"))
        .args(args)
        .output()
        .expect("run pursuit")
}

#[test]
fn reproduce_all_json_has_every_section_and_key() {
    let out = pursuit(&["reproduce", "all", "--json"]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let keys: &[(&str, &[&str])] = &[
        (
            "prediction",
            &["curve", "mode", "sigma_mm", "runs", "ssi", "ssi_last"],
        ),
        (
            "controller",
            &[
                "method",
                "speed_mm_s",
                "t_1mm_s",
                "final_pos_err_mm",
                "final_att_err_rad",
            ],
        ),
        (
            "jacobian_error",
            &["model", "final_pos_err_mm", "final_att_err_rad"],
        ),
        (
            "avoidance",
            &[
                "method",
                "obstacle",
                "reached",
                "t_reach_s",
                "min_ee_obstacle_mm",
                "min_clearance_mm",
            ],
        ),
        (
            "synthetic",
            &[
                "prediction",
                "grasped",
                "t_grasp_s",
                "path",
                "min_clearance_mm",
            ],
        ),
    ];
    let obj = v.as_object().expect("object");
    assert_eq!(
        obj.len(),
        keys.len(),
        "sections: {:?}",
        obj.keys().collect::<Vec<_>>()
    );
    let family = v["prediction"]
        .as_array()
        .map_or(0, |r| r.iter().filter(|r| r["table"] == "family").count());
    assert!(family > 0, "the prediction section has the family table");
    for (section, fields) in keys {
        let rows = v[section]
            .as_array()
            .unwrap_or_else(|| panic!("{section} is a list"));
        assert!(!rows.is_empty(), "{section} has rows");
        for row in rows {
            // The prediction section holds the paper's table and, marked
            // `"table": "family"`, our curve family with every mode side by side.
            let fields: &[&str] = if row.get("table").and_then(|t| t.as_str()) == Some("family") {
                &["curve", "sigma_mm", "runs", "modes", "models", "inside_pct"]
            } else {
                fields
            };
            for f in fields {
                assert!(row.get(f).is_some(), "{section} row lacks {f}: {row}");
            }
        }
    }
}

#[test]
fn reproduce_writes_figures_into_out() {
    let dir = std::env::temp_dir().join(format!("pursuit-cli-figs-{}", std::process::id()));
    let out = pursuit(&[
        "reproduce",
        "avoidance",
        "--out",
        dir.to_str().expect("utf-8 path"),
    ]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svgs: Vec<_> = std::fs::read_dir(&dir)
        .expect("out dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "svg"))
        .collect();
    assert!(
        svgs.len() >= 4,
        "one arm figure per avoidance case, got {}",
        svgs.len()
    );
    for e in &svgs {
        let text = std::fs::read_to_string(e.path()).expect("read svg");
        assert!(
            text.starts_with("<svg") || text.contains("<svg"),
            "{} is an SVG",
            e.path().display()
        );
    }
    std::fs::remove_dir_all(&dir).expect("clean up");
}

#[test]
fn bad_arguments_fail_with_a_message() {
    let out = pursuit(&["reproduce", "nonsense"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nonsense"));
    let out = pursuit(&["predict", "--input", "/no/such/file.csv"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/file.csv"));
}
