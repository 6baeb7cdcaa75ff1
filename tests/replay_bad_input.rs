//! `pursuit replay` on bad input (issue 13), end to end: a truncated recording, a
//! foreign file, an unknown `--only` service and a bad `--speed` each stop it before
//! it publishes anything, with an error naming the file and the byte offset (or the
//! argument). The library's checks, case by case, are in
//! `record/tests/bad_files.rs`.

mod common;
mod observe;

use std::time::Duration;

use common::Proc;

#[test]
fn bad_recordings_and_arguments_are_refused_before_anything_is_published() {
    let prefix = common::prefix("rbad");
    let dir = common::temp_dir("rbad");
    // A real recording of a plant and a scene (no daemon), 1.5 s.
    let mut plant = Proc::start(
        "sim-plant",
        &["--prefix", &prefix, "--duration", "20"],
        &dir.join("sim-plant.log"),
    );
    let good = dir.join("good.mcap");
    let good_s = good.display().to_string();
    let (status, _o, err) = common::pursuit(&[
        "record",
        "--prefix",
        &prefix,
        "--out",
        &good_s,
        "--duration",
        "1.5",
    ]);
    assert!(status.success(), "pursuit record: {err}");
    assert!(
        plant.stop(Duration::from_secs(5)).success(),
        "sim-plant exit"
    );
    common::remove_shm(&prefix);
    let bytes = std::fs::read(&good).expect("recording");

    let replay = |file: &str, extra: &[&str]| {
        let mut args = vec!["replay", file, "--prefix", &prefix];
        args.extend_from_slice(extra);
        let (status, _out, err) = common::pursuit(&args);
        assert!(
            !status.success(),
            "replay of {file} {extra:?} succeeded: {err}"
        );
        assert!(
            !err.contains("publishing"),
            "published before refusing: {err}"
        );
        err
    };
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).expect("write");
    let cut_s = cut.display().to_string();
    let err = replay(&cut_s, &[]);
    assert!(err.contains(&cut_s), "{err}");
    assert!(
        err.contains("at byte offset") || err.contains("of the chunk at byte offset"),
        "{err}"
    );

    let foreign = dir.join("trajectory.csv");
    std::fs::write(&foreign, "t,x,y\n0,1,2\n").expect("write");
    let foreign_s = foreign.display().to_string();
    let err = replay(&foreign_s, &["--only", "observation"]);
    assert!(
        err.contains(&foreign_s) && err.contains("not an MCAP file"),
        "{err}"
    );
    assert!(err.contains("at byte offset 0"), "{err}");

    let err = replay(&good_s, &["--only", "observation,camera"]);
    assert!(err.contains("--only: no service \"camera\""), "{err}");
    assert!(
        err.contains("joint_state, joint_command, observation"),
        "{err}"
    );
    let err = replay(&good_s, &["--speed", "0"]);
    assert!(err.contains("--speed 0"), "{err}");

    // The good file passes the check and would replay what it holds.
    let (status, _o, err) =
        common::pursuit(&["replay", &good_s, "--check", "--only", "observation"]);
    assert!(status.success(), "{err}");
    assert!(
        err.contains("checked") && err.contains("observation"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
