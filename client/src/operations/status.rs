//! `pursuit status [--json] [--watch] [--prefix P]`: the running daemon's phase,
//! connections, chosen path, counters, latency table and real-time flags, read from
//! its `DaemonStatus` (and the scene's `GroundTruth` when one is published).

use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Result;
use clap::Args;
use pursuit_interface::daemon_to_client::{
    NO_OBSTACLE_ID, STATUS_BLOCKED, STATUS_PLANT_CONNECTED, STATUS_RT_FIFO, STATUS_RT_MLOCK,
    STATUS_RT_PINNED, STATUS_SCENE_CONNECTED,
};
use pursuit_interface::scene_to_client::{
    EVAL_ARM_KNOWN, EVAL_CLEARANCE_VALID, EVAL_GRASPED, EVAL_IN_COLLISION,
};
use pursuit_interface::{
    DEFAULT_PREFIX, DaemonStatus, GroundTruth, LatencyMetric, LatencySummary, Phase, RejectReason,
    Topic,
};
use serde_json::{Map, Value, json};

use crate::link::Link;
use pursuit_rt::clock::monotonic_ns;

/// How long `status` waits for the first `DaemonStatus` (the daemon publishes at 10 Hz).
pub const STATUS_TIMEOUT: Duration = Duration::from_secs(1);
/// Refresh period of `--watch`.
pub const WATCH_PERIOD: Duration = Duration::from_millis(500);

/// `pursuit status` arguments.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct StatusArgs {
    /// Print one JSON object (with --watch: one per line).
    #[arg(long)]
    pub json: bool,
    /// Refresh about twice a second until Ctrl-C.
    #[arg(long)]
    pub watch: bool,
    /// Service prefix of the daemon to ask.
    #[arg(long, value_name = "P", default_value = DEFAULT_PREFIX)]
    pub prefix: String,
}

/// Runs `pursuit status`.
pub fn execute(args: &StatusArgs) -> Result<()> {
    let mut link = Link::open(&args.prefix, "pursuit-status", false)?;
    link.wait_status(STATUS_TIMEOUT)?;
    if !args.watch {
        print!("{}", render(&link, args.json));
        return Ok(());
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))?;
    let tty = std::io::stdout().is_terminal();
    while !stop.load(Ordering::SeqCst) {
        link.poll()?;
        let text = render(&link, args.json);
        let mut out = std::io::stdout().lock();
        if tty && !args.json {
            // Clear the screen and home the cursor, then redraw.
            write!(out, "\x1b[2J\x1b[H{text}")?;
        } else {
            write!(out, "{text}")?;
        }
        out.flush()?;
        let mut slept = Duration::ZERO;
        while slept < WATCH_PERIOD && !stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(50));
            slept += Duration::from_millis(50);
        }
    }
    Ok(())
}

fn render(link: &Link, as_json: bool) -> String {
    let Some(status) = &link.status else {
        return String::new();
    };
    let now = monotonic_ns();
    let age_s = now.saturating_sub(status.at_ns) as f64 / 1e9;
    let truth = link.truth.as_ref().map(|t| &t.message);
    let service = link.service(Topic::Status);
    if as_json {
        let v = status_json(&status.message, truth, service, age_s);
        format!("{}\n", if_compact(&v))
    } else {
        status_text(&status.message, truth, service, age_s)
    }
}

fn if_compact(v: &Value) -> String {
    serde_json::to_string(v).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
}

/// The phase name of a wire value (`"waiting"` .. `"holding"`, `"unknown"` otherwise;
/// validation refuses unknown values before they get here).
pub fn phase_name(v: u32) -> &'static str {
    Phase::from_u32(v).map_or("unknown", Phase::name)
}

/// The paper's path name, `"C1"`..`"Ck"`, or `None` before a path is chosen.
pub fn path_name(path: u32) -> Option<String> {
    (path > 0).then(|| format!("C{path}"))
}

/// ns to us (exact to the ns: three decimals).
pub fn ns_to_us(ns: u64) -> f64 {
    ns as f64 / 1e3
}

/// ns to s, rounded to the ms.
pub fn ns_to_s(ns: u64) -> f64 {
    (ns as f64 / 1e6).round() / 1e3
}

/// `{count, p50, p99, p999, max}` of a latency summary, in microseconds.
pub fn latency_us(l: &LatencySummary) -> Value {
    json!({
        "count": l.count,
        "p50": ns_to_us(l.p50_ns),
        "p99": ns_to_us(l.p99_ns),
        "p999": ns_to_us(l.p999_ns),
        "max": ns_to_us(l.max_ns),
    })
}

/// `{fifo, mlock, pinned}` from the status flags.
pub fn rt_json(flags: u32) -> Value {
    json!({
        "fifo": flags & STATUS_RT_FIFO != 0,
        "mlock": flags & STATUS_RT_MLOCK != 0,
        "pinned": flags & STATUS_RT_PINNED != 0,
    })
}

/// Rejected messages by reason name (every defined reason, zeros included).
pub fn rejected_json(s: &DaemonStatus) -> Value {
    let mut m = Map::new();
    for r in RejectReason::ALL {
        m.insert(r.name().to_string(), json!(s.rejected_for(r)));
    }
    Value::Object(m)
}

/// The counters of a status.
pub fn counters_json(s: &DaemonStatus) -> Value {
    json!({
        "ticks": s.ticks,
        "missed_deadlines": s.missed_deadlines,
        "plant_losses": s.plant_losses,
        "scene_losses": s.scene_losses,
        "phase_transitions": s.phase_transitions,
        "errors": s.error_count,
        "rejected": rejected_json(s),
    })
}

/// Every latency metric, `{name: {count, p50, p99, p999, max}}` in us.
pub fn latencies_json(s: &DaemonStatus) -> Value {
    let mut m = Map::new();
    for metric in LatencyMetric::ALL {
        m.insert(metric.name().to_string(), latency_us(s.latency_for(metric)));
    }
    Value::Object(m)
}

/// Scene time of a ground truth, s (its stamp minus the scenario start).
pub fn scene_time_s(t: &GroundTruth) -> f64 {
    t.header
        .stamp_ns
        .saturating_sub(t.evaluation.scenario_start_ns) as f64
        / 1e9
}

/// Scene time of the grasp, s, when grasped.
pub fn grasp_time_s(t: &GroundTruth) -> Option<f64> {
    let e = &t.evaluation;
    (e.flags & EVAL_GRASPED != 0 && e.grasp_stamp_ns >= e.scenario_start_ns)
        .then(|| (e.grasp_stamp_ns - e.scenario_start_ns) as f64 / 1e9)
}

fn finite_or_null(x: f64, valid: bool) -> Value {
    if valid && x.is_finite() {
        json!((x * 1e3).round() / 1e3)
    } else {
        Value::Null
    }
}

/// The scene's evaluation as JSON.
pub fn truth_json(t: &GroundTruth) -> Value {
    let e = &t.evaluation;
    let arm = e.flags & EVAL_ARM_KNOWN != 0;
    let clr = e.flags & EVAL_CLEARANCE_VALID != 0;
    json!({
        "scene_pid": t.header.source_id,
        "scene_time_s": (scene_time_s(t) * 1e3).round() / 1e3,
        "grasped": e.flags & EVAL_GRASPED != 0,
        "t_grasp_s": grasp_time_s(t),
        "position_error_mm": finite_or_null(e.ee_position_error_mm, arm),
        "orientation_error_rad": finite_or_null(e.ee_orientation_error_rad, arm),
        "clearance_mm": finite_or_null(e.clearance_mm, clr),
        "min_clearance_mm": finite_or_null(e.min_clearance_mm, clr),
        "collisions": e.collisions,
        "in_collision": e.flags & EVAL_IN_COLLISION != 0,
    })
}

/// `pursuit status --json`: one object.
pub fn status_json(
    s: &DaemonStatus,
    truth: Option<&GroundTruth>,
    service: &str,
    age_s: f64,
) -> Value {
    json!({
        "service": service,
        "age_s": (age_s * 1e3).round() / 1e3,
        "pid": s.pid,
        "phase": phase_name(s.phase),
        "plant_connected": s.flags & STATUS_PLANT_CONNECTED != 0,
        "scene_connected": s.flags & STATUS_SCENE_CONNECTED != 0,
        "path": path_name(s.path),
        "path_obstacle_id": (s.path_obstacle_id != NO_OBSTACLE_ID).then_some(s.path_obstacle_id),
        "path_changes": s.path_changes,
        "blocked": s.flags & STATUS_BLOCKED != 0,
        "blocked_s": ns_to_s(s.blocked_ns),
        "joint_count": s.joint_count,
        "rate_hz": s.rate_hz,
        "counters": counters_json(s),
        "latency_us": latencies_json(s),
        "rt": rt_json(s.flags),
        "last_error": s.last_error().unwrap_or(""),
        "ground_truth": truth.map(truth_json),
    })
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// `pursuit status`: a few lines and the latency table.
pub fn status_text(
    s: &DaemonStatus,
    truth: Option<&GroundTruth>,
    service: &str,
    age_s: f64,
) -> String {
    let mut o = String::new();
    let f = s.flags;
    let _ = writeln!(
        o,
        "pursuitd pid {} on {service} (status {:.2} s old)",
        s.pid, age_s
    );
    let _ = writeln!(
        o,
        "phase {:<10} plant connected: {}  scene connected: {}  path: {}",
        phase_name(s.phase),
        yes(f & STATUS_PLANT_CONNECTED != 0),
        yes(f & STATUS_SCENE_CONNECTED != 0),
        path_name(s.path).unwrap_or_else(|| "-".into())
    );
    let _ = writeln!(
        o,
        "path changes {}  blocked: {} ({:.2} s so far)",
        s.path_changes,
        yes(f & STATUS_BLOCKED != 0),
        ns_to_s(s.blocked_ns)
    );
    let _ = writeln!(
        o,
        "rate {} Hz, {} joints  rt: fifo {}  mlock {}  pinned {}",
        s.rate_hz,
        s.joint_count,
        yes(f & STATUS_RT_FIFO != 0),
        yes(f & STATUS_RT_MLOCK != 0),
        yes(f & STATUS_RT_PINNED != 0)
    );
    let _ = writeln!(
        o,
        "ticks {}  missed deadlines {}  plant losses {}  scene losses {}  phase transitions {}  errors {}",
        s.ticks,
        s.missed_deadlines,
        s.plant_losses,
        s.scene_losses,
        s.phase_transitions,
        s.error_count
    );
    let rejected: Vec<String> = RejectReason::ALL
        .iter()
        .filter(|r| s.rejected_for(**r) > 0)
        .map(|r| format!("{} {}", r.name(), s.rejected_for(*r)))
        .collect();
    let _ = writeln!(
        o,
        "rejected: {}",
        if rejected.is_empty() {
            "none".to_string()
        } else {
            rejected.join(", ")
        }
    );
    if let Ok(e) = s.last_error()
        && !e.is_empty()
    {
        let _ = writeln!(o, "last error: {e}");
    }
    let _ = writeln!(
        o,
        "{:<24} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "latency [us]", "count", "p50", "p99", "p99.9", "max"
    );
    for m in LatencyMetric::ALL {
        let l = s.latency_for(m);
        let _ = writeln!(
            o,
            "{:<24} {:>10} {:>10.1} {:>10.1} {:>10.1} {:>10.1}",
            m.name(),
            l.count,
            l.p50_ns as f64 / 1e3,
            l.p99_ns as f64 / 1e3,
            l.p999_ns as f64 / 1e3,
            l.max_ns as f64 / 1e3
        );
    }
    if let Some(t) = truth {
        let e = &t.evaluation;
        let arm = e.flags & EVAL_ARM_KNOWN != 0;
        let clr = e.flags & EVAL_CLEARANCE_VALID != 0;
        let num = |x: f64, ok: bool, d: usize| {
            if ok && x.is_finite() {
                format!("{x:.d$}")
            } else {
                "-".into()
            }
        };
        let _ = writeln!(
            o,
            "scene pid {}: t {:.2} s  grasped {}{}  error {} mm / {} rad  clearance {} mm (min {})  collisions {}",
            t.header.source_id,
            scene_time_s(t),
            yes(e.flags & EVAL_GRASPED != 0),
            grasp_time_s(t)
                .map(|g| format!(" at {g:.3} s"))
                .unwrap_or_default(),
            num(e.ee_position_error_mm, arm, 1),
            num(e.ee_orientation_error_rad, arm, 3),
            num(e.clearance_mm, clr, 1),
            num(e.min_clearance_mm, clr, 1),
            e.collisions
        );
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::Header;

    fn sample() -> DaemonStatus {
        let mut s = DaemonStatus {
            header: Header::new(42, 7, 1_000),
            phase: Phase::Tracking as u32,
            flags: STATUS_PLANT_CONNECTED | STATUS_RT_MLOCK,
            pid: 42,
            path: 2,
            path_obstacle_id: 3,
            joint_count: 6,
            rate_hz: 1000.0,
            ticks: 12_345,
            missed_deadlines: 6,
            plant_losses: 1,
            ..DaemonStatus::default()
        };
        s.rejected[RejectReason::StampTooOld.index()] = 9;
        s.latency[LatencyMetric::TickCompute as usize] = LatencySummary {
            count: 10,
            p50_ns: 1_500,
            p99_ns: 12_345,
            p999_ns: 20_000,
            max_ns: 31_000,
        };
        s
    }

    #[test]
    fn json_carries_phase_connections_counters_and_latencies() {
        let v = status_json(&sample(), None, "p/status", 0.05);
        assert_eq!(v["phase"], "tracking");
        assert_eq!(v["plant_connected"], true);
        assert_eq!(v["scene_connected"], false);
        assert_eq!(v["path"], "C2");
        assert_eq!(v["path_obstacle_id"], 3);
        assert_eq!(v["counters"]["ticks"], 12_345);
        assert_eq!(v["counters"]["missed_deadlines"], 6);
        assert_eq!(v["counters"]["rejected"]["stamp_too_old"], 9);
        assert_eq!(v["counters"]["rejected"]["not_finite"], 0);
        assert_eq!(v["latency_us"]["tick_compute"]["p99"], 12.345);
        assert_eq!(v["rt"]["mlock"], true);
        assert_eq!(v["rt"]["fifo"], false);
        assert!(v["ground_truth"].is_null());
    }

    #[test]
    fn text_names_rejection_reasons_and_shows_the_table() {
        let t = status_text(&sample(), None, "p/status", 0.05);
        assert!(t.contains("phase tracking"), "{t}");
        assert!(t.contains("stamp_too_old 9"), "{t}");
        assert!(t.contains("missed deadlines 6"), "{t}");
        assert!(t.contains("tick_compute"), "{t}");
        assert!(t.contains("12.3"), "{t}");
    }

    #[test]
    fn path_and_grasp_time() {
        assert_eq!(path_name(0), None);
        assert_eq!(path_name(3).as_deref(), Some("C3"));
        let mut g = GroundTruth::default();
        g.evaluation.scenario_start_ns = 1_000_000_000;
        g.evaluation.grasp_stamp_ns = 10_470_000_000;
        assert_eq!(grasp_time_s(&g), None, "not flagged grasped yet");
        g.evaluation.flags = EVAL_GRASPED;
        let t = grasp_time_s(&g).expect("grasped");
        assert!((t - 9.47).abs() < 1e-9, "{t}");
    }
}
