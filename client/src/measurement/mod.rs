//! `pursuit bench [--json] [--quick] [--out DIR]`: how close Pursuit comes to what
//! this machine allows and how far ahead it is of what a user would pick instead,
//! each as a ratio measured side by side in the same run (issue 5).
//!
//! | section | ours | against | module |
//! |---|---|---|---|
//! | `tick` | `Tracker::tick` at 4, 16, 32 obstacles (32 = `MAX_OBSTACLES`, the most a scene may have), the paper's method (`TrackerParams::default()`); and the constrained tick (the default scenario's tracker, obstacles crossing near the base) at 4, 16, 32 against issue 10's budget | the naive tick (heap `DMatrix`, SVD pseudo-inverse, dense projector) at 4 | [`tick`], [`naive`] |
//! | `qp` | our QP solver on the constrained tick's problems at 4 and 32 obstacles | Clarabel on the same problems | [`qp`] |
//! | `wake` | the daemon's loop timing at 1 kHz | the bare deadline-sleep loop, same RT settings | [`wake`] |
//! | `ipc` | iceoryx2 `JointCommand` -> `JointState` round trip | the same bytes over UDS and UDP; iceoryx2 bare ping-pong (floor) | [`ipc`], [`link`], [`peer`] |
//! | `planner` | `ScenePlanner` observe + plan, 5/17/33 bodies, 40/200 points | (absolute) | [`planner`] |
//! | `motion` | `ScenePlanner::plan_at` with a motion plan made anew, on `pursuit suite --seed 1` scenes | (absolute) | [`motion`] |
//! | `rate` | the real `pursuitd` + `sim-plant` at 1, 2, 5, 10 kHz: missed deadlines | (absolute; `max_hz` within 0.1 %) | [`rate`] |
//! | `memory` | the daemon's resident set during the 1 kHz `rate` run | (absolute) | [`memory`] |
//! | `suite` | `pursuit suite` over 20 (quick) or 100 scenes: scenes per second | (absolute; 100 scenes in < 60 s) | [`suite`] |
//! | `observers` | the daemon at 1 kHz with `pursuit record`, `pursuit view` and a subscribed client | the same run without them | [`observers`] |
//!
//! ## JSON (`--json`): one object
//! ```text
//! {
//!   "tick":    { "obstacles_4":  {"p50_ns", "p99_ns"}, "obstacles_16": {..}, "obstacles_32": {..},
//!                "naive_4": {"p50_ns", "p99_ns"},
//!                "vs_naive": ours/naive p50 at 4 obstacles, "vs_naive_p99": the same at p99,
//!                "constrained_4": {"p50_ns", "p99_ns"}, "constrained_16": {..}, "constrained_32": {..},
//!                "issue10": {"constrained_4": {"p99_ns", "budget_p99_ns", "met"}, "constrained_32": {..}} },
//!   "qp":      { "obstacles_4": {"ours": {"p50_ns", "p99_ns"}, "clarabel": {..}, "vs_clarabel",
//!                "vs_clarabel_p99"}, "obstacles_32": {..} },
//!   "wake":    { "ours":  {"p50_us", "p99_us", "p999_us", "max_us"}, "floor": {..},
//!                "vs_floor_p99", "vs_floor_p999" },
//!   "ipc":     { "iceoryx2": {"p50_us", "p99_us", "p999_us", "max_us"}, "uds": {..}, "udp": {..},
//!                "floor": {..}, "vs_uds_p99", "vs_udp_p99", "vs_floor_p99" },
//!   "planner": { "bodies_5_hist_40": {"p50_us", "p99_us"}, "bodies_5_hist_200", "bodies_17_hist_40",
//!                "bodies_17_hist_200", "bodies_33_hist_40", "bodies_33_hist_200" (default predictor),
//!                "poly_bodies_17_hist_40" },
//!   "motion":  { "update": {"p50_us", "p99_us", "p999_us", "max_us"}, "scenes", "updates", "found" },
//!   "rate":    { "hz_1000": {"ticks", "missed", "missed_pct"}, "hz_2000", "hz_5000", "hz_10000",
//!                "max_hz" },
//!   "memory":  { "daemon_rss_mib": max of the samples, "daemon_rss_last_mib", "samples": count },
//!   "suite":   { "scenes", "jobs", "elapsed_s", "scenes_per_s" },
//!   "observers": { "without": {"ticks", "missed", "missed_pct", "tick_p50_us", "tick_p99_us",
//!                "tick_p999_us", "wake_p50_us", "wake_p99_us", "wake_p999_us"}, "with": {..},
//!                "tick_p99_with_vs_without", "wake_p99_with_vs_without", "recorded_messages",
//!                "lost", "viewer_messages", "viewer_rate_hz" },
//!   "meta":    { "quick", "pid", "tick": {"ticks", "vs_naive_basis", "constrained": {"scenario",
//!                "obstacles_N": {"crossings", "ticks", "paired", "active", "relaxed", "blocked",
//!                "guard_near", "guard_alarms"}}},
//!                "qp": {"obstacles_N": {"problems", "skipped", "disagree", "mean_constraints"}}, "wake": {"rate_hz", "seconds_each",
//!                "samples": {"ours", "floor"}, "missed": {"ours", "floor"}, "rt"},
//!                "ipc": {"rate_hz", "seconds_each", "samples": {transport: n}, "lost": {transport: n},
//!                "rt", "polling"}, "planner": {"updates"}, "rate": {"seconds_each",
//!                "max_missed_pct", "rt", "stops": {hz: [daemon, plant]}},
//!                "memory": {"rate_hz", "samples_mib": [..]}, "figures": [paths] }
//! }
//! ```
//! Every figure outside `meta` is a finite positive number (ratios are `ours / other`:
//! lower is better), except the `rate` counts `missed`, `missed_pct` and `max_hz`,
//! which are legitimately 0 (no deadline missed; no rate within 0.1 %), and the
//! `observers` counts `missed`, `missed_pct` and `lost`; `tick.issue10.*.met` is a
//! boolean (the measured p99 under the budget). `meta` holds
//! counts (which may be 0) and descriptions.

pub mod figure;
pub mod ipc;
pub mod link;
pub mod memory;
pub mod motion;
pub mod naive;
pub mod observers;
pub mod peer;
pub mod planner;
pub mod qp;
pub mod rate;
pub mod stats;
pub mod suite;
pub mod tick;
pub mod wake;
pub mod wire;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result};
use serde_json::{Map, Value, json};

use stats::{Summary, ratio, us};

/// Arguments of `pursuit bench`.
#[derive(Debug, Clone, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct BenchArgs {
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Short runs (the whole bench in well under a minute).
    #[arg(long)]
    pub quick: bool,
    /// Write the percentile figures (SVG) and bench.json into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// How long each section runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Short runs.
    pub quick: bool,
    /// Ticks timed per case.
    pub ticks: usize,
    /// Wake: time of each loop (floor, ours).
    pub wake_each: Duration,
    /// Ipc: time of each transport.
    pub ipc_each: Duration,
    /// Planner updates timed per case.
    pub planner_updates: usize,
    /// Motion: suite scenes planned, and updates timed on each.
    pub motion_scenes: (usize, usize),
    /// Rate: time of each rate's daemon run.
    pub rate_each: Duration,
    /// Suite: scenes run.
    pub suite_scenes: u64,
    /// Observers: time of each of the two daemon runs.
    pub observers_each: Duration,
}

impl Plan {
    /// `--quick`: about 30 s in all.
    pub fn quick() -> Self {
        Self {
            quick: true,
            ticks: 20_000,
            wake_each: Duration::from_secs(2),
            ipc_each: Duration::from_secs(2),
            planner_updates: 40,
            motion_scenes: (5, 2),
            rate_each: Duration::from_secs(2),
            suite_scenes: 20,
            observers_each: Duration::from_secs(3),
        }
    }

    /// The full bench: about 2 minutes.
    pub fn full() -> Self {
        Self {
            quick: false,
            ticks: 200_000,
            wake_each: Duration::from_secs(10),
            ipc_each: Duration::from_secs(10),
            planner_updates: 400,
            motion_scenes: (20, 4),
            rate_each: Duration::from_secs(5),
            suite_scenes: 100,
            observers_each: Duration::from_secs(10),
        }
    }
}

/// Everything one bench run measured.
#[derive(Debug, Clone)]
pub struct BenchReport {
    /// The plan it ran.
    pub plan: Plan,
    /// Tick compute.
    pub tick: tick::TickResult,
    /// Our QP solver against Clarabel, at 4 and 32 obstacles.
    pub qp: [qp::QpCase; 2],
    /// Wake-up lateness.
    pub wake: wake::WakeResult,
    /// Round trips per transport, in [`link::Transport::ALL`] order.
    pub ipc: Vec<ipc::IpcRun>,
    /// Planner update times.
    pub planner: Vec<planner::PlannerCase>,
    /// Planner update times with a motion plan.
    pub motion: motion::MotionResult,
    /// The daemon at each rate, and its resident set.
    pub rate: rate::RateResult,
    /// The suite's speed.
    pub suite: suite::SuiteSpeed,
    /// The daemon with and without observers.
    pub observers: observers::ObserversResult,
    /// Figures written.
    pub figures: Vec<PathBuf>,
}

/// Runs every section; the ipc peer is `exe` (normally this very binary).
pub fn run(plan: Plan, exe: &Path, out: Option<&Path>) -> Result<BenchReport> {
    let tick = tick::run(plan.ticks).context("tick section")?;
    let qp = qp::run(plan.ticks / 10);
    let planner = planner::run(plan.planner_updates);
    let (scenes, each) = plan.motion_scenes;
    let motion = motion::run(scenes, each).context("motion section")?;
    let wake = wake::run(plan.wake_each).context("wake section")?;
    let ipc = ipc::run(plan.ipc_each, exe).context("ipc section")?;
    let rate = rate::run(plan.rate_each, out).context("rate section")?;
    let suite = suite::run(plan.suite_scenes).context("suite section")?;
    let observers = observers::run(plan.observers_each, out).context("observers section")?;
    let mut report = BenchReport {
        plan,
        tick,
        qp,
        wake,
        ipc,
        planner,
        motion,
        rate,
        suite,
        observers,
        figures: Vec::new(),
    };
    if let Some(dir) = out {
        report.figures.push(figure::percentiles(
            dir,
            "wake_latency.svg",
            "Wake-up lateness at 1 kHz",
            &[
                ("ours (daemon loop)", &report.wake.ours),
                ("floor (bare deadline sleep)", &report.wake.floor),
            ],
        )?);
        let curves: Vec<(&str, &hdrhistogram::Histogram<u64>)> = report
            .ipc
            .iter()
            .map(|r| (label(r.transport), &r.rtt))
            .collect();
        report.figures.push(figure::percentiles(
            dir,
            "ipc_round_trip.svg",
            "Command to joint-state round trip at 1 kHz",
            &curves,
        )?);
        let path = dir.join("bench.json");
        std::fs::write(&path, serde_json::to_string_pretty(&report.to_json())?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(report)
}

fn label(t: link::Transport) -> &'static str {
    match t {
        link::Transport::Iceoryx2 => "iceoryx2 (ours)",
        link::Transport::Uds => "Unix datagram socket",
        link::Transport::Udp => "UDP loopback",
        link::Transport::Floor => "iceoryx2 bare ping-pong (floor)",
    }
}

/// `pursuit bench`: runs and prints.
pub fn execute(args: &BenchArgs) -> Result<()> {
    let plan = if args.quick {
        Plan::quick()
    } else {
        Plan::full()
    };
    let exe = std::env::current_exe().context("locating the pursuit binary for the echo peer")?;
    let report = run(plan, &exe, args.out.as_deref())?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report.to_json())?);
    } else {
        print!("{}", report.table());
    }
    Ok(())
}

impl BenchReport {
    fn ipc_summary(&self, t: link::Transport) -> Summary {
        self.ipc
            .iter()
            .find(|r| r.transport == t)
            .map_or_else(|| Summary::of(&stats::histogram()), |r| Summary::of(&r.rtt))
    }

    /// The ratios, in table order: (key, value, target).
    pub fn ratios(&self) -> Vec<(&'static str, f64, &'static str)> {
        use link::Transport::*;
        let (wo, wf) = (Summary::of(&self.wake.ours), Summary::of(&self.wake.floor));
        let ice = self.ipc_summary(Iceoryx2);
        vec![
            ("tick.vs_naive (p50)", self.tick.vs_naive(), "<= 0.1"),
            ("tick.vs_naive_p99", self.tick.vs_naive_p99(), ""),
            ("wake.vs_floor_p99", ratio(wo.p99, wf.p99), "<= 1.2"),
            ("wake.vs_floor_p999", ratio(wo.p999, wf.p999), ""),
            (
                "ipc.vs_uds_p99",
                ratio(ice.p99, self.ipc_summary(Uds).p99),
                "<= 0.33",
            ),
            (
                "ipc.vs_udp_p99",
                ratio(ice.p99, self.ipc_summary(Udp).p99),
                "",
            ),
            (
                "ipc.vs_floor_p99",
                ratio(ice.p99, self.ipc_summary(Floor).p99),
                "<= 1.5",
            ),
            ("qp.vs_clarabel_4 (p50)", self.qp[0].vs_clarabel(), ""),
            ("qp.vs_clarabel_32 (p50)", self.qp[1].vs_clarabel(), ""),
        ]
    }

    /// The JSON object of the module doc.
    pub fn to_json(&self) -> Value {
        let r = self.ratios();
        let mut tick = Map::new();
        for (n, s) in &self.tick.ours {
            tick.insert(format!("obstacles_{n}"), s.json_ns());
        }
        tick.insert("naive_4".into(), self.tick.naive_4.json_ns());
        tick.insert("vs_naive".into(), json!(r[0].1));
        tick.insert("vs_naive_p99".into(), json!(r[1].1));
        let mut issue10 = Map::new();
        let mut cons_meta = Map::new();
        cons_meta.insert("scenario".into(), json!(crate::scenarios::DEFAULT));
        for c in &self.tick.constrained {
            let key = format!("constrained_{}", c.obstacles);
            tick.insert(key.clone(), c.tick.json_ns());
            if let (Some(b), Some(met)) = (c.budget_p99_ns(), c.budget_met()) {
                issue10.insert(
                    key,
                    json!({"p99_ns": c.tick.p99, "budget_p99_ns": b, "met": met}),
                );
            }
            let a = &c.activity;
            cons_meta.insert(
                format!("obstacles_{}", c.obstacles),
                json!({
                    "crossings": c.crossings,
                    "ticks": a.ticks,
                    "paired": a.paired,
                    "active": a.active,
                    "relaxed": a.relaxed,
                    "blocked": a.blocked,
                    "guard_near": a.guard_near,
                    "guard_alarms": a.guard_alarms,
                }),
            );
        }
        tick.insert("issue10".into(), Value::Object(issue10));
        let mut ipc = Map::new();
        for t in link::Transport::ALL {
            ipc.insert(t.name().into(), self.ipc_summary(t).json_us4());
        }
        ipc.insert("vs_uds_p99".into(), json!(r[4].1));
        ipc.insert("vs_udp_p99".into(), json!(r[5].1));
        ipc.insert("vs_floor_p99".into(), json!(r[6].1));
        let mut planner = Map::new();
        for c in &self.planner {
            planner.insert(c.key(), c.update.json_us2());
        }
        let mut qp = Map::new();
        let mut qp_meta = Map::new();
        for c in &self.qp {
            qp.insert(
                format!("obstacles_{}", c.obstacles),
                json!({
                    "ours": c.ours.json_ns(),
                    "clarabel": c.clarabel.json_ns(),
                    "vs_clarabel": c.vs_clarabel(),
                    "vs_clarabel_p99": c.vs_clarabel_p99(),
                }),
            );
            qp_meta.insert(
                format!("obstacles_{}", c.obstacles),
                json!({
                    "problems": c.problems,
                    "skipped": c.skipped,
                    "disagree": c.disagree,
                    "mean_constraints": c.mean_constraints,
                }),
            );
        }
        let mut rate = Map::new();
        let mut stops = Map::new();
        for r in &self.rate.runs {
            rate.insert(
                format!("hz_{}", r.hz),
                json!({"ticks": r.ticks, "missed": r.missed, "missed_pct": r.missed_pct()}),
            );
            stops.insert(r.hz.to_string(), json!(r.stops));
        }
        rate.insert("max_hz".into(), json!(self.rate.max_hz()));
        let mem = &self.rate.memory;
        let per_transport = |f: &dyn Fn(&ipc::IpcRun) -> u64| -> Value {
            Value::Object(
                self.ipc
                    .iter()
                    .map(|r| (r.transport.name().to_string(), json!(f(r))))
                    .collect(),
            )
        };
        json!({
            "tick": tick,
            "qp": qp,
            "wake": {
                "ours": Summary::of(&self.wake.ours).json_us4(),
                "floor": Summary::of(&self.wake.floor).json_us4(),
                "vs_floor_p99": r[2].1,
                "vs_floor_p999": r[3].1,
            },
            "ipc": ipc,
            "planner": planner,
            "motion": {
                "update": self.motion.update.json_us4(),
                "scenes": self.motion.scenes,
                "updates": self.motion.updates,
                "found": self.motion.found,
            },
            "rate": rate,
            "suite": {
                "scenes": self.suite.scenes,
                "jobs": self.suite.jobs,
                "elapsed_s": self.suite.elapsed_s,
                "scenes_per_s": self.suite.scenes_per_s(),
            },
            "observers": self.observers.json(),
            "memory": {
                "daemon_rss_mib": mem.max_mib(),
                "daemon_rss_last_mib": mem.last_mib(),
                "samples": mem.samples_mib.len(),
            },
            "meta": {
                "quick": self.plan.quick,
                "pid": std::process::id(),
                "tick": {
                    "ticks": self.tick.naive_4.count,
                    "vs_naive_basis": "p50",
                    "constrained": cons_meta,
                },
                "qp": qp_meta,
                "wake": {
                    "rate_hz": wake::RATE_HZ,
                    "seconds_each": self.plan.wake_each.as_secs_f64(),
                    "samples": {"ours": self.wake.ours.len(), "floor": self.wake.floor.len()},
                    "missed": {"ours": self.wake.missed.0, "floor": self.wake.missed.1},
                    "rt": self.wake.rt.to_string(),
                },
                "ipc": {
                    "rate_hz": ipc::RATE_HZ,
                    "seconds_each": self.plan.ipc_each.as_secs_f64(),
                    "samples": per_transport(&|r| r.rtt.len()),
                    "lost": per_transport(&|r| r.lost),
                    "rt": self.ipc.first().map(|r| r.rt.clone()).unwrap_or_default(),
                    "polling": format!(
                        "peer (SCHED_FIFO {}, own CPU) spins on a non-blocking receive from {} us before each ping is due; bench (daemon RT settings, own CPU) spins {} us after each send, then polls every {} us, gives up at {} us",
                        peer::PEER_FIFO_PRIORITY, peer::LEAD_NS / 1000,
                        ipc::SPIN_NS / 1000, ipc::SLEEP_POLL_NS / 1000, ipc::GIVE_UP_NS / 1000
                    ),
                },
                "planner": {"updates": self.plan.planner_updates},
                "rate": {
                    "seconds_each": self.rate.seconds_each,
                    "max_missed_pct": rate::MAX_MISSED_PCT,
                    "rt": self.rate.rt,
                    "stops": stops,
                },
                "memory": {"rate_hz": rate::MEMORY_RATE_HZ, "samples_mib": mem.samples_mib},
                "figures": self.figures.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            }
        })
    }

    /// The printed table: ratios first, then each section.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let mem = &self.rate.memory;
        let mode = if self.plan.quick { " (quick)" } else { "" };
        let _ = writeln!(
            s,
            "pursuit bench{mode}: ratios are ours / other, lower is better"
        );
        let _ = writeln!(s, "{:<24} {:>10}  target", "ratio", "value");
        for (k, v, target) in self.ratios() {
            let _ = writeln!(s, "{k:<24} {v:>10.3}  {target}");
        }
        let _ = writeln!(s, "\ntick compute (ns)         p50       p99");
        for (n, t) in &self.tick.ours {
            let _ = writeln!(s, "ours, {n:>2} obstacles   {:>9.0} {:>9.0}", t.p50, t.p99);
        }
        let nv = &self.tick.naive_4;
        let _ = writeln!(s, "naive, 4 obstacles   {:>9.0} {:>9.0}", nv.p50, nv.p99);
        let _ = writeln!(
            s,
            "\nconstrained tick (ns), {}'s tracker,\n{:<34}p50       p99  budget",
            crate::scenarios::DEFAULT,
            "obstacles crossing near the base"
        );
        for c in &self.tick.constrained {
            let _ = writeln!(
                s,
                "constrained, {:>2} obstacles   {:>9.0} {:>9.0}  {}",
                c.obstacles,
                c.tick.p50,
                c.tick.p99,
                c.verdict()
            );
        }
        for c in &self.tick.constrained {
            let a = &c.activity;
            let pct = |x: usize| 100.0 * x as f64 / a.ticks.max(1) as f64;
            let _ = writeln!(
                s,
                "  {:>2} obstacles, {} crossing near the base; % of ticks: a pair active {:.2}, relaxed {:.2}, blocked {:.2}, the guard carrying a near obstacle {:.2}; {} guard alarms",
                c.obstacles,
                c.crossings,
                pct(a.active),
                pct(a.relaxed),
                pct(a.blocked),
                pct(a.guard_near),
                a.guard_alarms
            );
        }
        let _ = writeln!(
            s,
            "\nQP solve (ns), the constrained tick's problems   p50       p99  problems  constraints"
        );
        for c in &self.qp {
            for (name, x) in [("ours", &c.ours), ("Clarabel", &c.clarabel)] {
                let _ = writeln!(
                    s,
                    "{name:<9} {:>2} obstacles                      {:>9.0} {:>9.0} {:>9} {:>12.1}",
                    c.obstacles, x.p50, x.p99, c.problems, c.mean_constraints
                );
            }
            if c.skipped + c.disagree > 0 {
                let _ = writeln!(
                    s,
                    "  {} skipped (Clarabel found no solution), {} solutions apart",
                    c.skipped, c.disagree
                );
            }
        }
        let row = |s: &mut String, name: &str, x: &Summary| {
            let _ = writeln!(
                s,
                "{name:<32} {:>8.1} {:>8.1} {:>8.1} {:>8.1}",
                us(x.p50),
                us(x.p99),
                us(x.p999),
                us(x.max)
            );
        };
        let _ = writeln!(
            s,
            "\nwake-up lateness at 1 kHz (us)        p50      p99    p99.9      max"
        );
        row(&mut s, "ours (daemon loop)", &Summary::of(&self.wake.ours));
        row(
            &mut s,
            "floor (bare deadline sleep)",
            &Summary::of(&self.wake.floor),
        );
        let _ = writeln!(s, "  rt: {}", self.wake.rt);
        let _ = writeln!(
            s,
            "\nround trip at 1 kHz (us)              p50      p99    p99.9      max"
        );
        for r in &self.ipc {
            row(&mut s, label(r.transport), &Summary::of(&r.rtt));
        }
        if let Some(r) = self.ipc.first() {
            let _ = writeln!(
                s,
                "  sender rt: {}; peer: SCHED_FIFO {}, own CPU",
                r.rt,
                peer::PEER_FIFO_PRIORITY
            );
        }
        let _ = writeln!(s, "\nplanner update (us)                 p50       p99");
        for c in &self.planner {
            let _ = writeln!(
                s,
                "{:>2} bodies, {:>3} points, {:<5}  {:>9.1} {:>9.1}",
                c.bodies,
                c.history_points,
                c.mode.name(),
                us(c.update.p50),
                us(c.update.p99)
            );
        }
        let m = &self.motion;
        let _ = writeln!(
            s,
            "\nplanner update with a motion plan made anew (ms), {} suite scenes (seed {}), {} updates\n  p50 {:.2}  p99 {:.2}  p99.9 {:.2}  max {:.2}  a path found in {} of {}",
            m.scenes,
            motion::SEED,
            m.updates,
            m.update.p50 / 1e6,
            m.update.p99 / 1e6,
            m.update.p999 / 1e6,
            m.update.max / 1e6,
            m.found,
            m.updates
        );
        let _ = writeln!(
            s,
            "\ndaemon rate (pursuitd + sim-plant, {:.0} s each)   ticks   missed  missed %",
            self.rate.seconds_each
        );
        for r in &self.rate.runs {
            let _ = writeln!(
                s,
                "{:>6} Hz {:>40} {:>8} {:>9.3}",
                r.hz,
                r.ticks,
                r.missed,
                r.missed_pct()
            );
        }
        let _ = writeln!(
            s,
            "max_hz (at most {} % missed): {}   daemon rt: {}",
            rate::MAX_MISSED_PCT,
            self.rate.max_hz(),
            self.rate.rt
        );
        let _ = writeln!(
            s,
            "\ndaemon resident set at {} Hz: max {:.1} MiB, last {:.1} MiB ({} samples)",
            rate::MEMORY_RATE_HZ,
            mem.max_mib(),
            mem.last_mib(),
            mem.samples_mib.len()
        );
        let _ = writeln!(
            s,
            "\nsuite: {} scenes in {:.1} s on {} jobs: {:.1} scenes/s",
            self.suite.scenes,
            self.suite.elapsed_s,
            self.suite.jobs,
            self.suite.scenes_per_s()
        );
        s.push_str(&self.observers.rows());
        for f in &self.figures {
            let _ = writeln!(s, "figure: {}", f.display());
        }
        s
    }
}
