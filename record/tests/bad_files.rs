//! `replay::check` on files that must be refused (issue 13): foreign, empty,
//! truncated (inside a record and at a record boundary), corrupted chunks, a
//! service channel with another schema (refused by name), a message of the wrong
//! size, and `--only` naming a channel the file lacks. Every error names the file
//! and the byte offset.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use pursuit_interface::{Observation, PROTOCOL_VERSION, Topic};
use pursuit_record::replay::{ReplayError, check};
use pursuit_record::schema::Wire;
use pursuit_record::writer::{ChannelCounts, Recording};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("pursuit-record-bad-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn observation(k: u64) -> Vec<u8> {
    let mut o = Observation::default();
    o.header.protocol_version = PROTOCOL_VERSION;
    o.header.source_id = 5;
    o.header.sequence = k;
    o.header.stamp_ns = 1_000_000_000 + k * 20_000_000;
    let mut b = Vec::new();
    o.put(&mut b);
    b
}

/// A valid recording with `n` observations, through the recorder's own writer.
fn recording(path: &Path, n: u64) {
    let mut r = Recording::create(path, BTreeMap::new()).expect("create");
    for k in 1..=n {
        let b = observation(k);
        r.write_service(Topic::Observation, k, 1_000_000_000 + k * 20_000_000, k, &b)
            .expect("write");
    }
    r.finish(
        &[(Topic::Observation, ChannelCounts::default())],
        BTreeMap::new(),
    )
    .expect("finish");
}

fn message(e: &ReplayError) -> String {
    let m = e.to_string();
    eprintln!("{m}");
    m
}

#[test]
fn a_good_file_passes_and_counts_its_messages() {
    let p = dir().join("good.mcap");
    recording(&p, 300);
    let c = check(&p, &[Topic::Observation]).expect("good file");
    assert_eq!(c.messages(), 300);
    assert!((c.duration_s() - 299.0 * 0.02).abs() < 1e-9);
    let all = check(&p, &[]).expect("good file");
    // Every service channel is declared (empty ones included); the derived ones are
    // not replayed.
    assert_eq!(all.channels.len(), Topic::COUNT);
    assert_eq!(all.skipped, vec!["/scene".to_owned(), "/errors".to_owned()]);
}

#[test]
fn foreign_and_empty_files_are_not_mcap_at_offset_zero() {
    let d = dir();
    let png = d.join("picture.png");
    std::fs::write(&png, b"\x89PNG\r\n\x1a\n0000000000000000").expect("write");
    let e = check(&png, &[]).expect_err("a PNG");
    let m = message(&e);
    assert!(m.contains("picture.png"), "{m}");
    assert!(m.contains("not an MCAP file"), "{m}");
    assert!(m.contains("89 50 4E 47"), "{m}");
    assert!(m.contains("at byte offset 0"), "{m}");
    let empty = d.join("empty.mcap");
    std::fs::write(&empty, b"").expect("write");
    let m = message(&check(&empty, &[]).expect_err("empty"));
    assert!(
        m.contains("empty file") && m.contains("byte offset 0"),
        "{m}"
    );
    let text = d.join("notes.mcap");
    std::fs::write(&text, "observation,1,2\n").expect("write");
    assert!(message(&check(&text, &[]).expect_err("text")).contains("not an MCAP file"));
}

#[test]
fn a_truncated_file_names_the_offset_of_the_cut_record() {
    let d = dir();
    let good = d.join("whole.mcap");
    recording(&good, 3000);
    let bytes = std::fs::read(&good).expect("read");
    // Cut inside the data: the record that runs past the end is named.
    let cut = d.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let e = check(&cut, &[]).expect_err("truncated");
    let m = message(&e);
    assert!(m.contains("cut.mcap"), "{m}");
    let ReplayError::Read(r) = &e else {
        panic!("{m}")
    };
    assert!(
        r.at.offset > 8 && r.at.offset < bytes.len() as u64 / 2,
        "{m}"
    );
    assert!(m.contains(&format!("byte offset {}", r.at.offset)), "{m}");
    assert!(m.contains("claims") || m.contains("ends inside"), "{m}");
    // Cut at the end magic: the footer is there, its magic is not.
    let nomagic = d.join("nomagic.mcap");
    std::fs::write(&nomagic, &bytes[..bytes.len() - 3]).expect("write");
    let m = message(&check(&nomagic, &[]).expect_err("no end magic"));
    assert!(m.contains("end magic") && m.contains("byte offset"), "{m}");
}

#[test]
fn a_file_cut_at_a_record_boundary_has_no_footer() {
    let d = dir();
    let good = d.join("b.mcap");
    recording(&good, 10);
    let bytes = std::fs::read(&good).expect("read");
    // Walk the framing to the end of the header record (opcode 1).
    let len = u64::from_le_bytes(bytes[9..17].try_into().expect("8 bytes"));
    let end_of_header = 8 + 9 + len as usize;
    let p = d.join("boundary.mcap");
    std::fs::write(&p, &bytes[..end_of_header]).expect("write");
    let m = message(&check(&p, &[]).expect_err("no footer"));
    assert!(m.contains("without MCAP's footer"), "{m}");
    assert!(m.contains(&format!("byte offset {end_of_header}")), "{m}");
}

#[test]
fn a_corrupted_chunk_is_refused_with_its_offset() {
    let d = dir();
    let good = d.join("c.mcap");
    recording(&good, 3000);
    let mut bytes = std::fs::read(&good).expect("read");
    // The first chunk (opcode 6) follows the header record.
    let len = u64::from_le_bytes(bytes[9..17].try_into().expect("8 bytes"));
    let chunk = 8 + 9 + len as usize;
    assert_eq!(bytes[chunk], 0x06, "a chunk after the header");
    for b in &mut bytes[chunk + 200..chunk + 260] {
        *b ^= 0x5a;
    }
    let p = d.join("corrupt.mcap");
    std::fs::write(&p, &bytes).expect("write");
    let m = message(&check(&p, &[]).expect_err("corrupt"));
    assert!(m.contains("corrupt.mcap"), "{m}");
    assert!(m.contains(&format!("byte offset {chunk}")), "{m}");
}

fn foreign_schema_file(path: &Path, name: &str, text: &str, payload: &[u8]) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).expect("create"));
    let mut w = mcap::Writer::new(f).expect("writer");
    let s = w
        .add_schema(name, "ros1msg", text.as_bytes())
        .expect("schema");
    let c = w
        .add_channel(s, "/observation", "ros1", &BTreeMap::new())
        .expect("channel");
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: c,
            sequence: 1,
            log_time: 1,
            publish_time: 1,
        },
        payload,
    )
    .expect("message");
    w.finish().expect("finish");
}

#[test]
fn a_channel_with_another_schema_is_refused_by_name() {
    let d = dir();
    let p = d.join("foreign-schema.mcap");
    foreign_schema_file(
        &p,
        "geometry_msgs/Point",
        "float64 x\nfloat64 y\nfloat64 z\n",
        &[0; 24],
    );
    let m = message(&check(&p, &[Topic::Observation]).expect_err("foreign schema"));
    assert!(m.contains("foreign-schema.mcap"), "{m}");
    assert!(m.contains("\"/observation\""), "{m}");
    assert!(m.contains("\"geometry_msgs/Point\""), "{m}");
    assert!(m.contains("\"pursuit/Observation\""), "{m}");
    assert!(m.contains("pursuit::Observation"), "{m}");
    assert!(m.contains("byte offset"), "{m}");
    // The right name with other fields (another protocol version) is refused too.
    let p = d.join("old-fields.mcap");
    foreign_schema_file(&p, "pursuit/Observation", "uint32 flags\n", &[0; 4]);
    let m = message(&check(&p, &[]).expect_err("other fields"));
    assert!(m.contains("lists other fields"), "{m}");
    // A channel that is not replayed is not checked.
    let e = check(&p, &[Topic::Status]).expect_err("no status channel");
    let m = message(&e);
    assert!(
        m.contains("no channel \"/status\"") && m.contains("(it has: observation)"),
        "{m}"
    );
}

#[test]
fn a_message_of_the_wrong_size_is_refused_with_its_place() {
    let d = dir();
    let p = d.join("short.mcap");
    let text = pursuit_record::schema::topic_schema(Topic::Observation).ros1_text();
    foreign_schema_file(&p, "pursuit/Observation", &text, &[0; 100]);
    let m = message(&check(&p, &[]).expect_err("short message"));
    assert!(
        m.contains("has 100 bytes, pursuit::Observation has 1080"),
        "{m}"
    );
    assert!(m.contains("record 2 of the chunk at byte offset"), "{m}");
}

#[test]
fn only_a_channel_the_file_lacks_is_an_error_listing_what_it_has() {
    let d = dir();
    let p = d.join("obs-only.mcap");
    let text = pursuit_record::schema::topic_schema(Topic::Observation).ros1_text();
    foreign_schema_file(&p, "pursuit/Observation", &text, &observation(1));
    assert_eq!(check(&p, &[Topic::Observation]).expect("ok").messages(), 1);
    let m = message(&check(&p, &[Topic::JointState]).expect_err("none"));
    assert!(m.contains("no channel \"/joint_state\""), "{m}");
    assert!(m.contains("(it has: observation)"), "{m}");
}
