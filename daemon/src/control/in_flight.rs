//! Commands sent that the plant's newest joint state does not reflect yet, and where
//! the arm will be once it has applied them.
//!
//! The daemon and the plant run their periods on clocks of their own, so a tick can
//! fall just before the plant publishes the state of its step. The tick then sees the
//! state of the step before, while the command it sent last tick is already applied.
//! A command computed as "measured position + one step" from that state lands where
//! the arm already is: the step is lost. With the two periods in phase this happened
//! on several per cent of the plant's steps, all run long: on suite-1-0006 the arm
//! converged some 25 % slower and grasped 0.5 to 1.2 s later than in runs whose
//! periods were half a period apart (`tests/run_simulate.rs`, CI run on ec63ce0).
//!
//! The plant echoes the sequence of the last command it applied
//! (`JointState::last_command_sequence`, docs/interface.md 3.2). Every command this
//! side sends is remembered with the step it adds to the position it was computed
//! from; the arm's position is then predicted as the measured one plus the steps of
//! the commands the echo has not reached. With no echo of ours, nothing is added (the
//! measured position is all there is to go by). Commands older than a horizon (the
//! plant-loss watchdog) are not counted, so a plant that refuses or loses commands
//! moves the prediction by at most that many steps.
//!
//! Fixed capacity, no allocation.

use pursuit_core::Joints;

/// Commands remembered. At 1 kHz and the default 5 ms horizon, five are ever counted.
pub const CAPACITY: usize = 16;

#[derive(Debug, Clone, Copy)]
struct Sent {
    sequence: u64,
    stamp_ns: u64,
    step: Joints,
}

/// The last [`CAPACITY`] commands sent, oldest overwritten.
#[derive(Debug, Clone)]
pub struct InFlight {
    ring: [Sent; CAPACITY],
    /// Slot the next command goes to.
    next: usize,
    /// Commands in the ring, at most [`CAPACITY`].
    len: usize,
}

impl Default for InFlight {
    fn default() -> Self {
        Self::new()
    }
}

impl InFlight {
    /// Nothing sent.
    pub fn new() -> Self {
        Self {
            ring: [Sent {
                sequence: 0,
                stamp_ns: 0,
                step: Joints::zeros(),
            }; CAPACITY],
            next: 0,
            len: 0,
        }
    }

    /// Forgets every command (the plant was lost or returned: its next state is all
    /// there is to go by).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Remembers the command `sequence`, stamped `stamp_ns`, which moves the arm by
    /// `step` (rad) from the position it was computed from.
    pub fn sent(&mut self, sequence: u64, stamp_ns: u64, step: Joints) {
        self.ring[self.next] = Sent {
            sequence,
            stamp_ns,
            step,
        };
        self.next = (self.next + 1) % CAPACITY;
        self.len = (self.len + 1).min(CAPACITY);
    }

    /// Where the arm will be once it has applied what is in flight: `measured` plus
    /// the steps of the commands newer than `applied` (the plant's echo; `None`: no
    /// echo of ours, nothing added) and stamped no earlier than `now_ns - horizon_ns`.
    pub fn predict(
        &self,
        measured: &Joints,
        applied: Option<u64>,
        now_ns: u64,
        horizon_ns: u64,
    ) -> Joints {
        let mut q = *measured;
        let Some(applied) = applied else {
            return q;
        };
        let oldest = now_ns.saturating_sub(horizon_ns);
        for k in 0..self.len {
            let s = &self.ring[(self.next + CAPACITY - 1 - k) % CAPACITY];
            if s.sequence <= applied || s.stamp_ns < oldest {
                break;
            }
            q += s.step;
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn step(x: f64) -> Joints {
        let mut s = Joints::zeros();
        s[0] = x;
        s
    }

    #[test]
    fn adds_the_steps_the_echo_has_not_reached() {
        let mut f = InFlight::new();
        for seq in 1..=4 {
            f.sent(seq, seq * MS, step(0.001 * seq as f64));
        }
        let q = Joints::zeros();
        // Echo 2: commands 3 and 4 are still to come.
        assert!((f.predict(&q, Some(2), 4 * MS, 5 * MS)[0] - 0.007).abs() < 1e-12);
        // Everything applied.
        assert_eq!(f.predict(&q, Some(4), 4 * MS, 5 * MS)[0], 0.0);
    }

    #[test]
    fn no_echo_of_ours_adds_nothing() {
        let mut f = InFlight::new();
        f.sent(1, MS, step(0.002));
        assert_eq!(f.predict(&step(0.5), None, MS, 5 * MS)[0], 0.5);
    }

    #[test]
    fn commands_older_than_the_horizon_are_not_counted() {
        let mut f = InFlight::new();
        for seq in 1..=10 {
            f.sent(seq, seq * MS, step(0.001));
        }
        // The echo never moved (a plant refusing everything): at 10 ms with a 5 ms
        // horizon, the commands stamped 5..=10 ms count.
        let q = f.predict(&Joints::zeros(), Some(0), 10 * MS, 5 * MS);
        assert!((q[0] - 0.006).abs() < 1e-12, "{}", q[0]);
    }

    #[test]
    fn the_ring_bounds_what_is_counted_and_clear_forgets() {
        let mut f = InFlight::new();
        for seq in 1..=(CAPACITY as u64 + 5) {
            f.sent(seq, 100 * MS, step(1.0));
        }
        let q = f.predict(&Joints::zeros(), Some(0), 100 * MS, 100 * MS);
        assert_eq!(q[0], CAPACITY as f64);
        f.clear();
        assert_eq!(
            f.predict(&Joints::zeros(), Some(0), 100 * MS, 100 * MS)[0],
            0.0
        );
    }
}
