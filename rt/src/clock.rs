//! `CLOCK_MONOTONIC` in nanoseconds: the one time stamp of the daemon and of every
//! message it exchanges (docs/interface.md 2.2). Read through the vDSO: no
//! syscall, no allocation.

use nix::sys::time::TimeSpec;
use nix::time::{ClockId, clock_gettime};

/// Nanoseconds per second.
pub const NS_PER_S: u64 = 1_000_000_000;

/// Current `CLOCK_MONOTONIC` time in nanoseconds (since an unspecified point, usually
/// boot; comparable across processes on the same machine).
pub fn monotonic_ns() -> u64 {
    // CLOCK_MONOTONIC exists on every Linux the daemon supports; clock_gettime can only
    // fail for an invalid clock id or pointer, neither of which can happen here.
    let ts = clock_gettime(ClockId::CLOCK_MONOTONIC).expect("CLOCK_MONOTONIC is always readable");
    timespec_to_ns(&ts)
}

/// `CLOCK_REALTIME` now, ns since 1970: the wall clock, for what a person reads as a
/// date (a recording's log times), never for a deadline.
pub fn unix_ns() -> u64 {
    // Like CLOCK_MONOTONIC, always readable; a clock set before 1970 reads as 0.
    let ts = clock_gettime(ClockId::CLOCK_REALTIME).expect("CLOCK_REALTIME is always readable");
    timespec_to_ns(&ts)
}

/// A `TimeSpec` as nanoseconds; negative times (never produced by `CLOCK_MONOTONIC`)
/// become 0.
pub fn timespec_to_ns(ts: &TimeSpec) -> u64 {
    let sec = u64::try_from(ts.tv_sec()).unwrap_or(0);
    let nsec = u64::try_from(ts.tv_nsec()).unwrap_or(0);
    sec.saturating_mul(NS_PER_S).saturating_add(nsec)
}

/// Nanoseconds as a `TimeSpec` (for `clock_nanosleep`).
pub fn ns_to_timespec(ns: u64) -> TimeSpec {
    let sec = i64::try_from(ns / NS_PER_S).unwrap_or(i64::MAX);
    // < 1e9, always fits.
    let nsec = (ns % NS_PER_S) as i64;
    TimeSpec::new(sec, nsec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_never_goes_back_and_advances() {
        let mut last = monotonic_ns();
        assert!(last > 0);
        for _ in 0..10_000 {
            let now = monotonic_ns();
            assert!(now >= last, "clock went back: {now} < {last}");
            last = now;
        }
        let t0 = monotonic_ns();
        std::thread::sleep(std::time::Duration::from_millis(5));
        let dt = monotonic_ns() - t0;
        assert!(dt >= 5_000_000, "slept 5 ms, clock advanced {dt} ns");
    }

    #[test]
    fn monotonic_matches_std_instant_rate() {
        let i0 = std::time::Instant::now();
        let t0 = monotonic_ns();
        std::thread::sleep(std::time::Duration::from_millis(20));
        let dt = monotonic_ns() - t0;
        let di = i0.elapsed().as_nanos() as u64;
        // Both are CLOCK_MONOTONIC on Linux; allow generous scheduling slack.
        assert!(
            dt.abs_diff(di) < 5_000_000,
            "ours {dt} ns vs Instant {di} ns"
        );
    }

    #[test]
    fn timespec_round_trip() {
        for ns in [0, 1, 999_999_999, 1_000_000_000, 1_234_567_890_123] {
            assert_eq!(timespec_to_ns(&ns_to_timespec(ns)), ns);
        }
    }
}
