//! Absolute-deadline periodic sleep (docs/architecture.md, "rt").
//!
//! [`Periodic`] sleeps with `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)` to
//! deadlines `d0, d0 + T, d0 + 2T, ...`, so lateness never accumulates into drift.
//! On overrun (the thread wakes at or past the *next* deadline) it skips forward to
//! the first deadline still in the future and reports how many whole periods were
//! skipped; it never catches up with a burst of back-to-back ticks.
//!
//! [`floor_loop`] is the bare deadline-sleep loop (what cyclictest measures): the
//! machine's floor for wake-up lateness, used by `pursuit bench`.

use std::time::Duration;

use nix::errno::Errno;
use nix::time::{ClockId, ClockNanosleepFlags, clock_nanosleep};

use crate::clock::{NS_PER_S, monotonic_ns, ns_to_timespec};

/// Lowest rate [`Periodic::new`] accepts, Hz (benches).
pub const MIN_RATE_HZ: f64 = 1.0;
/// Highest rate [`Periodic::new`] accepts, Hz (benches).
pub const MAX_RATE_HZ: f64 = 100_000.0;

/// Errors of the timing module.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// The rate is not finite or outside the accepted range.
    #[error("rate {rate_hz} Hz is outside {min_hz}..={max_hz} Hz")]
    RateOutOfRange {
        /// The rejected rate, Hz.
        rate_hz: f64,
        /// Lowest accepted rate, Hz.
        min_hz: f64,
        /// Highest accepted rate, Hz.
        max_hz: f64,
    },
}

/// Checks `rate_hz` against `min_hz..=max_hz`; returns the period in ns (rounded).
pub fn period_ns_for(rate_hz: f64, min_hz: f64, max_hz: f64) -> Result<u64, TimingError> {
    if !rate_hz.is_finite() || rate_hz < min_hz || rate_hz > max_hz {
        return Err(TimingError::RateOutOfRange {
            rate_hz,
            min_hz,
            max_hz,
        });
    }
    // rate <= 1e5 Hz and >= 1 Hz: the period is 1e4..=1e9 ns, exact enough in f64.
    Ok((NS_PER_S as f64 / rate_hz).round() as u64)
}

/// What one [`Periodic::wait`] saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wake {
    /// The deadline slept to, monotonic ns.
    pub deadline_ns: u64,
    /// When the thread actually ran again, monotonic ns.
    pub woke_ns: u64,
    /// `woke_ns - deadline_ns` (0 if the clock read came out earlier), ns.
    pub lateness_ns: u64,
    /// Whole periods skipped because this wake-up came at or past the next deadline
    /// (0 normally). The next deadline is `deadline_ns + (missed + 1) * period`.
    pub missed: u64,
}

/// Given the deadline just slept to, the wake time and the period, returns the next
/// deadline strictly after `woke_ns` on the grid `deadline_ns + k * period_ns` and
/// the number of grid deadlines skipped in between.
pub fn advance(deadline_ns: u64, woke_ns: u64, period_ns: u64) -> (u64, u64) {
    let late = woke_ns.saturating_sub(deadline_ns);
    let missed = late / period_ns;
    let next = deadline_ns.saturating_add((missed + 1).saturating_mul(period_ns));
    (next, missed)
}

/// Sleeps until `deadline_ns` (monotonic) with `clock_nanosleep(TIMER_ABSTIME)`,
/// resuming after signals (`EINTR`). Returns any other error unchanged (not expected
/// with a valid time spec). Returns at once when the deadline has passed.
pub fn sleep_until(deadline_ns: u64) -> Result<(), Errno> {
    let ts = ns_to_timespec(deadline_ns);
    loop {
        match clock_nanosleep(
            ClockId::CLOCK_MONOTONIC,
            ClockNanosleepFlags::TIMER_ABSTIME,
            &ts,
        ) {
            Ok(_) => return Ok(()),
            Err(Errno::EINTR) => continue,
            Err(e) => return Err(e),
        }
    }
}

/// An absolute-deadline periodic sleeper. Allocation-free after construction.
#[derive(Debug, Clone)]
pub struct Periodic {
    period_ns: u64,
    /// Next deadline; `None` until anchored (first `wait` anchors at now + period).
    next_deadline_ns: Option<u64>,
    sleep_errors: u64,
    last_sleep_error: Option<Errno>,
}

impl Periodic {
    /// A sleeper at `rate_hz` ([`MIN_RATE_HZ`]..=[`MAX_RATE_HZ`]; each process
    /// checks its own narrower range in its config). The first [`wait`](Self::wait)
    /// anchors the grid at its call time plus one period, unless
    /// [`start_at`](Self::start_at) anchored it before.
    pub fn new(rate_hz: f64) -> Result<Self, TimingError> {
        let period_ns = period_ns_for(rate_hz, MIN_RATE_HZ, MAX_RATE_HZ)?;
        Ok(Self {
            period_ns,
            next_deadline_ns: None,
            sleep_errors: 0,
            last_sleep_error: None,
        })
    }

    /// The period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// The deadline the next [`wait`](Self::wait) sleeps to, if anchored.
    pub fn next_deadline_ns(&self) -> Option<u64> {
        self.next_deadline_ns
    }

    /// Anchors the grid: the next wait sleeps to `first_deadline_ns`.
    pub fn start_at(&mut self, first_deadline_ns: u64) {
        self.next_deadline_ns = Some(first_deadline_ns);
    }

    /// Forgets the grid; the next wait re-anchors at now + period (e.g. after a
    /// deliberate pause, so the pause is not counted as missed deadlines).
    pub fn reset(&mut self) {
        self.next_deadline_ns = None;
    }

    /// How many sleeps failed with an error other than `EINTR` (expected 0), and the
    /// last such error. After such a failure the wait fell back to a relative
    /// `std::thread::sleep`, so it still never busy-polls.
    pub fn sleep_errors(&self) -> (u64, Option<Errno>) {
        (self.sleep_errors, self.last_sleep_error)
    }

    /// Sleeps to the next deadline and advances the grid, skipping (and counting) any
    /// deadlines already passed on wake-up.
    pub fn wait(&mut self) -> Wake {
        let deadline_ns = match self.next_deadline_ns {
            Some(d) => d,
            None => monotonic_ns().saturating_add(self.period_ns),
        };
        if let Err(e) = sleep_until(deadline_ns) {
            self.sleep_errors += 1;
            self.last_sleep_error = Some(e);
            let now = monotonic_ns();
            if deadline_ns > now {
                std::thread::sleep(Duration::from_nanos(deadline_ns - now));
            }
        }
        let woke_ns = monotonic_ns();
        let (next, missed) = advance(deadline_ns, woke_ns, self.period_ns);
        self.next_deadline_ns = Some(next);
        Wake {
            deadline_ns,
            woke_ns,
            lateness_ns: woke_ns.saturating_sub(deadline_ns),
            missed,
        }
    }
}

/// What a [`floor_loop`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FloorRun {
    /// Wake-ups recorded.
    pub wakes: u64,
    /// Deadlines skipped because a wake-up came a whole period late or more.
    pub missed: u64,
}

/// The bare deadline-sleep loop: sleeps to every deadline of a `rate_hz` grid for
/// `duration` and hands each wake-up lateness (ns) to `record`, doing nothing else.
/// Its lateness distribution is the floor the control loop cannot beat on this
/// machine. Make `record` cheap (e.g. a preallocated histogram) or it shifts the floor.
pub fn floor_loop(
    rate_hz: f64,
    duration: Duration,
    mut record: impl FnMut(u64),
) -> Result<FloorRun, TimingError> {
    let mut p = Periodic::new(rate_hz)?;
    let start = monotonic_ns();
    let end = start.saturating_add(u64::try_from(duration.as_nanos()).unwrap_or(u64::MAX));
    p.start_at(start.saturating_add(p.period_ns()));
    let mut run = FloorRun::default();
    while p.next_deadline_ns().is_some_and(|d| d <= end) {
        let w = p.wait();
        record(w.lateness_ns);
        run.wakes += 1;
        run.missed += w.missed;
    }
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn rate_range_is_enforced_and_error_carries_the_rate() {
        for bad in [0.0, 0.5, 100_001.0, f64::NAN, f64::INFINITY, -5.0] {
            let e = Periodic::new(bad).expect_err("out of range");
            let TimingError::RateOutOfRange { rate_hz, .. } = e;
            assert!(rate_hz.is_nan() && bad.is_nan() || rate_hz == bad);
        }
        assert_eq!(Periodic::new(1.0).expect("1 Hz").period_ns(), 1_000_000_000);
        assert_eq!(
            Periodic::new(100_000.0).expect("100 kHz").period_ns(),
            10_000
        );
        assert_eq!(Periodic::new(1000.0).expect("1 kHz").period_ns(), 1_000_000);
        let msg = Periodic::new(0.5).expect_err("0.5 Hz").to_string();
        assert!(msg.contains("0.5"), "{msg}");
    }

    #[test]
    fn advance_examples() {
        // On time or a little late: next grid point, nothing missed.
        assert_eq!(advance(1000, 1000, 100), (1100, 0));
        assert_eq!(advance(1000, 1099, 100), (1100, 0));
        // Woke exactly on the next deadline: it is not in the future, skip it.
        assert_eq!(advance(1000, 1100, 100), (1200, 1));
        assert_eq!(advance(1000, 1350, 100), (1400, 3));
        // Clock read before the deadline (cannot happen, but must not underflow).
        assert_eq!(advance(1000, 990, 100), (1100, 0));
    }

    proptest! {
        #[test]
        fn advance_lands_on_the_first_future_grid_point(
            deadline in 0u64..1 << 50, late in 0u64..1 << 40, period in 1u64..1 << 30,
        ) {
            let woke = deadline + late;
            let (next, missed) = advance(deadline, woke, period);
            prop_assert!(next > woke);
            prop_assert_eq!((next - deadline) % period, 0);
            prop_assert_eq!((next - deadline) / period, missed + 1);
            // First future point: one period earlier is not in the future.
            prop_assert!(next - period <= woke);
        }
    }

    #[test]
    fn periodic_1khz_200ms_keeps_rate_and_low_median_lateness() {
        let mut p = Periodic::new(1000.0).expect("1 kHz");
        let t0 = monotonic_ns();
        let mut late = Vec::with_capacity(256);
        let mut missed = 0;
        let mut last_deadline = 0;
        while monotonic_ns() - t0 < 200_000_000 {
            let w = p.wait();
            assert!(w.deadline_ns > last_deadline, "deadlines strictly increase");
            assert!(
                w.woke_ns >= w.deadline_ns,
                "never wakes before the deadline"
            );
            last_deadline = w.deadline_ns;
            late.push(w.lateness_ns);
            missed += w.missed;
        }
        let wakes = late.len() as u64;
        // Every deadline of the grid is either a wake-up or a counted miss.
        let span = (last_deadline - (t0 + 1_000_000)) / 1_000_000 + 1;
        assert!(
            (wakes + missed).abs_diff(span) <= 1,
            "wakes {wakes} + missed {missed} vs span {span}"
        );
        // Generous: a loaded 2-core machine may miss many deadlines; 100 of 200 is
        // already a disaster that should fail.
        assert!(
            (100..=210).contains(&wakes),
            "{wakes} wakes in 200 ms at 1 kHz"
        );
        late.sort_unstable();
        let median = late[late.len() / 2];
        assert!(median < 2_000_000, "median lateness {median} ns");
    }

    #[test]
    fn overrun_skips_forward_and_counts_missed_periods() {
        let mut p = Periodic::new(1000.0).expect("1 kHz");
        let first = p.wait();
        // Simulate a 5.5 ms tick: the next wait starts 4.5+ periods late.
        std::thread::sleep(Duration::from_micros(5_500));
        let w = p.wait();
        assert_eq!(w.deadline_ns, first.deadline_ns + 1_000_000);
        assert!(w.missed >= 4, "missed {} after a 5.5 ms overrun", w.missed);
        let next = p.next_deadline_ns().expect("anchored");
        assert!(next > w.woke_ns, "next deadline is in the future");
        assert_eq!((next - w.deadline_ns) / 1_000_000, w.missed + 1);
        // No burst: the following wait sleeps to that future deadline.
        let w2 = p.wait();
        assert_eq!(w2.deadline_ns, next);
        assert!(w2.woke_ns >= next);
    }

    #[test]
    fn floor_loop_records_every_wake() {
        let mut n = 0u64;
        let mut max = 0u64;
        let run = floor_loop(2000.0, Duration::from_millis(100), |l| {
            n += 1;
            max = max.max(l);
        })
        .expect("2 kHz");
        assert_eq!(run.wakes, n);
        // The grid has exactly 200 deadlines in (start, start + 100 ms]: each is a
        // wake-up or a counted miss (a miss may also run past the end).
        assert!(run.wakes <= 200, "{run:?}");
        assert!(run.wakes + run.missed >= 200, "{run:?} for 100 ms at 2 kHz");
        assert!(run.wakes >= 50, "{run:?}");
        assert!(floor_loop(0.1, Duration::from_millis(1), |_| {}).is_err());
    }
}
