//! Safe decoding of a message from its raw bytes, field by field, at the offsets
//! `docs/interface.md` documents (native byte order, which is little-endian on every
//! platform Pursuit runs on).
//!
//! The shared-memory path never needs this: iceoryx2 hands out `&T` directly. It
//! exists so that a recording, a test or a fuzzer can turn arbitrary bytes into a
//! message without `unsafe`, and so that the round-trip test can check that the
//! bytes in shared memory sit where the specification says. It relies on the
//! messages having no padding, which each message module pins with a compile-time
//! size assertion (the sum of the field sizes equals `size_of`).

/// A cursor over a byte slice that reads fixed-size fields in order.
#[derive(Debug)]
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    offset: usize,
}

impl<'a> Reader<'a> {
    /// A reader over exactly `size` bytes, or `None` when `bytes` has another length.
    pub(crate) fn new(bytes: &'a [u8], size: usize) -> Option<Self> {
        (bytes.len() == size).then_some(Self { bytes, offset: 0 })
    }

    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        // The constructor checked the total length and every message reads exactly
        // its size, so this slice is always in bounds; a short read would be a bug in
        // a decoder and shows up as zeros, never as a panic on foreign input.
        if let Some(src) = self.bytes.get(self.offset..self.offset + N) {
            out.copy_from_slice(src);
        }
        self.offset += N;
        out
    }

    pub(crate) fn u32(&mut self) -> u32 {
        u32::from_ne_bytes(self.take())
    }

    pub(crate) fn u64(&mut self) -> u64 {
        u64::from_ne_bytes(self.take())
    }

    pub(crate) fn f64(&mut self) -> f64 {
        f64::from_ne_bytes(self.take())
    }

    pub(crate) fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }

    pub(crate) fn f64s<const N: usize>(&mut self) -> [f64; N] {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64();
        }
        out
    }

    pub(crate) fn u64s<const N: usize>(&mut self) -> [u64; N] {
        let mut out = [0; N];
        for v in &mut out {
            *v = self.u64();
        }
        out
    }

    pub(crate) fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        for v in &mut out {
            *v = self.u8();
        }
        out
    }

    /// How many bytes were read; decoders check it equals the message size.
    pub(crate) fn offset(&self) -> usize {
        self.offset
    }
}
