//! Measures the machine's floor: a bare absolute-deadline sleep loop (what
//! cyclictest measures), printing wake-up lateness percentiles.
//!
//! `cargo run -p pursuitd --release --example floor -- [rate_hz] [seconds] [fifo_priority|-] [cpus|-] [slack_ns|-]`
//! (defaults 1000 Hz, 5 s, no SCHED_FIFO, no pinning, default timer slack; e.g.
//! `-- 1000 5 80 1 1` tries FIFO 80, pins to CPU 1, sets a 1 ns timer slack).

use std::time::Duration;

use hdrhistogram::Histogram;
use pursuit_rt::rt;
use pursuit_rt::timing::floor_loop;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rate: f64 = args.first().map_or(Ok(1000.0), |s| s.parse())?;
    let secs: f64 = args.get(1).map_or(Ok(5.0), |s| s.parse())?;
    let arg = |i: usize| args.get(i).filter(|s| s.as_str() != "-");
    let prio: Option<i32> = arg(2).map(|s| s.parse()).transpose()?;
    let cpus: Option<Vec<usize>> = arg(3)
        .map(|s| s.split(',').map(str::parse).collect::<Result<_, _>>())
        .transpose()?;
    let slack: Option<u64> = arg(4).map(|s| s.parse()).transpose()?;
    let report = rt::apply(&rt::RtConfig {
        mlock: true,
        fifo_priority: prio,
        cpus,
        timer_slack_ns: slack,
    });
    println!("rt: {report}");
    let mut h = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3)?;
    let run = floor_loop(rate, Duration::from_secs_f64(secs), |l| {
        h.saturating_record(l)
    })?;
    println!(
        "floor {rate} Hz {secs} s: wakes {} missed {} lateness p50 {:.1} us p99 {:.1} us p99.9 {:.1} us max {:.1} us",
        run.wakes,
        run.missed,
        h.value_at_quantile(0.5) as f64 / 1e3,
        h.value_at_quantile(0.99) as f64 / 1e3,
        h.value_at_quantile(0.999) as f64 / 1e3,
        h.max() as f64 / 1e3,
    );
    Ok(())
}
