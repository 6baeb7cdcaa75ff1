//! The recorder loses nothing while it stalls for less than its buffer room, and
//! counts what it loses beyond it (issue 13): `pursuit record` on a 1 kHz plant is
//! stopped (SIGSTOP) for 150 ms, which the 256-sample room of `joint_state` covers,
//! and in another recording for 800 ms, which it does not. The first file has every
//! joint state in sequence; the second counts the gap in its `pursuit.losses`
//! metadata and on stderr, and received + lost adds up to the sequence span.

mod common;
mod observe;

use std::time::Duration;

use common::Proc;
use nix::sys::signal::Signal;

/// Records `prefix` for 2.5 s, stalled for `stall` after 1 s; returns the file, the
/// recorder's log and the joint-state sequences recorded.
fn record_with_stall(
    prefix: &str,
    dir: &std::path::Path,
    tag: &str,
    stall: Duration,
) -> (std::path::PathBuf, String, Vec<u64>) {
    let file = dir.join(format!("{tag}.mcap"));
    let log = dir.join(format!("{tag}.log"));
    let file_s = file.display().to_string();
    let mut rec = Proc::start(
        "pursuit",
        &[
            "record",
            "--prefix",
            prefix,
            "--out",
            &file_s,
            "--duration",
            "2.5",
        ],
        &log,
    );
    observe::wait_line(&log, "pursuit record: recording", Duration::from_secs(15));
    std::thread::sleep(Duration::from_secs(1));
    rec.signal(Signal::SIGSTOP);
    std::thread::sleep(stall);
    rec.signal(Signal::SIGCONT);
    let status = rec
        .wait_for(Duration::from_secs(15))
        .expect("recorder exits");
    assert!(status.success(), "pursuit record exit {status}");
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    let mut seqs = Vec::new();
    let mut topics = std::collections::BTreeMap::new();
    pursuit_record::reader::read::<pursuit_record::reader::ReadError>(&file, |_, item| {
        match item {
            pursuit_record::reader::Item::Channel { id, topic, .. } => {
                topics.insert(id, topic.to_owned());
            }
            pursuit_record::reader::Item::Message {
                channel_id, data, ..
            } if topics.get(&channel_id).map(String::as_str) == Some("/joint_state") => {
                let m =
                    <pursuit_interface::JointState as pursuit_interface::Message>::from_bytes(data)
                        .expect("a joint state");
                seqs.push(m.header.sequence);
            }
            _ => {}
        }
        Ok(())
    })
    .expect("a complete file");
    (file, text, seqs)
}

#[test]
fn a_short_stall_loses_nothing_a_long_one_is_counted() {
    let prefix = common::prefix("loss");
    let dir = common::temp_dir("loss");
    let mut plant = Proc::start(
        "sim-plant",
        &["--prefix", &prefix, "--no-scene", "--duration", "30"],
        &dir.join("sim-plant.log"),
    );
    std::thread::sleep(Duration::from_millis(500));

    let (file, log, seqs) = record_with_stall(&prefix, &dir, "short", Duration::from_millis(150));
    assert!(seqs.len() > 2000, "{} joint states", seqs.len());
    assert!(
        seqs.windows(2).all(|w| w[1] == w[0] + 1),
        "a gap after a 150 ms stall"
    );
    let m = pursuit_record::reader::metadata(&file, pursuit_record::writer::LOSSES_METADATA)
        .expect("readable")
        .expect("losses metadata");
    assert_eq!(m["joint_state.lost"], "0", "{m:?}");
    assert!(!log.contains("warning: lost"), "{log}");

    let (file, log, seqs) = record_with_stall(&prefix, &dir, "long", Duration::from_millis(800));
    let m = pursuit_record::reader::metadata(&file, pursuit_record::writer::LOSSES_METADATA)
        .expect("readable")
        .expect("losses metadata");
    let lost: u64 = m["joint_state.lost"].parse().expect("a count");
    let received: u64 = m["joint_state.received"].parse().expect("a count");
    let span = seqs.last().expect("some") - seqs.first().expect("some") + 1;
    assert!(
        lost > 0,
        "an 800 ms stall at 1 kHz with 256 samples of room lost nothing: {m:?}"
    );
    assert_eq!(received, seqs.len() as u64);
    assert_eq!(
        received + lost,
        span,
        "received + lost is the sequence span: {m:?}"
    );
    assert!(
        log.contains(&format!(
            "warning: lost {lost} samples of joint_state (buffer 256 samples)"
        )),
        "{log}"
    );
    assert_eq!(
        m["lost"], m["joint_state.lost"],
        "only joint_state publishes: {m:?}"
    );

    assert!(
        plant.stop(Duration::from_secs(5)).success(),
        "sim-plant exit"
    );
    common::remove_shm(&prefix);
    let _ = std::fs::remove_dir_all(&dir);
}
