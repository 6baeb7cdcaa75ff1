//! `observers`: the real `pursuitd` + `sim-plant` at 1 kHz twice, side by side:
//! without observers, then with `pursuit record` and `pursuit view` attached (started
//! as `pursuit run` starts them, before the daemon) and a Foxglove WebSocket client
//! ([`pursuit_record::probe`], on this process's non-control CPUs) subscribed to the
//! scene. Tick compute and wake-up lateness come from the daemon's own histograms
//! (its `summary.json`), missed deadlines from its counters; what the recorder kept
//! and lost from the recording's `pursuit.losses` metadata.
//!
//! The observers' cost to the control thread is one more subscriber queue per
//! published command and status (the recorder's), and whatever they do to the
//! non-control CPU the plant shares with them.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use pursuit_interface::ServiceNames;
use pursuit_interface::transport::remove_shm_files;
use serde_json::{Value, json};

use super::rate::{STOP_TIMEOUT, missed_pct};
use crate::children::{self, Child, DAEMON_BIN, PLANT_BIN, child_args};
use crate::operations::run::observers::Observers;

/// The control rate of both runs, Hz.
pub const RATE_HZ: u32 = 1000;

/// One run's figures, from the daemon.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObserverRun {
    /// Ticks run.
    pub ticks: u64,
    /// Periods skipped.
    pub missed: u64,
    /// Tick compute p50, p99, p99.9, us.
    pub tick_us: [f64; 3],
    /// Wake-up lateness p50, p99, p99.9, us.
    pub wake_us: [f64; 3],
    /// How the children ended.
    pub stops: Vec<String>,
}

impl ObserverRun {
    fn json(&self) -> Value {
        json!({
            "ticks": self.ticks,
            "missed": self.missed,
            "missed_pct": missed_pct(self.ticks, self.missed),
            "tick_p50_us": self.tick_us[0], "tick_p99_us": self.tick_us[1], "tick_p999_us": self.tick_us[2],
            "wake_p50_us": self.wake_us[0], "wake_p99_us": self.wake_us[1], "wake_p999_us": self.wake_us[2],
        })
    }
}

/// Both runs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObserversResult {
    /// No observer.
    pub without: ObserverRun,
    /// Recorder, viewer and a subscribed client.
    pub with: ObserverRun,
    /// Messages the recorder wrote.
    pub recorded: u64,
    /// Samples it lost.
    pub lost: u64,
    /// Scene updates the client received, and their rate, Hz.
    pub viewer_messages: u64,
    /// The rate it received them at.
    pub viewer_rate_hz: f64,
    /// Seconds each run lasted.
    pub seconds_each: f64,
}

impl ObserversResult {
    /// The JSON section (`observers`).
    pub fn json(&self) -> Value {
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        json!({
            "without": self.without.json(),
            "with": self.with.json(),
            "tick_p99_with_vs_without": ratio(self.with.tick_us[1], self.without.tick_us[1]),
            "wake_p99_with_vs_without": ratio(self.with.wake_us[1], self.without.wake_us[1]),
            "recorded_messages": self.recorded,
            "lost": self.lost,
            "viewer_messages": self.viewer_messages,
            "viewer_rate_hz": self.viewer_rate_hz,
        })
    }

    /// Table rows.
    pub fn rows(&self) -> String {
        let row = |name: &str, r: &ObserverRun| {
            format!(
                "{name:<34} {:>7.1} {:>7.1} {:>7.1}   {:>7.1} {:>7.1} {:>7.1}   {:>6} {:>7.3}\n",
                r.tick_us[0],
                r.tick_us[1],
                r.tick_us[2],
                r.wake_us[0],
                r.wake_us[1],
                r.wake_us[2],
                r.missed,
                missed_pct(r.ticks, r.missed)
            )
        };
        format!(
            "\nobservers ({} s each, {RATE_HZ} Hz)   tick us: p50     p99   p99.9   wake us: p50     p99   p99.9   missed       %\n{}{}recorder: {} messages, {} lost; viewer client: {} scene updates at {:.1} Hz\n",
            self.seconds_each,
            row("without", &self.without),
            row("with recorder + viewer + client", &self.with),
            self.recorded,
            self.lost,
            self.viewer_messages,
            self.viewer_rate_hz
        )
    }
}

fn latency(summary: &Value, metric: &str) -> [f64; 3] {
    let get = |p: &str| {
        summary
            .pointer(&format!("/latency_us/{metric}/{p}"))
            .and_then(Value::as_f64)
            .unwrap_or(0.0)
    };
    [get("p50"), get("p99"), get("p999")]
}

/// One run under `prefix` for `each`, with observers when `observe`.
fn one(
    prefix: &str,
    each: Duration,
    dir: &Path,
    observe: bool,
) -> Result<(
    ObserverRun,
    Observers,
    Option<pursuit_record::probe::Probed>,
)> {
    let daemon = children::find(DAEMON_BIN)?;
    let plant = children::find(PLANT_BIN)?;
    let names = ServiceNames::new(prefix).with_context(|| format!("prefix {prefix}"))?;
    let stats = dir.join("stats");
    std::fs::create_dir_all(&stats).with_context(|| format!("creating {}", stats.display()))?;
    let scenario = pursuit_core::scenario::builtin::DEFAULT;
    let mut observers = if observe {
        Observers::start(prefix, scenario, dir, true, Some(0))?
    } else {
        Observers::default()
    };
    let (da, pa) = child_args(
        prefix,
        scenario,
        f64::from(RATE_HZ),
        &stats,
        each.as_secs_f64(),
    );
    let mut kids = vec![Child::spawn(&daemon, &da, &dir.join("pursuitd.log"))?];
    kids.push(Child::spawn(&plant, &pa, &dir.join("sim-plant.log"))?);
    let start = Instant::now();
    let listen = each.saturating_sub(Duration::from_secs(1));
    let client = observers.view_port().map(|port| {
        std::thread::spawn(move || {
            // Where a Foxglove app on this machine would run: off the control CPU.
            let _ = pursuit_rt::cpus::pin_peer_process(&pursuit_rt::config::CpuChoice::Auto);
            pursuit_record::probe::probe(
                "127.0.0.1",
                port,
                "/scene",
                Duration::from_secs(5),
                listen,
            )
        })
    });
    let watched = (|| -> Result<()> {
        while start.elapsed() < each {
            for k in &mut kids {
                if let Some(s) = k.exited()? {
                    anyhow::bail!("{} exited early ({s})\n{}", k.name(), k.tail_report());
                }
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Ok(())
    })();
    let mut stops: Vec<String> = Vec::new();
    for k in &mut kids {
        stops.push(k.stop(STOP_TIMEOUT)?.describe());
    }
    stops.extend(observers.stop(STOP_TIMEOUT).iter().map(|r| r.describe()));
    let probed = match client {
        Some(h) => Some(
            h.join()
                .map_err(|_| anyhow::anyhow!("the viewer client thread panicked"))?
                .context("the Foxglove client of the viewer")?,
        ),
        None => None,
    };
    let removed = remove_shm_files(&names);
    watched?;
    removed.with_context(|| format!("removing the /dev/shm files of prefix {prefix}"))?;
    let path = stats.join(pursuit_interface::SUMMARY_FILE);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "reading the daemon's {} ({})",
            path.display(),
            stops.join("; ")
        )
    })?;
    let summary: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let run = ObserverRun {
        ticks: summary["ticks"].as_u64().unwrap_or(0),
        missed: summary["missed_deadlines"].as_u64().unwrap_or(0),
        tick_us: latency(&summary, "tick_compute"),
        wake_us: latency(&summary, "wake_lateness"),
        stops,
    };
    Ok((run, observers, probed))
}

/// Both runs, `each` long. Logs, statistics and the recording go to
/// `out/observers/{without,with}/` when `out` is given, else to a temporary
/// directory removed afterwards.
pub fn run(each: Duration, out: Option<&Path>) -> Result<ObserversResult> {
    let (root, temporary) = match out {
        Some(d) => (d.join("observers"), false),
        None => (
            std::env::temp_dir().join(format!("pursuit-bench-observers-{}", std::process::id())),
            true,
        ),
    };
    let pid = std::process::id();
    let result = (|| -> Result<ObserversResult> {
        let (without, _, _) = one(
            &format!("bench_obs_{pid}_0"),
            each,
            &root.join("without"),
            false,
        )
        .context("without observers")?;
        let (with, observers, probed) = one(
            &format!("bench_obs_{pid}_1"),
            each,
            &root.join("with"),
            true,
        )
        .context("with observers")?;
        let rec = observers.recording_json().unwrap_or(Value::Null);
        anyhow::ensure!(
            rec["complete"] == true,
            "the recording is incomplete: {rec}"
        );
        let recorded = rec["channels"].as_object().map_or(0, |m| {
            m.values().filter_map(|c| c["received"].as_u64()).sum()
        });
        let probed = probed.context("no viewer client")?;
        Ok(ObserversResult {
            without,
            with,
            recorded,
            lost: rec["lost"].as_u64().unwrap_or(0),
            viewer_messages: probed.messages,
            viewer_rate_hz: probed.rate_hz(),
            seconds_each: each.as_secs_f64(),
        })
    })();
    if temporary {
        let _ = std::fs::remove_dir_all(&root);
    }
    result
}
