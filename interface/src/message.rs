//! What every message type offers ([`Message`]), and the fixed array sizes of the
//! messages.

use crate::header::Header;
use crate::names::Topic;

/// Joint slots in `JointState` and `JointCommand`.
pub const MAX_JOINTS: usize = 12;
/// Obstacle slots in `Observation` and `GroundTruth`.
pub const MAX_OBSERVED_OBSTACLES: usize = 32;

/// A flags field from `(condition, bit)` pairs: the bits whose condition holds.
pub fn bits(pairs: &[(bool, u32)]) -> u32 {
    pairs
        .iter()
        .filter(|(on, _)| *on)
        .fold(0, |flags, (_, bit)| flags | bit)
}

/// What every message type offers.
pub trait Message:
    iceoryx2::prelude::ZeroCopySend + Copy + core::fmt::Debug + Send + 'static
{
    /// The topic it travels on.
    const TOPIC: Topic;
    /// `size_of::<Self>()`, as documented.
    const SIZE: usize;
    /// Its header.
    fn header(&self) -> &Header;
    /// Decodes `bytes` (exactly [`Self::SIZE`] of them, native byte order) field by
    /// field at the documented offsets; `None` for another length. Safe for any
    /// content; the result is not validated.
    fn from_bytes(bytes: &[u8]) -> Option<Self>;
}

/// `impl Message` for a message type, written once: `impl_message!(Type,
/// Topic::X, SIZE, |r| { ... })` gives it its topic and size, its `header` field,
/// and a `from_bytes` that takes exactly `SIZE` bytes and reads the fields in
/// order with the block (`r` is the [`crate::wire::Reader`]), refusing a decoder
/// that does not read them all.
macro_rules! impl_message {
    ($ty:ty, $topic:expr, $size:expr, |$r:ident| $read:block) => {
        impl $crate::message::Message for $ty {
            const TOPIC: $crate::names::Topic = $topic;
            const SIZE: usize = $size;

            fn header(&self) -> &$crate::header::Header {
                &self.header
            }

            fn from_bytes(bytes: &[u8]) -> Option<Self> {
                let mut reader = $crate::wire::Reader::new(bytes, $size)?;
                let m = {
                    let $r = &mut reader;
                    $read
                };
                (reader.offset() == $size).then_some(m)
            }
        }
    };
}
pub(crate) use impl_message;

#[cfg(test)]
mod tests {
    #[test]
    fn bits_sets_the_bits_whose_condition_holds() {
        assert_eq!(super::bits(&[(true, 1), (false, 2), (true, 8)]), 9);
        assert_eq!(super::bits(&[]), 0);
    }
}
