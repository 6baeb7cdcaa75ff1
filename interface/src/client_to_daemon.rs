//! Client → daemon: [`ControlRequest`], service `{prefix}/control`, on demand.

use iceoryx2::prelude::ZeroCopySend;

use crate::Topic;
use crate::header::Header;
use crate::message::impl_message;
use crate::reject::Rejection;
use crate::validate::{self, ValidationParams, check_header};

/// What a client asks of the daemon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ControlCommand {
    /// Hold the arm and shut down cleanly.
    Stop = 1,
    /// Enter the safe hold (phase `holding`) until `Resume`.
    Hold = 2,
    /// Leave a requested hold.
    Resume = 3,
}

impl ControlCommand {
    /// The command with wire value `v`, if defined (0 is not a command).
    pub const fn from_u32(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Stop),
            2 => Some(Self::Hold),
            3 => Some(Self::Resume),
            _ => None,
        }
    }
}

/// A request to the daemon. 32 bytes, align 8. Each request is acted on once: the
/// daemon tracks its sequence per `source_id`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("pursuit::ControlRequest")]
pub struct ControlRequest {
    /// Offset 0.
    pub header: Header,
    /// Offset 24. [`ControlCommand`] as u32.
    pub command: u32,
    /// Offset 28. No bits defined yet: must be 0.
    pub flags: u32,
}

pin_layout!(
    /// Size of [`ControlRequest`] in bytes.
    CONTROL_REQUEST_SIZE: ControlRequest = 32, fields 24 + 4 + 4
);

impl_message!(ControlRequest, Topic::Control, CONTROL_REQUEST_SIZE, |r| {
    Self {
        header: Header::read(r),
        command: r.u32(),
        flags: r.u32(),
    }
});

impl ControlRequest {
    /// A request of the current protocol version.
    pub const fn new(header: Header, command: ControlCommand) -> Self {
        Self {
            header,
            command: command as u32,
            flags: 0,
        }
    }

    /// Checks header, command and flags.
    pub fn validate(&self, now_ns: u64, p: &ValidationParams) -> Result<ControlCommand, Rejection> {
        check_header(&self.header, now_ns, p)?;
        let src = self.header.source_id;
        validate::flags("flags", self.flags, 0, src)?;
        ControlCommand::from_u32(self.command).ok_or(Rejection::UnknownValue {
            field: "command",
            value: self.command,
            source_id: src,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reject::RejectReason;
    use std::mem::offset_of;

    const NOW: u64 = 5_000_000_000;

    #[test]
    fn layout_and_validation() {
        assert_eq!(offset_of!(ControlRequest, command), 24);
        assert_eq!(offset_of!(ControlRequest, flags), 28);
        let p = ValidationParams::default();
        let good = || ControlRequest::new(Header::new(5, 1, NOW), ControlCommand::Stop);
        assert_eq!(good().validate(NOW, &p), Ok(ControlCommand::Stop));
        let cases: &[crate::validate::Spoil<ControlRequest>] = &[
            (|m| m.command = 0, RejectReason::UnknownValue),
            (|m| m.command = 4, RejectReason::UnknownValue),
            (|m| m.flags = 1, RejectReason::UnknownFlags),
        ];
        let reason = |m: &ControlRequest| m.validate(NOW, &p).err().map(|e| e.reason());
        crate::validate::assert_refusals(good, |m| &mut m.header, reason, NOW, cases);
    }
}
