//! The two clocks of a recording: `CLOCK_MONOTONIC` (every message stamp) and the
//! wall clock (MCAP log times, so that Foxglove shows the date of the run).

use nix::time::{ClockId, clock_gettime};

fn read(id: ClockId) -> u64 {
    // Both clocks are always readable on Linux and non-negative after 1970 / boot.
    clock_gettime(id).map_or(0, |t| {
        t.tv_sec() as u64 * 1_000_000_000 + t.tv_nsec() as u64
    })
}

/// `CLOCK_MONOTONIC` now, ns.
pub fn monotonic_ns() -> u64 {
    read(ClockId::CLOCK_MONOTONIC)
}

/// `CLOCK_REALTIME` now, ns since 1970.
pub fn unix_ns() -> u64 {
    read(ClockId::CLOCK_REALTIME)
}
