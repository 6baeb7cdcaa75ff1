//! The recorder's subscribers: every sample of a service, with losses counted.
//!
//! A [`Tap`] subscribes with as large a buffer as the service offers (Pursuit creates
//! its services with [`pursuit_interface::transport::service_buffer_size`], a quarter
//! of a second of the 1 kHz topics), so that a recorder polling every few
//! milliseconds sees every sample. When the buffer overflows anyway (the recorder
//! stalled longer than that), iceoryx2 drops the oldest sample; the gap shows in the
//! sequence numbers, which every publisher increases by 1 per message (the contract
//! recommends it; Pursuit's programs do it), and [`LossCounter`] counts it per source.

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{Node, ipc};
use iceoryx2::service::port_factory::PortFactory as _;
use pursuit_interface::transport::service_buffer_size;
use pursuit_interface::{Header, InterfaceError, Message, ServiceNames, open_service};

/// Sources a [`LossCounter`] remembers per topic (a restarted publisher is a new
/// source; the oldest is forgotten beyond this).
pub const MAX_SOURCES: usize = 16;

/// Samples missing from each source's sequence of one topic.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LossCounter {
    last: Vec<(u32, u64)>,
    /// Samples received.
    pub received: u64,
    /// Samples that never arrived: the sum of the sequence gaps, per source.
    pub lost: u64,
    /// Samples whose sequence did not move forward for their source (a publisher
    /// restarted with the same id, or a hostile one); recorded, not counted as lost.
    pub out_of_order: u64,
    /// Sources seen.
    pub sources: u64,
}

impl LossCounter {
    /// Accounts for one received header.
    pub fn offer(&mut self, h: &Header) {
        self.received += 1;
        match self.last.iter_mut().find(|(s, _)| *s == h.source_id) {
            Some((_, last)) => {
                if h.sequence > *last {
                    self.lost += h.sequence - *last - 1;
                } else {
                    self.out_of_order += 1;
                }
                *last = (*last).max(h.sequence);
            }
            None => {
                if self.last.len() == MAX_SOURCES {
                    self.last.remove(0);
                }
                self.last.push((h.source_id, h.sequence));
                self.sources += 1;
            }
        }
    }
}

/// A subscriber of one topic that sees every sample.
#[derive(Debug)]
pub struct Tap<T: Message> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    /// Samples the subscriber buffers (what the service allows).
    pub buffer: usize,
    /// What Pursuit creates the service with; more than `buffer` when another
    /// participant created the service with less.
    pub wanted: usize,
    /// Losses so far.
    pub losses: LossCounter,
}

impl<T: Message> Tap<T> {
    /// Opens (or creates) `T`'s service and subscribes with the largest buffer it has.
    pub fn open(node: &Node<ipc::Service>, names: &ServiceNames) -> Result<Self, InterfaceError> {
        let service = open_service::<ipc::Service, T>(node, names)?;
        let buffer = service.static_config().subscriber_max_buffer_size();
        let subscriber = service
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|source| InterfaceError::Subscriber {
                service: names.get(T::TOPIC).as_str().to_owned(),
                source,
            })?;
        Ok(Self {
            subscriber,
            buffer,
            wanted: service_buffer_size(T::TOPIC),
            losses: LossCounter::default(),
        })
    }

    /// Takes every pending sample, oldest first, and calls `f` on a copy of each;
    /// returns how many there were. Never blocks.
    pub fn drain(&mut self, mut f: impl FnMut(&T)) -> Result<usize, InterfaceError> {
        let mut n = 0;
        loop {
            match self.subscriber.receive() {
                Ok(Some(sample)) => {
                    let m = *sample.payload();
                    drop(sample);
                    self.losses.offer(m.header());
                    f(&m);
                    n += 1;
                }
                Ok(None) => return Ok(n),
                Err(source) => {
                    return Err(InterfaceError::Receive {
                        topic: T::TOPIC,
                        source,
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h(source_id: u32, sequence: u64) -> Header {
        Header {
            protocol_version: 1,
            source_id,
            sequence,
            stamp_ns: 0,
        }
    }

    #[test]
    fn gaps_per_source_are_losses_a_new_source_is_not() {
        let mut c = LossCounter::default();
        for s in [1, 2, 3, 6, 7] {
            c.offer(&h(10, s));
        }
        assert_eq!((c.received, c.lost, c.sources), (5, 2, 1));
        // A restarted publisher (new pid) starting at 1: no loss.
        c.offer(&h(11, 1));
        c.offer(&h(11, 2));
        // Interleaved with the old one, each keeps its own numbering.
        c.offer(&h(10, 8));
        assert_eq!((c.received, c.lost, c.sources), (8, 2, 2));
        // An old sequence of a known source: out of order, not lost, and it does
        // not move the source back.
        c.offer(&h(10, 1));
        c.offer(&h(10, 9));
        assert_eq!((c.lost, c.out_of_order), (2, 1));
    }

    #[test]
    fn sources_beyond_the_limit_forget_the_oldest() {
        let mut c = LossCounter::default();
        for s in 0..(MAX_SOURCES as u32 + 1) {
            c.offer(&h(s, 5));
        }
        // Source 0 was forgotten: seen again, it is new (no loss from 5 to 9).
        c.offer(&h(0, 9));
        assert_eq!(c.lost, 0);
        assert_eq!(c.sources, MAX_SOURCES as u64 + 2);
    }
}
