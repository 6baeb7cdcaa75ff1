//! `wake`: wake-up lateness at 1 kHz of a loop timed exactly like the daemon's
//! control loop ([`pursuit_rt::timing::Periodic`] on absolute deadlines, the daemon's
//! real-time settings [`RtConfig::default`] applied with [`pursuit_rt::rt::apply`],
//! and a real tick's work, [`super::tick::TickScene`] at 4 obstacles, after each
//! wake-up), against the machine's floor: [`pursuit_rt::timing::floor_loop`], the
//! bare deadline-sleep loop cyclictest measures, under the same settings.
//!
//! The two run one after the other, never at once, each on a fresh thread that
//! applies the settings itself; to share the machine's conditions each gets its
//! time in [`ROUNDS`] parts: floor, ours, floor, ours, ... Lateness is recorded into
//! preallocated histograms (no allocation in either loop).

use std::time::Duration;

use anyhow::{Context, Result};
use hdrhistogram::Histogram;
use pursuit_rt::rt::{self, RtConfig, RtReport};
use pursuit_rt::timing::{Periodic, floor_loop};

use super::stats;
use super::tick::{DT, TickScene};

/// Loop rate, Hz (the daemon's default).
pub const RATE_HZ: f64 = 1000.0;

/// Alternations of floor and ours.
pub const ROUNDS: u32 = 4;

/// What the wake section measured.
#[derive(Debug, Clone)]
pub struct WakeResult {
    /// Our loop's lateness, ns.
    pub ours: Histogram<u64>,
    /// The floor loop's lateness, ns.
    pub floor: Histogram<u64>,
    /// Deadlines skipped (ours, floor).
    pub missed: (u64, u64),
    /// The real-time settings as applied on the measuring threads.
    pub rt: RtReport,
}

/// Runs floor and ours for `each` in total each, in [`ROUNDS`] alternating parts.
pub fn run(each: Duration) -> Result<WakeResult> {
    let cfg = RtConfig::default();
    let half = each / ROUNDS;
    let mut ours = stats::histogram();
    let mut floor = stats::histogram();
    let mut missed = (0, 0);
    let mut report = None;
    for _ in 0..ROUNDS {
        let (h, m, r) = on_rt_thread(&cfg, move |h| {
            floor_loop(RATE_HZ, half, |ns| stats::record(h, ns))
                .map(|run| run.missed)
                .context("floor loop")
        })?;
        floor.add(&h).context("merging floor histograms")?;
        missed.1 += m;
        report.get_or_insert(r);
        let (h, m, _) = on_rt_thread(&cfg, move |h| daemon_like_loop(half, h))?;
        ours.add(&h).context("merging loop histograms")?;
        missed.0 += m;
    }
    // mlockall applies to the whole process: release it for the sections after.
    let _ = rt::unlock_memory();
    Ok(WakeResult {
        ours,
        floor,
        missed,
        rt: report.context("no run recorded")?,
    })
}

/// The daemon's loop timing: sleep to the deadline, record lateness, tick.
fn daemon_like_loop(duration: Duration, h: &mut Histogram<u64>) -> Result<u64> {
    let mut scene = TickScene::new(4);
    let mut tracker = TickScene::tracker();
    let mut p = Periodic::new(RATE_HZ).context("1 kHz periodic")?;
    let start = pursuit_rt::clock::monotonic_ns();
    let end = start + u64::try_from(duration.as_nanos()).unwrap_or(u64::MAX / 2);
    p.start_at(start + p.period_ns());
    let mut missed = 0;
    while p.next_deadline_ns().is_some_and(|d| d <= end) {
        let w = p.wait();
        stats::record(h, w.lateness_ns);
        missed += w.missed;
        let (q, goal, obstacles, restart) = scene.next_inputs();
        if restart {
            tracker.reset();
        }
        let out = tracker.tick(&q, &goal, obstacles, DT);
        scene.apply(out.command);
    }
    Ok(missed)
}

/// Runs `f` on a fresh thread after `rt::apply(cfg)` there, with a fresh histogram.
fn on_rt_thread(
    cfg: &RtConfig,
    f: impl FnOnce(&mut Histogram<u64>) -> Result<u64> + Send + 'static,
) -> Result<(Histogram<u64>, u64, RtReport)> {
    let cfg = cfg.clone();
    std::thread::Builder::new()
        .name("bench-wake".into())
        .spawn(move || {
            let report = rt::apply(&cfg);
            let mut h = stats::histogram();
            let missed = f(&mut h)?;
            Ok((h, missed, report))
        })
        .context("spawning the wake thread")?
        .join()
        .map_err(|_| anyhow::anyhow!("the wake thread panicked"))?
}
