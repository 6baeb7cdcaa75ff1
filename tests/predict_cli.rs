//! `pursuit predict` on files: good input (three columns), a bad line, a missing file.

use pursuit_core::predict::PredictMode;
use std::path::PathBuf;

/// A fresh temporary folder, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let d =
            std::env::temp_dir().join(format!("pursuit-predict-cli-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("creates temp dir");
        Self(d)
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).expect("writes");
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn line_csv(n: usize) -> String {
    let mut s = String::from("x,y\n");
    for j in 0..n {
        s += &format!("{},{}\n", 5 * j, 5 * j);
    }
    s
}

#[test]
fn good_file_gives_k_points() {
    let dir = TempDir::new("good");
    let input = dir.write("line.csv", &line_csv(40));
    for mode in PredictMode::ALL {
        let out = pursuit_client::reproduction::predict::run(&input, 7, mode, 1.0, 40.0)
            .expect("predicts");
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[0], "x,y,radius");
        assert_eq!(lines.len(), 8, "{mode}");
        // The line continues: the 7th predicted point is (5*46, 5*46).
        let last: Vec<f64> = lines[7]
            .split(',')
            .map(|v| v.parse().expect("a number"))
            .collect();
        assert_eq!(last.len(), 3, "{mode}");
        assert!(
            (last[0] - 230.0).abs() < 1e-6 && (last[1] - 230.0).abs() < 1e-6,
            "{mode}: {last:?}"
        );
        // The radius: none for the paper's methods, else about zero on an exact line.
        match mode {
            PredictMode::Paper | PredictMode::Signed => assert!(last[2].is_nan(), "{mode}"),
            _ => assert!(last[2].is_finite() && last[2] < 1e-3, "{mode}: {last:?}"),
        }
    }
}

#[test]
fn bad_number_names_the_line() {
    let dir = TempDir::new("bad");
    let mut text = line_csv(10);
    text = text.replace("25,25", "25,2x5"); // data line 6 -> file line 7
    let input = dir.write("bad.csv", &text);
    let e = pursuit_client::reproduction::predict::run(&input, 5, PredictMode::Poly, 1.0, 40.0)
        .expect_err("bad number");
    let msg = format!("{e:#}");
    assert!(msg.contains("line 7"), "{msg}");
    assert!(msg.contains("bad.csv"), "{msg}");
    assert!(msg.contains("2x5"), "{msg}");
}

#[test]
fn missing_file_is_named() {
    let dir = TempDir::new("missing");
    let input = dir.0.join("nope.csv");
    let e = pursuit_client::reproduction::predict::run(&input, 5, PredictMode::Poly, 1.0, 40.0)
        .expect_err("missing file");
    assert!(format!("{e:#}").contains("nope.csv"), "{e:#}");
}

#[test]
fn bad_flags_and_too_few_points_are_refused() {
    let dir = TempDir::new("flags");
    let input = dir.write("two.csv", "0,0\n1,1\n");
    let run = |k, mode, dx, cutoff| {
        pursuit_client::reproduction::predict::run(&input, k, mode, dx, cutoff)
            .map_err(|e| format!("{e:#}"))
    };
    assert!(
        run(0, PredictMode::Poly, 1.0, 40.0)
            .expect_err("k 0")
            .contains("--horizon")
    );
    assert!(
        run(10_001, PredictMode::Poly, 1.0, 40.0)
            .expect_err("k big")
            .contains("--horizon")
    );
    assert!(
        run(5, PredictMode::Poly, 0.0, 40.0)
            .expect_err("dx")
            .contains("--dx")
    );
    assert!(
        run(5, PredictMode::Poly, 1.0, 1.0)
            .expect_err("cutoff")
            .contains("--cutoff")
    );
    let e = run(5, PredictMode::Paper, 1.0, 40.0).expect_err("too few");
    assert!(e.contains("too few points") && e.contains("two.csv"), "{e}");
    assert_eq!(
        run(3, PredictMode::Multi, 1.0, 40.0)
            .expect("2 points suffice")
            .lines()
            .count(),
        4
    );
    assert_eq!(
        run(3, PredictMode::Poly, 1.0, 40.0)
            .expect("2 points suffice")
            .lines()
            .count(),
        4
    );
}
