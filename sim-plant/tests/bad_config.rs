//! Each bad config stops start-up with a non-zero exit and a message naming the file,
//! the key and the reason.

mod common;

use std::path::PathBuf;

fn config_file(n: u32, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("{}.plant.toml", common::prefix(n)));
    std::fs::write(&path, text).expect("write config");
    path
}

fn refused(n: u32, text: &str) -> (String, String) {
    let path = config_file(n, text);
    let shown = path.display().to_string();
    let (status, stderr) = common::run_to_exit(
        &common::prefix(n),
        &["--config", &shown, "--duration", "0.2"],
    );
    let _ = std::fs::remove_file(&path);
    assert!(!status.success(), "refused: {stderr}");
    assert!(stderr.contains(&shown), "names the file: {stderr}");
    (shown, stderr)
}

#[test]
fn unknown_key() {
    let (file, e) = refused(1, "[arm]\nrate_hz = 1000\nwatchdg_ms = 10\n");
    assert!(
        e.contains(&format!(
            "{file}: key `arm.watchdg_ms`: unknown field `watchdg_ms`"
        )),
        "{e}"
    );
}

#[test]
fn wrong_type() {
    let (file, e) = refused(2, "[arm]\nrate_hz = \"fast\"\n");
    assert!(
        e.contains(&format!(
            "{file}: key `arm.rate_hz`: invalid type: string \"fast\", expected f64"
        )),
        "{e}"
    );
}

#[test]
fn out_of_range_value() {
    let (file, e) = refused(3, "[arm]\nrate_hz = 0\n");
    assert!(
        e.contains(&format!(
            "{file}: key `arm.rate_hz`: 0 is outside [100, 10000]"
        )),
        "{e}"
    );
}

#[test]
fn missing_file() {
    let path = std::env::temp_dir().join(format!("{}-absent.toml", common::prefix(4)));
    let shown = path.display().to_string();
    let (status, e) = common::run_to_exit(&common::prefix(4), &["--config", &shown]);
    assert!(!status.success());
    assert!(e.contains(&format!("{shown}: no such config file")), "{e}");
}

#[test]
fn both_halves_off_and_unknown_scenario_are_refused() {
    let (status, e) = common::run_to_exit(&common::prefix(5), &["--no-arm", "--no-scene"]);
    assert!(!status.success());
    assert!(e.contains("nothing to run"), "{e}");
    let (status, e) = common::run_to_exit(&common::prefix(6), &["--scenario", "fig99"]);
    assert!(!status.success());
    assert!(e.contains("fig99") && e.contains("fig12"), "{e}");
}
