//! What a run produced: the `summary.json` / `pursuit run --json` object and the
//! printed summary.

use std::fmt::Write as _;
use std::path::PathBuf;

use pursuit_interface::scene_to_client::{EVAL_ARM_KNOWN, EVAL_CLEARANCE_VALID, EVAL_GRASPED};
use pursuit_interface::{DaemonStatus, GroundTruth, LatencyMetric, LatencySummary};
use serde_json::{Value, json};

use crate::children::StopReport;
use crate::operations::status::{
    counters_json, grasp_time_s, latency_us, path_name, phase_name, rt_json, truth_json,
};

/// Why the run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// The scene reported the grasp.
    Grasped,
    /// The duration elapsed.
    Duration,
    /// The scene reported the scenario finished.
    ScenarioFinished,
    /// Ctrl-C.
    Interrupted,
}

impl End {
    /// snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Grasped => "grasped",
            Self::Duration => "duration",
            Self::ScenarioFinished => "scenario_finished",
            Self::Interrupted => "interrupted",
        }
    }
}

/// Everything the summary is made of.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Scenario name.
    pub scenario: String,
    /// The run directory.
    pub run_dir: PathBuf,
    /// Where the daemon wrote its statistics (`None` with `--attach`).
    pub stats_dir: Option<PathBuf>,
    /// Attached to running processes (started nothing).
    pub attached: bool,
    /// Why it ended.
    pub end: End,
    /// The duration asked for, s.
    pub duration_s: f64,
    /// Wall time from both peers connected to the end, s.
    pub elapsed_s: f64,
    /// The control rate asked for, Hz.
    pub requested_rate_hz: f64,
    /// The last daemon status.
    pub status: Option<DaemonStatus>,
    /// The last ground truth.
    pub truth: Option<GroundTruth>,
    /// Daemon process id.
    pub daemon_pid: Option<u32>,
    /// Plant process id.
    pub plant_pid: Option<u32>,
    /// How the children were stopped (empty with `--attach`).
    pub stops: Vec<StopReport>,
    /// Files written into the run directory (relative to it), the daemon's included.
    pub files: Vec<String>,
    /// The daemon's own `summary.json` (from its final histograms), when it wrote one.
    pub daemon_summary: Option<Value>,
}

fn latency(s: Option<&DaemonStatus>, m: LatencyMetric) -> Value {
    latency_us(&s.map_or(LatencySummary::default(), |s| *s.latency_for(m)))
}

fn round(x: f64, d: i32) -> f64 {
    let k = 10f64.powi(d);
    (x * k).round() / k
}

/// How one child ended, as `summary.json` lists it.
pub fn stop_json(r: &StopReport) -> Value {
    json!({
        "name": r.name, "pid": r.pid, "how": r.how.name(),
        "took_s": round(r.took_s, 3), "exit_code": r.code, "signal": r.signal,
    })
}

/// The `summary.json` object (also what `pursuit run --json` prints).
pub fn summary_json(o: &Outcome) -> Value {
    let s = o.status.as_ref();
    let e = o.truth.as_ref().map(|t| t.evaluation);
    let clearance_valid = e.is_some_and(|e| e.flags & EVAL_CLEARANCE_VALID != 0);
    let arm_known = e.is_some_and(|e| e.flags & EVAL_ARM_KNOWN != 0);
    let ticks = s.map_or(0, |s| s.ticks);
    let missed = s.map_or(0, |s| s.missed_deadlines);
    let stops: Vec<Value> = o.stops.iter().map(stop_json).collect();
    json!({
        "scenario": o.scenario,
        "grasped": e.is_some_and(|e| e.flags & EVAL_GRASPED != 0),
        "t_grasp_s": o.truth.as_ref().and_then(grasp_time_s).map(|t| round(t, 4)),
        "path": s.and_then(|s| path_name(s.path)),
        "min_clearance_mm": e.filter(|_| clearance_valid).map(|e| round(e.min_clearance_mm, 3)),
        "collisions": e.map_or(0, |e| e.collisions),
        "final_position_error_mm": e.filter(|_| arm_known).map(|e| round(e.ee_position_error_mm, 3)),
        "final_orientation_error_rad": e.filter(|_| arm_known).map(|e| round(e.ee_orientation_error_rad, 5)),
        "rate_hz": s.map_or(o.requested_rate_hz, |s| s.rate_hz),
        "ticks": ticks,
        "missed_deadlines": missed,
        "missed_deadline_fraction": if ticks > 0 { missed as f64 / ticks as f64 } else { 0.0 },
        "wake_latency_us": latency(s, LatencyMetric::WakeLateness),
        "tick_compute_us": latency(s, LatencyMetric::TickCompute),
        "obs_to_cmd_us": latency(s, LatencyMetric::ObservationToCommand),
        "cmd_to_state_us": latency(s, LatencyMetric::CommandToState),
        "period_us": latency(s, LatencyMetric::Period),
        "observation_age_us": latency(s, LatencyMetric::ObservationAge),
        "planner_us": latency(s, LatencyMetric::Planner),
        "pids": { "daemon": o.daemon_pid, "plant": o.plant_pid },
        "rt": rt_json(s.map_or(0, |s| s.flags)),
        "phase": s.map_or("unknown", |s| phase_name(s.phase)),
        "counters": s.map(counters_json),
        "scene": o.truth.as_ref().map(truth_json),
        "end": o.end.name(),
        "duration_s": o.duration_s,
        "elapsed_s": round(o.elapsed_s, 3),
        "attached": o.attached,
        "run_dir": o.run_dir.display().to_string(),
        "stats_dir": o.stats_dir.as_ref().map(|d| d.display().to_string()),
        "stops": stops,
        "files": o.files,
        "daemon_summary": o.daemon_summary,
    })
}

/// The printed summary.
pub fn summary_text(o: &Outcome, v: &Value) -> String {
    let mut t = String::new();
    let f = |x: &Value, d: usize| x.as_f64().map_or("-".to_string(), |x| format!("{x:.d$}"));
    let _ = writeln!(
        t,
        "pursuit run {}: {} (ended: {}) after {:.2} s",
        o.scenario,
        if v["grasped"] == true {
            format!("grasped at {} s", f(&v["t_grasp_s"], 3))
        } else {
            "not grasped".to_string()
        },
        o.end.name(),
        o.elapsed_s
    );
    let _ = writeln!(
        t,
        "path {}  min clearance {} mm  collisions {}  final error {} mm / {} rad  phase {}",
        v["path"].as_str().unwrap_or("-"),
        f(&v["min_clearance_mm"], 1),
        v["collisions"],
        f(&v["final_position_error_mm"], 1),
        f(&v["final_orientation_error_rad"], 3),
        v["phase"].as_str().unwrap_or("-"),
    );
    if let Some(d) = &o.daemon_summary {
        let _ = writeln!(
            t,
            "path changes {}  blocked {} s  link-1 guard: {} escapes, {} s turning joint 1",
            d["path_changes"],
            f(&d["blocked_s"], 2),
            d["guard_escapes"],
            f(&d["guard_escape_s"], 2),
        );
    }
    let _ = writeln!(
        t,
        "rate {} Hz  ticks {}  missed deadlines {} ({:.3} %)  rt: fifo {} mlock {} pinned {}",
        v["rate_hz"],
        v["ticks"],
        v["missed_deadlines"],
        100.0 * v["missed_deadline_fraction"].as_f64().unwrap_or(0.0),
        v["rt"]["fifo"],
        v["rt"]["mlock"],
        v["rt"]["pinned"]
    );
    let _ = writeln!(
        t,
        "{:<22} {:>10} {:>10} {:>10} {:>10}",
        "latency [us]", "p50", "p99", "p99.9", "max"
    );
    for key in [
        "wake_latency_us",
        "tick_compute_us",
        "obs_to_cmd_us",
        "cmd_to_state_us",
        "observation_age_us",
        "planner_us",
    ] {
        let l = &v[key];
        let _ = writeln!(
            t,
            "{:<22} {:>10} {:>10} {:>10} {:>10}",
            key.trim_end_matches("_us"),
            f(&l["p50"], 1),
            f(&l["p99"], 1),
            f(&l["p999"], 1),
            f(&l["max"], 1)
        );
    }
    for r in &o.stops {
        let _ = writeln!(t, "{}", r.describe());
    }
    let _ = writeln!(t, "run directory: {}", o.run_dir.display());
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use pursuit_interface::Header;
    use pursuit_interface::daemon_to_client::{STATUS_RT_FIFO, STATUS_RT_PINNED};

    #[test]
    fn summary_has_every_documented_key() {
        let mut status = DaemonStatus {
            header: Header::new(10, 1, 0),
            phase: 3,
            flags: STATUS_RT_FIFO | STATUS_RT_PINNED,
            pid: 10,
            path: 2,
            rate_hz: 1000.0,
            ticks: 2000,
            missed_deadlines: 2,
            ..DaemonStatus::default()
        };
        status.latency[LatencyMetric::ObservationToCommand as usize] = LatencySummary {
            count: 5,
            p50_ns: 2000,
            p99_ns: 3000,
            p999_ns: 4000,
            max_ns: 5000,
        };
        let mut truth = GroundTruth::default();
        truth.evaluation.scenario_start_ns = 1_000_000_000;
        truth.evaluation.grasp_stamp_ns = 10_500_000_000;
        truth.evaluation.min_clearance_mm = 7.25;
        truth.evaluation.flags = EVAL_GRASPED | EVAL_CLEARANCE_VALID;
        let o = Outcome {
            scenario: "fig12".into(),
            run_dir: "runs/x".into(),
            stats_dir: Some("runs/x/stats".into()),
            attached: false,
            end: End::Grasped,
            duration_s: 12.0,
            elapsed_s: 10.0,
            requested_rate_hz: 1000.0,
            status: Some(status),
            truth: Some(truth),
            daemon_pid: Some(10),
            plant_pid: Some(11),
            stops: Vec::new(),
            files: vec!["summary.json".into()],
            daemon_summary: None,
        };
        let v = summary_json(&o);
        for key in [
            "scenario",
            "grasped",
            "t_grasp_s",
            "path",
            "min_clearance_mm",
            "collisions",
            "rate_hz",
            "ticks",
            "missed_deadlines",
            "wake_latency_us",
            "tick_compute_us",
            "obs_to_cmd_us",
            "cmd_to_state_us",
            "pids",
            "rt",
            "run_dir",
            "phase",
        ] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
        assert_eq!(v["grasped"], true);
        assert_eq!(v["t_grasp_s"], 9.5);
        assert_eq!(v["path"], "C2");
        assert_eq!(v["min_clearance_mm"], 7.25);
        assert_eq!(v["phase"], "grasped");
        assert_eq!(v["missed_deadline_fraction"], 0.001);
        assert_eq!(v["obs_to_cmd_us"]["p99"], 3.0);
        for k in ["p50", "p99", "p999", "max"] {
            assert!(v["cmd_to_state_us"][k].is_number(), "{k}");
        }
        assert_eq!(v["pids"]["plant"], 11);
        assert_eq!(v["rt"]["fifo"], true);
        assert_eq!(v["rt"]["mlock"], false);
        let text = summary_text(&o, &v);
        assert!(text.contains("grasped at 9.500 s"), "{text}");
        assert!(text.contains("path C2"), "{text}");
        assert!(!text.contains("link-1 guard"), "no daemon summary: {text}");
        let o = Outcome {
            daemon_summary: Some(json!({
                "path_changes": 3, "blocked_s": 0.25, "guard_escapes": 2, "guard_escape_s": 1.5,
            })),
            ..o
        };
        let text = summary_text(&o, &summary_json(&o));
        assert!(
            text.contains("path changes 3  blocked 0.25 s  link-1 guard: 2 escapes, 1.50 s"),
            "{text}"
        );
    }
}
