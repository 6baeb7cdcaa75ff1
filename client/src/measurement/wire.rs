//! The socket transports' payload: the same bytes the shared-memory messages hold
//! (`docs/interface.md`, native byte order, no padding), written field by field.
//! Decoding uses the interface's own [`Message::from_bytes`].

use pursuit_interface::daemon_to_plant::JOINT_COMMAND_SIZE;
use pursuit_interface::plant_to_daemon::JOINT_STATE_SIZE;
use pursuit_interface::{Header, JointCommand, JointState};

/// A cursor writing fields in order.
struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, b: &[u8]) {
        self.buf[self.at..self.at + b.len()].copy_from_slice(b);
        self.at += b.len();
    }
    fn header(&mut self, h: &Header) {
        self.put(&h.protocol_version.to_ne_bytes());
        self.put(&h.source_id.to_ne_bytes());
        self.put(&h.sequence.to_ne_bytes());
        self.put(&h.stamp_ns.to_ne_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.put(&x.to_ne_bytes());
        }
    }
}

/// Writes `m` as its 224 wire bytes.
pub fn encode_command(m: &JointCommand, buf: &mut [u8; JOINT_COMMAND_SIZE]) {
    let mut w = Writer { buf, at: 0 };
    w.header(&m.header);
    w.put(&m.joint_count.to_ne_bytes());
    w.put(&m.flags.to_ne_bytes());
    w.f64s(&m.position_rad);
    w.f64s(&m.velocity_rad_s);
}

/// Writes `m` as its 544 wire bytes.
pub fn encode_state(m: &JointState, buf: &mut [u8; JOINT_STATE_SIZE]) {
    let mut w = Writer { buf, at: 0 };
    w.header(&m.header);
    w.put(&m.joint_count.to_ne_bytes());
    w.put(&m.flags.to_ne_bytes());
    for v in [
        m.last_command_sequence,
        m.last_command_stamp_ns,
        m.commands_refused,
        m.watchdog_holds,
    ] {
        w.put(&v.to_ne_bytes());
    }
    w.f64s(&m.position_rad);
    w.f64s(&m.velocity_rad_s);
    w.f64s(&m.position_min_rad);
    w.f64s(&m.position_max_rad);
    w.f64s(&m.velocity_max_rad_s);
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::Message;

    #[test]
    fn round_trips_through_the_interface_decoder() {
        let mut c = JointCommand {
            header: Header::new(7, 42, 123_456_789),
            joint_count: 6,
            flags: 1,
            ..JointCommand::default()
        };
        for i in 0..12 {
            c.position_rad[i] = 0.1 * i as f64 - 0.3;
            c.velocity_rad_s[i] = -0.01 * i as f64;
        }
        let mut b = [0u8; JOINT_COMMAND_SIZE];
        encode_command(&c, &mut b);
        assert_eq!(JointCommand::from_bytes(&b), Some(c));

        let mut s = JointState {
            header: Header::new(9, 5, 987),
            joint_count: 6,
            flags: 3,
            last_command_sequence: 42,
            last_command_stamp_ns: 123_456_789,
            commands_refused: 2,
            watchdog_holds: 1,
            ..JointState::default()
        };
        for i in 0..12 {
            s.position_rad[i] = i as f64;
            s.velocity_rad_s[i] = -(i as f64);
            s.position_min_rad[i] = -2.9;
            s.position_max_rad[i] = 2.9 + i as f64;
            s.velocity_max_rad_s[i] = 2.0 * i as f64;
        }
        let mut b = [0u8; JOINT_STATE_SIZE];
        encode_state(&s, &mut b);
        assert_eq!(JointState::from_bytes(&b), Some(s));
    }
}
