//! Real iceoryx2 round trips, in-process, under a unique prefix and root path.

use std::path::PathBuf;

use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use pursuit_interface::plant_to_daemon::JOINT_STATE_HOLDING_WATCHDOG;
use pursuit_interface::*;

/// The bytes of a message as they sit in memory (here: in shared memory, through the
/// sample's `&T`). Sound because every message is `#[repr(C)]`, has no padding (the
/// crate pins size and field sum at compile time) and holds only integers and floats,
/// so all `size_of::<T>()` bytes are initialised. iceoryx2 offers `payload_bytes` only
/// for flatbuffer payloads, hence this one unsafe line, in a test.
#[allow(unsafe_code)]
fn bytes_of<T: Message>(m: &T) -> &[u8] {
    // SAFETY: see above; the slice borrows `m` and covers exactly its size.
    unsafe { std::slice::from_raw_parts((m as *const T).cast::<u8>(), size_of::<T>()) }
}

/// A prefix no other test run uses, and a root path of its own.
struct Isolated {
    names: ServiceNames,
    config: Config,
    root: PathBuf,
}

impl Isolated {
    fn new(tag: &str) -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .expect("clock after 1970")
            .subsec_nanos();
        let prefix = format!("pit{tag}{}x{nanos}", std::process::id());
        let names = ServiceNames::new(&prefix).expect("valid test prefix");
        let mut config = iceoryx2_config(&names, None).expect("default config");
        let root = std::env::temp_dir().join(format!("{prefix}-iceoryx2/"));
        let root_str = format!("{}/", root.display());
        config
            .global
            .set_root_path(&iceoryx2::prelude::Path::new(root_str.as_bytes()).expect("root path"));
        Self {
            names,
            config,
            root,
        }
    }

    /// Files in /dev/shm of this run's prefix, besides the global management segment
    /// iceoryx2 keeps per prefix on purpose.
    fn shm_leftovers(&self) -> Vec<String> {
        transport::shm_files(&self.names)
            .into_iter()
            .filter(|n| !n.ends_with(transport::GLOBAL_MGMT_SUFFIX))
            .collect()
    }
}

impl Drop for Isolated {
    fn drop(&mut self) {
        // Every port and node of this prefix is gone by now.
        let _ = transport::remove_shm_files(&self.names);
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

fn joint_state(seq: u64, stamp_ns: u64) -> JointState {
    let mut m = JointState {
        header: Header::new(std::process::id(), seq, stamp_ns),
        joint_count: 6,
        flags: JOINT_STATE_HOLDING_WATCHDOG,
        last_command_sequence: seq.saturating_sub(1),
        last_command_stamp_ns: stamp_ns.saturating_sub(1_000),
        commands_refused: 2,
        watchdog_holds: 1,
        ..JointState::default()
    };
    for i in 0..6 {
        m.position_rad[i] = 0.25 * i as f64 - 0.5 + seq as f64 * 1e-3;
        m.velocity_rad_s[i] = -0.125 * i as f64;
        m.position_min_rad[i] = -2.9;
        m.position_max_rad[i] = 2.9;
        m.velocity_max_rad_s[i] = 1.5 + i as f64;
    }
    m
}

#[test]
fn joint_state_round_trip_bytes_and_latest_value() {
    let iso = Isolated::new("js");
    {
        let node =
            open_node::<iceoryx2::prelude::ipc::Service>(&iso.config, "round-trip").expect("node");
        let sub = subscriber::<_, JointState>(&node, &iso.names).expect("subscriber");
        let publ = publisher::<_, JointState>(&node, &iso.names).expect("publisher");

        // Byte-level check: what lands in shared memory decodes, at the documented
        // offsets, to exactly what was sent.
        let sent = joint_state(1, 1_000_000);
        assert_eq!(publ.send(&sent).expect("send"), 1, "one subscriber reached");
        let sample = sub.inner().receive().expect("receive").expect("a sample");
        let shm = bytes_of(sample.payload());
        assert_eq!(shm.len(), JointState::SIZE);
        let decoded = JointState::from_bytes(shm).expect("right size");
        assert_eq!(decoded, sent);
        // A few fields at their documented offsets, by hand.
        assert_eq!(shm[0..4], PROTOCOL_VERSION.to_ne_bytes());
        assert_eq!(shm[4..8], std::process::id().to_ne_bytes());
        assert_eq!(shm[8..16], 1u64.to_ne_bytes());
        assert_eq!(shm[16..24], 1_000_000u64.to_ne_bytes());
        assert_eq!(shm[24..28], 6u32.to_ne_bytes());
        assert_eq!(shm[28..32], JOINT_STATE_HOLDING_WATCHDOG.to_ne_bytes());
        assert_eq!(shm[64..72], sent.position_rad[0].to_ne_bytes());
        assert_eq!(shm[160 + 8..160 + 16], sent.velocity_rad_s[1].to_ne_bytes());
        assert_eq!(
            shm[448 + 40..448 + 48],
            sent.velocity_max_rad_s[5].to_ne_bytes()
        );
        assert_eq!(*sample.payload(), sent);
        drop(sample);

        // Latest value: three sends before one read leave only the newest.
        for seq in 2..=4 {
            publ.send(&joint_state(seq, 1_000_000 + seq)).expect("send");
        }
        let got = sub.latest().expect("receive").expect("a sample");
        assert_eq!(got.message.header.sequence, 4);
        assert_eq!(got.message, joint_state(4, 1_000_004));
        assert_eq!(sub.latest().expect("receive"), None, "drained");

        // And it validates.
        let v = got
            .message
            .validate(1_000_004, &ValidationParams::default(), Some(6))
            .expect("valid");
        assert_eq!(v.joint_count, 6);
    }
    assert_eq!(iso.shm_leftovers(), Vec::<String>::new());
}

#[test]
fn late_subscriber_gets_the_last_sample_as_history() {
    let iso = Isolated::new("hi");
    {
        let node =
            open_node::<iceoryx2::prelude::ipc::Service>(&iso.config, "history").expect("node");
        let publ = publisher::<_, Observation>(&node, &iso.names).expect("publisher");
        let mut obs = Observation {
            header: Header::new(3, 1, 10),
            ..Observation::default()
        };
        publ.send(&obs).expect("send");
        obs.header.sequence = 2;
        publ.send(&obs).expect("send");
        let sub = subscriber::<_, Observation>(&node, &iso.names).expect("subscriber");
        // History is delivered when the publisher next updates its connections.
        iceoryx2::port::update_connections::UpdateConnections::update_connections(publ.inner())
            .expect("update");
        let got = sub.latest().expect("receive").expect("history sample");
        assert_eq!(got.message.header.sequence, 2);
    }
    assert_eq!(iso.shm_leftovers(), Vec::<String>::new());
}

#[test]
fn a_peer_with_another_layout_under_our_type_name_is_refused() {
    #[derive(Debug, Clone, Copy, ZeroCopySend)]
    #[repr(C)]
    #[type_name("pursuit::JointState")]
    struct OldJointState {
        header: Header,
        joint_count: u32,
    }

    let iso = Isolated::new("ty");
    {
        let node =
            open_node::<iceoryx2::prelude::ipc::Service>(&iso.config, "types").expect("node");
        let _ours = open_service::<_, JointState>(&node, &iso.names).expect("service");
        let theirs = node
            .service_builder(iso.names.get(Topic::JointState))
            .publish_subscribe::<OldJointState>()
            .history_size(1)
            .subscriber_max_buffer_size(1)
            .enable_safe_overflow(true)
            .open_or_create();
        assert!(matches!(
            theirs.err(),
            Some(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError::IncompatibleTypes
            ))
        ));
    }
    assert_eq!(iso.shm_leftovers(), Vec::<String>::new());
}

#[test]
fn services_are_created_with_room_for_an_observer_and_open_whatever_a_peer_chose() {
    let iso = Isolated::new("bf");
    {
        let node =
            open_node::<iceoryx2::prelude::ipc::Service>(&iso.config, "buffers").expect("node");
        // Created by us: the topic's room per subscriber.
        let ours = open_service::<_, JointCommand>(&node, &iso.names).expect("service");
        assert_eq!(
            ours.static_config().subscriber_max_buffer_size(),
            transport::service_buffer_size(Topic::JointCommand)
        );
        // Created by a peer that follows interface version 1 to the letter (room 1):
        // still opened, with the peer's room.
        let theirs = node
            .service_builder(iso.names.get(Topic::Observation))
            .publish_subscribe::<Observation>()
            .history_size(1)
            .subscriber_max_buffer_size(1)
            .enable_safe_overflow(true)
            .create()
            .expect("peer's service");
        let opened = open_service::<_, Observation>(&node, &iso.names).expect("opened");
        assert_eq!(opened.static_config().subscriber_max_buffer_size(), 1);
        // A latest-value subscriber works on both.
        let _a = subscriber::<_, JointCommand>(&node, &iso.names).expect("subscriber");
        let _b = subscriber::<_, Observation>(&node, &iso.names).expect("subscriber");
        drop(theirs);
    }
    assert_eq!(iso.shm_leftovers(), Vec::<String>::new());
}

#[test]
fn cleanup_leaves_nothing_behind() {
    let iso = Isolated::new("cl");
    {
        let node = open_node::<iceoryx2::prelude::ipc::Service>(&iso.config, "c").expect("node");
        let _p = publisher::<_, DaemonStatus>(&node, &iso.names).expect("publisher");
        assert!(
            !iso.shm_leftovers().is_empty(),
            "a live service has shared memory"
        );
    }
    assert_eq!(
        iso.shm_leftovers(),
        Vec::<String>::new(),
        "dropping ports frees it"
    );
    let removed = transport::remove_shm_files(&iso.names).expect("remove");
    assert!(
        removed
            .iter()
            .all(|n| n.ends_with(transport::GLOBAL_MGMT_SUFFIX)),
        "{removed:?}"
    );
    assert_eq!(transport::shm_files(&iso.names), Vec::<String>::new());
}

#[test]
fn prefixes_isolate_services() {
    let a = Isolated::new("pa");
    let b = Isolated::new("pb");
    let node_a = open_node::<iceoryx2::prelude::ipc::Service>(&a.config, "a").expect("node a");
    let node_b = open_node::<iceoryx2::prelude::ipc::Service>(&b.config, "b").expect("node b");
    let pub_a = publisher::<_, ControlRequest>(&node_a, &a.names).expect("pub a");
    let sub_b = subscriber::<_, ControlRequest>(&node_b, &b.names).expect("sub b");
    let req = ControlRequest::new(Header::new(1, 1, 1), ControlCommand::Stop);
    assert_eq!(pub_a.send(&req).expect("send"), 0, "nobody listens under a");
    assert_eq!(sub_b.latest().expect("receive"), None);
}

#[test]
fn config_file_errors_name_the_file() {
    let names = ServiceNames::new("pitcfg").expect("prefix");
    let missing = std::path::Path::new("/nonexistent/iceoryx2.toml");
    let err = iceoryx2_config(&names, Some(missing)).expect_err("missing file");
    assert!(
        err.to_string().contains("/nonexistent/iceoryx2.toml"),
        "{err}"
    );

    let dir = std::env::temp_dir().join(format!("pitcfg{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("iceoryx2.toml");
    std::fs::write(
        &file,
        "[global]\nprefix = \"ignored_\"\n[defaults.publish-subscribe]\nmax-subscribers = 5\n",
    )
    .expect("write config");
    let config = iceoryx2_config(&names, Some(&file)).expect("loads");
    assert_eq!(
        config.global.prefix.as_bytes(),
        b"pitcfg_",
        "our prefix wins"
    );
    assert_eq!(config.defaults.publish_subscribe.max_subscribers, 5);
    std::fs::write(&file, "this is not toml [").expect("write config");
    assert!(matches!(
        iceoryx2_config(&names, Some(&file)),
        Err(InterfaceError::ConfigFile { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}
