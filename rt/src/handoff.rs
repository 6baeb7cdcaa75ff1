//! Wait-free latest-value slot: the planner thread hands its plan to the control
//! thread, which never waits for it (docs/architecture.md, "daemon").
//!
//! A thin typed wrapper over a triple buffer (`triple_buffer` crate): the writer
//! never blocks, the reader never blocks, and the reader always sees the newest
//! *complete* value. Payloads are `Copy`; writing and reading copy them and allocate
//! nothing (the three buffers are allocated once by [`handoff`]).

use triple_buffer::{Input, Output, triple_buffer};

/// Creates a connected writer/reader pair; the slot starts empty.
pub fn handoff<T: Copy + Send>() -> (Writer<T>, Reader<T>) {
    let (input, output) = triple_buffer(&None);
    (Writer { input, writes: 0 }, Reader { output, taken: 0 })
}

/// The writing end (planner thread).
pub struct Writer<T: Copy + Send> {
    input: Input<Option<T>>,
    writes: u64,
}

impl<T: Copy + Send> Writer<T> {
    /// Publishes `value`, replacing whatever the reader has not taken yet. Wait-free.
    pub fn write(&mut self, value: T) {
        self.input.write(Some(value));
        self.writes += 1;
    }

    /// Values written so far.
    pub fn writes(&self) -> u64 {
        self.writes
    }

    /// True when the reader has fetched the last written value (or nothing was
    /// written yet).
    pub fn consumed(&self) -> bool {
        self.input.consumed()
    }
}

/// The reading end (control thread).
pub struct Reader<T: Copy + Send> {
    output: Output<Option<T>>,
    taken: u64,
}

impl<T: Copy + Send> Reader<T> {
    /// The newest value written since start, `None` if nothing was ever written.
    /// Wait-free; fetches a newer value if one was published.
    pub fn latest(&mut self) -> Option<&T> {
        if self.output.update() {
            self.taken += 1;
        }
        self.output.peek_output_buffer().as_ref()
    }

    /// The newest value only if one was published since the last
    /// [`latest`](Self::latest) or [`take_new`](Self::take_new); else `None`.
    pub fn take_new(&mut self) -> Option<T> {
        if self.output.update() {
            self.taken += 1;
            *self.output.peek_output_buffer()
        } else {
            None
        }
    }

    /// How many new values this reader has fetched (writes overwritten before a
    /// read are not counted: `writer.writes() - reader.fetched()` were skipped).
    pub fn fetched(&self) -> u64 {
        self.taken
    }
}

impl<T: Copy + Send> std::fmt::Debug for Writer<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("handoff::Writer")
            .field("writes", &self.writes)
            .finish_non_exhaustive()
    }
}

impl<T: Copy + Send> std::fmt::Debug for Reader<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("handoff::Reader")
            .field("fetched", &self.taken)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_then_latest_then_only_new() {
        let (mut w, mut r) = handoff::<[u64; 4]>();
        assert_eq!(r.latest(), None);
        assert_eq!(r.take_new(), None);
        w.write([1; 4]);
        w.write([2; 4]);
        assert_eq!(r.take_new(), Some([2; 4]), "newest wins");
        assert_eq!(r.take_new(), None, "nothing new");
        assert_eq!(r.latest(), Some(&[2; 4]), "latest stays");
        w.write([3; 4]);
        assert_eq!(r.latest(), Some(&[3; 4]));
        assert_eq!(r.take_new(), None, "latest() consumed the update");
        assert_eq!((w.writes(), r.fetched()), (3, 2));
        assert!(w.consumed());
    }

    /// A payload whose halves must always agree: a torn read would show.
    #[derive(Clone, Copy)]
    struct Pair {
        a: [u64; 32],
        b: [u64; 32],
    }

    #[test]
    fn concurrent_reads_are_never_torn_and_never_go_back() {
        let (mut w, mut r) = handoff::<Pair>();
        let n = 200_000u64;
        let writer = std::thread::spawn(move || {
            for i in 1..=n {
                w.write(Pair {
                    a: [i; 32],
                    b: [i; 32],
                });
            }
        });
        let mut last = 0;
        let mut seen = 0u64;
        while last < n {
            if let Some(p) = r.take_new() {
                assert!(
                    p.a.iter().chain(p.b.iter()).all(|&x| x == p.a[0]),
                    "torn read"
                );
                assert!(p.a[0] > last, "went back: {} after {last}", p.a[0]);
                last = p.a[0];
                seen += 1;
            } else {
                std::thread::yield_now();
            }
        }
        writer.join().expect("writer");
        assert_eq!(last, n, "reader ends on the newest value");
        assert!(seen >= 1 && seen <= n);
        assert_eq!(r.fetched(), seen);
    }
}
