//! Whatever bytes a peer writes, decoding and validation never panic, and a message
//! that passes validation has only finite, in-range used values.

use proptest::prelude::*;
use pursuit_interface::*;

fn bytes(n: usize) -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(any::<u8>(), n)
}

/// Arbitrary bytes, but with a valid version and a fresh stamp half the time, so the
/// content checks behind the header are reached too.
fn message<T: Message>(raw: Vec<u8>, fix_header: bool, now_ns: u64) -> T {
    let mut m = T::from_bytes(&raw).expect("strategy yields exactly T::SIZE bytes");
    if fix_header {
        let mut head = raw;
        head[0..4].copy_from_slice(&PROTOCOL_VERSION.to_ne_bytes());
        head[16..24].copy_from_slice(&now_ns.to_ne_bytes());
        m = T::from_bytes(&head).expect("same size");
    }
    m
}

const NOW: u64 = 1 << 40;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn joint_state(raw in bytes(JointState::SIZE), fix in any::<bool>(), small in 1u32..=12) {
        let mut m: JointState = message(raw, fix, NOW);
        if fix { m.joint_count = small; }
        let p = ValidationParams::default();
        if let Ok(v) = m.validate(NOW, &p, None) {
            for i in 0..v.joint_count {
                prop_assert!(v.position_rad[i].abs() <= p.max_abs_angle_rad);
                prop_assert!(v.limits[i].min_rad < v.limits[i].max_rad);
                prop_assert!(v.limits[i].max_velocity_rad_s > 0.0);
            }
        }
        let _ = m.validate(NOW, &p, Some(6));
    }

    #[test]
    fn joint_command(raw in bytes(JointCommand::SIZE), fix in any::<bool>(), small in 1u32..=12) {
        let mut m: JointCommand = message(raw, fix, NOW);
        if fix { m.joint_count = small; m.flags &= 1; }
        let p = ValidationParams::default();
        if let Ok(v) = m.validate(NOW, &p, None) {
            for i in 0..v.joint_count {
                prop_assert!(v.position_rad[i].is_finite());
                prop_assert!(v.velocity_rad_s[i].abs() <= p.max_abs_joint_velocity_rad_s);
            }
        }
    }

    #[test]
    fn observation(raw in bytes(Observation::SIZE), fix in any::<bool>(), count in 0u32..=32) {
        let mut m: Observation = message(raw, fix, NOW);
        if fix { m.obstacle_count = count; m.flags &= 1; }
        let p = ValidationParams::default();
        if let Ok(v) = m.validate(NOW, &p) {
            prop_assert!(v.obstacle_count <= MAX_OBSERVED_OBSTACLES);
            for o in &v.obstacles[..v.obstacle_count] {
                prop_assert!(o.radius_mm > 0.0 && o.radius_mm <= p.max_radius_mm);
            }
        }
    }

    #[test]
    fn ground_truth(raw in bytes(GroundTruth::SIZE), fix in any::<bool>(), count in 0u32..=32) {
        let mut m: GroundTruth = message(raw, fix, NOW);
        if fix { m.obstacle_count = count; m.flags &= 3; m.evaluation.flags &= 15; }
        let _ = m.validate(NOW, &ValidationParams::default());
    }

    #[test]
    fn daemon_status(raw in bytes(DaemonStatus::SIZE), fix in any::<bool>()) {
        let mut m: DaemonStatus = message(raw, fix, NOW);
        if fix { m.phase %= 5; }
        if let Ok(s) = m.validate(NOW, &ValidationParams::default()) {
            prop_assert!(s.last_error().is_ok());
        }
    }

    #[test]
    fn control_request(raw in bytes(ControlRequest::SIZE), fix in any::<bool>()) {
        let m: ControlRequest = message(raw, fix, NOW);
        let _ = m.validate(NOW, &ValidationParams::default());
    }

    #[test]
    fn sequence_tracker_only_moves_forward(seqs in prop::collection::vec((0u32..3, any::<u64>()), 1..50)) {
        let mut t = SequenceTracker::new();
        for (src, seq) in seqs {
            let before = t.last();
            match t.accept(&Header::new(src, seq, 0)) {
                Ok(_) => {
                    if let Some((s, last)) = before && s == src {
                        prop_assert!(seq > last);
                    }
                    prop_assert_eq!(t.last(), Some((src, seq)));
                }
                Err(e) => {
                    prop_assert_eq!(e.reason(), RejectReason::SequenceNotIncreasing);
                    prop_assert_eq!(t.last(), before);
                }
            }
        }
    }
}

/// Values inside the documented ranges are never refused.
fn angle() -> impl Strategy<Value = f64> {
    -12.0f64..12.0
}

proptest! {
    #[test]
    fn in_range_joint_states_always_pass(
        n in 1usize..=12,
        pos in prop::array::uniform12(angle()),
        vel in prop::array::uniform12(-50.0f64..50.0),
        half_width in prop::array::uniform12(0.01f64..0.5),
        vmax in prop::array::uniform12(0.01f64..50.0),
        age in 0u64..500_000_000,
    ) {
        let mut m = JointState {
            header: Header::new(1, 1, NOW - age),
            joint_count: n as u32,
            ..JointState::default()
        };
        for i in 0..n {
            m.position_rad[i] = pos[i];
            m.velocity_rad_s[i] = vel[i];
            m.position_min_rad[i] = pos[i] - half_width[i];
            m.position_max_rad[i] = pos[i] + half_width[i];
            m.velocity_max_rad_s[i] = vmax[i];
        }
        let v = m.validate(NOW, &ValidationParams::default(), Some(n));
        prop_assert!(v.is_ok(), "{:?}", v.err());
        let v = v.expect("checked");
        prop_assert_eq!(&v.position_rad[..n], &pos[..n]);
    }

    #[test]
    fn in_range_observations_always_pass(
        pose in (-1e5f64..1e5, -1e5f64..1e5, angle()),
        obstacles in prop::collection::vec((-1e5f64..1e5, -1e5f64..1e5, 0.001f64..1e4, any::<bool>()), 0..=32),
    ) {
        let mut m = Observation {
            header: Header::new(2, 1, NOW),
            flags: scene_to_daemon::OBSERVATION_OBJECT_VALID,
            obstacle_count: obstacles.len() as u32,
            object_pose: [pose.0, pose.1, pose.2],
            ..Observation::default()
        };
        for (i, &(x, y, r, valid)) in obstacles.iter().enumerate() {
            m.obstacles[i] = ObservedObstacle {
                x_mm: x,
                y_mm: y,
                radius_mm: r,
                id: i as u32,
                flags: if valid { scene_to_daemon::OBSTACLE_VALID } else { 0 },
            };
        }
        let v = m.validate(NOW, &ValidationParams::default());
        prop_assert!(v.is_ok(), "{:?}", v.err());
        let v = v.expect("checked");
        prop_assert_eq!(v.obstacle_count, obstacles.iter().filter(|o| o.3).count());
    }
}
