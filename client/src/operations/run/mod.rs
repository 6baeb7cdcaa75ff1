//! `pursuit run`: starts `pursuitd` and `sim-plant` (or attaches to running ones),
//! follows the run until the grasp or the duration, stops the children, and writes
//! the run directory:
//!
//! | file | what |
//! |---|---|
//! | `summary.json` | the object `--json` prints ([`summary::summary_json`]) |
//! | `trajectory.csv` | 100 Hz samples: time, phase, path, joints, end-effector, object, errors, clearance |
//! | `path.svg`, `errors.svg`, `latency.svg` | figures |
//! | `pursuitd.log`, `sim-plant.log` | the children's stdout and stderr |
//! | `plant.log` | with `--plant CMD`: the plant command's stdout and stderr |
//!
//! `--plant 'CMD ARGS'` runs any plant command in place of sim-plant's arm half:
//! sim-plant then runs with `--no-arm` (the scene only), the command runs through
//! `sh -c` with `{prefix}` replaced by the prefix (or `--prefix P` appended when it
//! has no `{prefix}`), and the daemon takes its arm from the plant's description.
//! | `stats/` | the daemon's histogram files (its `--stats-dir`) |
//! | `run.mcap`, `record.log` | every message of the run, for Foxglove and `pursuit replay` (not with `--no-record`; [`observers`]) |

pub mod dir;
pub mod figures;
pub mod observers;
pub mod progress;
pub mod record;
pub mod summary;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use pursuit_core::arm::ArmModel;
use pursuit_core::scenario::builtin;
use pursuit_interface::cleanup::last_one_out;
use pursuit_interface::daemon_to_client::{STATUS_PLANT_CONNECTED, STATUS_SCENE_CONNECTED};
use pursuit_interface::scene_to_client::{EVAL_GRASPED, TRUTH_SCENARIO_FINISHED};
use pursuit_interface::{
    DEFAULT_PREFIX, DaemonStatus, GroundTruth, Phase, SUMMARY_FILE, ServiceNames, Topic,
};

use self::progress::Progress;
use self::record::Recorder;
use self::summary::{End, Outcome};
use crate::children::{
    self, CHILD_DURATION_MARGIN_S, Child, DAEMON_BIN, PLANT_BIN, StopReport, child_args,
};
use crate::link::{Link, fmt_secs};
use crate::operations::status::{STATUS_TIMEOUT, phase_name, scene_time_s};
use crate::scenarios;
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::config::{DAEMON_MAX_RATE_HZ, DAEMON_MIN_RATE_HZ};

/// Without a fresh status for this long, the run fails.
pub const STATUS_SILENCE: Duration = Duration::from_secs(2);
/// Before starting its own daemon, how long `run` listens for a status already
/// published under the prefix (the daemon publishes at 10 Hz, and a late subscriber
/// gets the last sample at once).
pub const RUNNING_DAEMON_WAIT: Duration = Duration::from_millis(150);
/// After the end, how long `run` waits for one more status, so the latencies cover
/// the whole run (the daemon publishes every 100 ms and on every change).
pub const FINAL_STATUS_WAIT: Duration = Duration::from_millis(250);
/// When the scene reports the grasp first, how long `run` goes on (recording) for
/// the daemon's own `grasped` status: the daemon judges on its estimates and can be
/// a few hundred ms later than the scene's truth, and a run that stopped at once
/// left no `grasped` status in its recording (`tests/replay_grasp.rs`, a CI run on
/// 546b84a).
pub const DAEMON_GRASP_WAIT: Duration = Duration::from_secs(1);
/// Loop period of the run (sampling is at 100 Hz).
pub const LOOP_PERIOD: Duration = Duration::from_millis(3);

/// `pursuit run` arguments.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Built-in scenario name or scenario file.
    #[arg(long, value_name = "NAME|FILE", default_value = scenarios::DEFAULT)]
    pub scenario: String,
    /// Run length, s of scene time (default: the scenario's duration_s).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Control rate of the daemon, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 1000.0)]
    pub rate: f64,
    /// Print one JSON object (the summary) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Run directory (default runs/<scenario>-<UTC timestamp>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Use the pursuitd and sim-plant already running under the prefix; start and stop nothing.
    #[arg(long)]
    pub attach: bool,
    /// Service prefix.
    #[arg(long, value_name = "P", default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// How long to wait for the daemon to report plant and scene connected, s.
    #[arg(long, value_name = "S", default_value_t = 15.0)]
    pub connect_timeout: f64,
    /// How long each child may take to exit after SIGINT before SIGKILL, s.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub stop_timeout: f64,
    /// Override a scenario key by its dotted path (`planner.prediction=false`), for
    /// both processes; parsed as TOML and validated like the file; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Do not record the run into `run.mcap` (`pursuit record`).
    #[arg(long)]
    pub no_record: bool,
    /// Serve the 3D scene live to the Foxglove app during the run (`pursuit view`).
    #[arg(long)]
    pub view: bool,
    /// Port of `--view`.
    #[arg(long, value_name = "PORT", default_value_t = pursuit_record::live::DEFAULT_PORT)]
    pub view_port: u16,
    /// Run this plant command in place of sim-plant's arm half (sim-plant keeps the
    /// scene), e.g. `--plant '.venv-plant/bin/python plants/python/plant.py'`. Run by
    /// `sh -c`; `{prefix}` is replaced by the prefix, else `--prefix P` is appended.
    #[arg(long, value_name = "CMD ARGS", conflicts_with = "attach")]
    pub plant: Option<String>,
}

/// The shell command line of `--plant CMD` under `prefix`: `{prefix}` replaced, or
/// `--prefix P` appended. `exec` so the plant itself receives the stop signal.
pub fn plant_command(cmd: &str, prefix: &str) -> Result<String> {
    let cmd = cmd.trim();
    anyhow::ensure!(!cmd.is_empty(), "--plant: the command is empty");
    let line = if cmd.contains("{prefix}") {
        cmd.replace("{prefix}", prefix)
    } else {
        format!("{cmd} --prefix {prefix}")
    };
    Ok(format!("exec {line}"))
}

fn seconds(name: &str, v: f64) -> Result<Duration> {
    anyhow::ensure!(
        v.is_finite() && v > 0.0 && v < 1e6,
        "{name} {v}: must be a positive number of seconds"
    );
    Ok(Duration::from_secs_f64(v))
}

/// The `--scenario` value for the children: a built-in name as is, a file as an
/// absolute path.
fn scenario_arg(s: &str) -> String {
    if builtin::text(s).is_some() {
        return s.to_string();
    }
    std::fs::canonicalize(s).map_or_else(|_| s.to_string(), |p| p.display().to_string())
}

fn tails(children: &[Child]) -> String {
    children
        .iter()
        .map(Child::tail_report)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Fails when a child has exited, quoting its log.
fn check_children(children: &mut [Child]) -> Result<()> {
    for i in 0..children.len() {
        if let Some(status) = children[i].exited()? {
            anyhow::bail!(
                "{} (pid {}) exited unexpectedly ({status})\n{}",
                children[i].name(),
                children[i].pid(),
                tails(children)
            );
        }
    }
    Ok(())
}

/// Waits until the daemon reports both plant and scene connected.
fn wait_connected(
    link: &mut Link,
    children: &mut [Child],
    timeout: Duration,
    interrupted: &AtomicBool,
) -> Result<()> {
    let start = Instant::now();
    loop {
        link.poll()?;
        if let Some(s) = &link.status {
            let f = s.message.flags;
            if f & STATUS_PLANT_CONNECTED != 0 && f & STATUS_SCENE_CONNECTED != 0 {
                return Ok(());
            }
        }
        check_children(children)?;
        anyhow::ensure!(
            !interrupted.load(Ordering::SeqCst),
            "interrupted while waiting for the daemon to connect"
        );
        if start.elapsed() >= timeout {
            let state = match &link.status {
                Some(s) => {
                    let f = s.message.flags;
                    format!(
                        "last status: phase {}, plant connected {}, scene connected {}",
                        phase_name(s.message.phase),
                        f & STATUS_PLANT_CONNECTED != 0,
                        f & STATUS_SCENE_CONNECTED != 0
                    )
                }
                None => format!("no status on service {}", link.service(Topic::Status)),
            };
            let hint = if children.is_empty() {
                String::new()
            } else {
                format!("\n{}", tails(children))
            };
            anyhow::bail!(
                "pursuitd and sim-plant did not connect within {} s ({state}){hint}",
                fmt_secs(timeout)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Follows the run from the connection to its end; samples the trajectory and shows
/// the progress line. Returns why it ended and when the peers connected.
fn follow(
    link: &mut Link,
    kids: &mut [Child],
    rec: &mut Recorder,
    progress: &mut Progress,
    attach: bool,
    duration_s: f64,
    interrupted: &AtomicBool,
) -> Result<(End, Instant)> {
    let connected = Instant::now();
    let wall_cap = Duration::from_secs_f64(duration_s + CHILD_DURATION_MARGIN_S / 2.0);
    let mut truth_grasp_at: Option<Instant> = None;
    let end = loop {
        let fresh = link.poll()?;
        let now = monotonic_ns();
        let status = link.status.as_ref().map(|s| &s.message);
        let truth = link.truth.as_ref().map(|t| &t.message);
        let joints = link.joints.as_ref().map(|j| &j.message);
        let wall_s = connected.elapsed().as_secs_f64();
        let scene_s =
            truth.map(|t| now.saturating_sub(t.evaluation.scenario_start_ns) as f64 / 1e9);
        let t_s = scene_s.unwrap_or(wall_s);
        if fresh.joints || fresh.truth {
            rec.record(t_s, status, truth, joints, false);
        }
        progress.update(|| progress::line(t_s, status, truth));
        let grasped = truth.is_some_and(|t| t.evaluation.flags & EVAL_GRASPED != 0)
            || (truth.is_none() && status.is_some_and(|s| s.phase == Phase::Grasped as u32));
        // Elapsed for the duration: scene time when this run started the scene.
        let elapsed_s = if attach { wall_s } else { t_s };
        if grasped {
            let daemon_grasped = status.is_some_and(|s| s.phase == Phase::Grasped as u32);
            let since = *truth_grasp_at.get_or_insert_with(Instant::now);
            if daemon_grasped || since.elapsed() >= DAEMON_GRASP_WAIT {
                break End::Grasped;
            }
        }
        // The scene flags itself finished at the grasp too: that is a grasp, and
        // the wait for the daemon's own `grasped` above goes on.
        if !grasped && truth.is_some_and(|t| t.flags & TRUTH_SCENARIO_FINISHED != 0) {
            break End::ScenarioFinished;
        }
        if interrupted.load(Ordering::SeqCst) {
            break End::Interrupted;
        }
        if elapsed_s >= duration_s || connected.elapsed() >= wall_cap {
            break End::Duration;
        }
        check_children(kids)?;
        if let Some(s) = &link.status
            && now.saturating_sub(s.at_ns) > STATUS_SILENCE.as_nanos() as u64
        {
            anyhow::bail!(
                "pursuitd status on {} silent for {} s{}",
                link.service(Topic::Status),
                fmt_secs(STATUS_SILENCE),
                if kids.is_empty() {
                    String::new()
                } else {
                    format!("\n{}", tails(kids))
                }
            );
        }
        std::thread::sleep(LOOP_PERIOD);
    };
    Ok((end, connected))
}

/// What a run is, checked before anything starts.
struct Plan {
    scenario: pursuit_core::scenario::Scenario,
    duration_s: f64,
    connect_timeout: Duration,
    stop_timeout: Duration,
    arm: ArmModel,
    /// `pursuitd` and `sim-plant` to start; `None` with `--attach`.
    bins: Option<(PathBuf, PathBuf)>,
    run_dir: PathBuf,
    stats_dir: PathBuf,
}

impl Plan {
    /// Checks the arguments, finds the binaries, creates the run directory.
    fn new(args: &RunArgs) -> Result<Self> {
        // Checked here, before anything starts; the children get the same overrides.
        let overrides = scenarios::parse_overrides(&args.set)?;
        let scenario = scenarios::load(&args.scenario, &overrides)?;
        scenarios::warn(&scenario);
        let duration_s = args.duration.unwrap_or(scenario.duration_s);
        seconds("--duration", duration_s)?;
        // The daemon's own range, checked here so that nothing starts for a rate
        // the daemon would refuse.
        anyhow::ensure!(
            args.rate.is_finite() && (DAEMON_MIN_RATE_HZ..=DAEMON_MAX_RATE_HZ).contains(&args.rate),
            "--rate {} Hz is outside {DAEMON_MIN_RATE_HZ}..={DAEMON_MAX_RATE_HZ} Hz (the daemon's control rate)",
            args.rate
        );
        let connect_timeout = seconds("--connect-timeout", args.connect_timeout)?;
        let stop_timeout = seconds("--stop-timeout", args.stop_timeout)?;
        if let Some(cmd) = &args.plant {
            plant_command(cmd, &args.prefix)?;
        }
        let arm = ArmModel::new(&scenario.arm.lengths_mm)
            .with_context(|| format!("scenario {}: arm.lengths_mm", scenario.name))?;
        let bins = if args.attach {
            None
        } else {
            Some((children::find(DAEMON_BIN)?, children::find(PLANT_BIN)?))
        };
        let run_dir = args
            .out
            .clone()
            .unwrap_or_else(|| dir::default_run_dir(&scenario.name));
        std::fs::create_dir_all(&run_dir)
            .with_context(|| format!("cannot create the run directory {}", run_dir.display()))?;
        let run_dir = std::path::absolute(&run_dir).unwrap_or(run_dir);
        Ok(Self {
            stats_dir: run_dir.join("stats"),
            scenario,
            duration_s,
            connect_timeout,
            stop_timeout,
            arm,
            bins,
            run_dir,
        })
    }
}

/// The observers of a run (`pursuit record` into `run.mcap`, `pursuit view`).
fn start_observers(args: &RunArgs, plan: &Plan) -> Result<observers::Observers> {
    observers::Observers::start(
        &args.prefix,
        &scenario_arg(&args.scenario),
        &plan.run_dir,
        !args.no_record,
        args.view.then_some(args.view_port),
    )
}

/// Starts `pursuitd` and `sim-plant` under the prefix, or (`--attach`) waits for the
/// running daemon's status; returns the children started and the observers (started
/// before the children, so the recording holds the run from its first message).
fn start_or_attach(
    args: &RunArgs,
    plan: &Plan,
    link: &mut Link,
    progress: &mut Progress,
) -> Result<(Vec<Child>, observers::Observers)> {
    let Some((daemon, plant)) = &plan.bins else {
        link.wait_status(STATUS_TIMEOUT).map_err(|e| {
            e.context(format!(
                "--attach: nothing to attach to under prefix {p} (start pursuitd and sim-plant with --prefix {p}, or run without --attach)",
                p = args.prefix
            ))
        })?;
        return Ok((Vec::new(), start_observers(args, plan)?));
    };
    std::thread::sleep(RUNNING_DAEMON_WAIT);
    link.poll()?;
    if let Some(s) = &link.status {
        anyhow::bail!(
            "a pursuitd (pid {}) already publishes on {}: use --attach, `pursuit stop --prefix {}`, or another --prefix",
            s.message.pid,
            link.service(Topic::Status),
            args.prefix
        );
    }
    let observers = start_observers(args, plan)?;
    // The daemon writes its histograms here on exit.
    std::fs::create_dir_all(&plan.stats_dir)
        .with_context(|| format!("cannot create {}", plan.stats_dir.display()))?;
    let (mut da, mut pa) = child_args(
        &args.prefix,
        &scenario_arg(&args.scenario),
        args.rate,
        &plan.stats_dir,
        plan.duration_s,
    );
    for kv in &args.set {
        for a in [&mut da, &mut pa] {
            a.push("--set".into());
            a.push(kv.clone());
        }
    }
    let mut kids = vec![Child::spawn(
        daemon,
        &da,
        &plan.run_dir.join("pursuitd.log"),
    )?];
    let Some(cmd) = &args.plant else {
        kids.push(Child::spawn(
            plant,
            &pa,
            &plan.run_dir.join("sim-plant.log"),
        )?);
        progress.note(&format!(
            "started {} (pid {}) and {} (pid {}), prefix {}, logs in {}",
            DAEMON_BIN,
            kids[0].pid(),
            PLANT_BIN,
            kids[1].pid(),
            args.prefix,
            plan.run_dir.display()
        ));
        return Ok((kids, observers));
    };
    // The scene from sim-plant, the arm from the plant command.
    let scene_args: Vec<String> = pa.into_iter().chain(["--no-arm".to_string()]).collect();
    let line = plant_command(cmd, &args.prefix)?;
    let sh = std::path::Path::new("/bin/sh");
    let started =
        Child::spawn(plant, &scene_args, &plan.run_dir.join("sim-plant.log")).and_then(|scene| {
            kids.push(scene);
            Child::spawn(
                sh,
                &["-c".into(), line.clone()],
                &plan.run_dir.join("plant.log"),
            )
        });
    match started {
        Ok(p) => kids.push(p),
        Err(e) => {
            for k in &mut kids {
                let _ = k.stop(plan.stop_timeout);
            }
            return Err(e.context(format!("--plant {cmd:?}")));
        }
    }
    progress.note(&format!(
        "started {} (pid {}), {} --no-arm (pid {}) and the plant `{}` (pid {}), prefix {}, logs in {}",
        DAEMON_BIN,
        kids[0].pid(),
        PLANT_BIN,
        kids[1].pid(),
        line.trim_start_matches("exec "),
        kids[2].pid(),
        args.prefix,
        plan.run_dir.display()
    ));
    Ok((kids, observers))
}

/// The last status and ground truth of a run, and where it ended.
struct Finale {
    status: Option<DaemonStatus>,
    truth: Option<GroundTruth>,
    plant_pid: Option<u32>,
}

/// Shows the last progress line, waits up to [`FINAL_STATUS_WAIT`] for one more
/// status (so the latencies cover the whole run) and records the last sample.
fn finale(
    link: &mut Link,
    rec: &mut Recorder,
    progress: &mut Progress,
    elapsed_s: f64,
) -> Result<Finale> {
    progress.update_now(|| {
        let t = link
            .truth
            .as_ref()
            .map_or(elapsed_s, |t| scene_time_s(&t.message));
        progress::line(
            t,
            link.status.as_ref().map(|s| &s.message),
            link.truth.as_ref().map(|t| &t.message),
        )
    });
    progress.finish();
    let wait_from = Instant::now();
    while wait_from.elapsed() < FINAL_STATUS_WAIT {
        if link.poll()?.status {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = link.status.map(|s| s.message);
    let truth = link.truth.map(|t| t.message);
    let final_t = truth.as_ref().map_or(elapsed_s, scene_time_s);
    rec.record(
        final_t,
        status.as_ref(),
        truth.as_ref(),
        link.joints.as_ref().map(|j| &j.message),
        true,
    );
    let plant_pid = link
        .joints
        .as_ref()
        .map(|j| j.message.header.source_id)
        .or(truth.as_ref().map(|t| t.header.source_id));
    Ok(Finale {
        status,
        truth,
        plant_pid,
    })
}

/// Stops the children (daemon first), reporting a SIGKILL as a warning.
fn stop_children(
    kids: &mut [Child],
    timeout: Duration,
    progress: &mut Progress,
) -> Result<Vec<StopReport>> {
    let mut stops = Vec::new();
    for kid in kids {
        let r = kid.stop(timeout)?;
        if r.how == children::StopHow::Sigkill {
            progress.note(&format!("warning: {}", r.describe()));
        }
        stops.push(r);
    }
    Ok(stops)
}

/// Writes `trajectory.csv` and the figures; returns the run directory's files.
fn write_records(
    plan: &Plan,
    args: &RunArgs,
    rec: &Recorder,
    status: Option<&DaemonStatus>,
) -> Result<Vec<String>> {
    let title = format!(
        "{} ({})",
        plan.scenario.name,
        if args.attach {
            "attached"
        } else {
            "pursuit run"
        }
    );
    let dir = &plan.run_dir;
    rec.write_csv(&dir.join("trajectory.csv"))?;
    figures::path_figure(
        dir,
        rec,
        &format!("{title}: the arm's path among the obstacles"),
    )?;
    figures::errors_figure(dir, rec, &format!("{title}: errors and clearance"))?;
    if let Some(s) = status {
        figures::latency_figure(dir, s, &format!("{title}: latency percentiles"))?;
    }
    let mut files = dir::list_files(dir)?;
    if !files.iter().any(|f| f == "summary.json") {
        files.push("summary.json".into());
        files.sort();
    }
    Ok(files)
}

/// Reclaims and removes the prefix's shared memory when this client was the last
/// user (the policy every process shares); says so only when something was left.
fn tidy(iceoryx2: &iceoryx2::prelude::Config, names: &ServiceNames, progress: &mut Progress) {
    let t = last_one_out(iceoryx2, names);
    if t.error.is_some() {
        progress.note(&format!(
            "warning: shared memory of prefix {}: {t}",
            names.prefix()
        ));
    }
}

/// Runs `pursuit run`.
pub fn execute(args: &RunArgs) -> Result<()> {
    let plan = Plan::new(args)?;
    let interrupted = Arc::new(AtomicBool::new(false));
    let flag = interrupted.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
        .context("cannot install the Ctrl-C handler")?;

    let mut link = Link::open(&args.prefix, "pursuit-run", true)?;
    let (iceoryx2, names) = (link.config().clone(), link.names().clone());
    let mut progress = Progress::new(true);
    let (mut kids, mut observers) = start_or_attach(args, &plan, &mut link, &mut progress)?;
    for line in observers.describe() {
        progress.note(&line);
    }
    // Off the CPU the daemon's control thread takes by default (sim-plant's
    // `rt.process_cpus = "auto"` rule), now that the children have started with the
    // full set: recording and drawing here must not cool that CPU's caches.
    // Best effort: a refused pin only leaves the client where it was.
    let _ = pursuit_rt::cpus::pin_peer_process(&pursuit_rt::config::CpuChoice::Auto);
    let mut rec = Recorder::new(plan.arm, plan.duration_s);
    let followed = wait_connected(&mut link, &mut kids, plan.connect_timeout, &interrupted)
        .and_then(|()| {
            follow(
                &mut link,
                &mut kids,
                &mut rec,
                &mut progress,
                args.attach,
                plan.duration_s,
                &interrupted,
            )
        });
    let (end, connected) = match followed {
        Ok(x) => x,
        Err(e) => {
            progress.finish();
            let stops: Vec<String> = kids
                .iter_mut()
                .filter_map(|k| k.stop(plan.stop_timeout).ok())
                .map(|r| r.describe())
                .collect();
            let _ = observers.stop(plan.stop_timeout);
            drop(link);
            tidy(&iceoryx2, &names, &mut progress);
            if stops.is_empty() {
                return Err(e);
            }
            anyhow::bail!("{e:#}\n{}", stops.join("\n"));
        }
    };
    let elapsed_s = connected.elapsed().as_secs_f64();
    let last = finale(&mut link, &mut rec, &mut progress, elapsed_s)?;
    drop(link);
    let stops = stop_children(&mut kids, plan.stop_timeout, &mut progress)?;
    let observer_stops = observers.stop(plan.stop_timeout);
    tidy(&iceoryx2, &names, &mut progress);
    let files = write_records(&plan, args, &rec, last.status.as_ref())?;
    // The daemon's own summary (its final histograms), quoted beside ours as it
    // wrote it.
    let daemon_summary = std::fs::read_to_string(plan.stats_dir.join(SUMMARY_FILE))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let outcome = Outcome {
        scenario: plan.scenario.name.clone(),
        run_dir: plan.run_dir.clone(),
        stats_dir: (!args.attach).then_some(plan.stats_dir.clone()),
        attached: args.attach,
        end,
        duration_s: plan.duration_s,
        elapsed_s,
        requested_rate_hz: args.rate,
        daemon_pid: kids
            .first()
            .map(Child::pid)
            .or(last.status.as_ref().map(|s| s.pid)),
        plant_pid: kids
            .get(if args.plant.is_some() { 2 } else { 1 })
            .map(Child::pid)
            .or(last.plant_pid),
        status: last.status,
        truth: last.truth,
        stops,
        files,
        daemon_summary,
    };
    let mut v = summary::summary_json(&outcome);
    if let Some(r) = observers.recording_json() {
        v["recording"] = r;
    }
    if let Some(port) = observers.view_port() {
        v["view"] = serde_json::json!({ "port": port });
    }
    if !observer_stops.is_empty() {
        v["observer_stops"] = observer_stops.iter().map(summary::stop_json).collect();
    }
    let path = plan.run_dir.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v)? + "\n")
        .with_context(|| format!("cannot write {}", path.display()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", summary::summary_text(&outcome, &v));
        for r in &observer_stops {
            println!("{}", r.describe());
        }
        if let Some(r) = v.get("recording") {
            println!(
                "recording: {} ({} scene updates, lost {})",
                plan.run_dir.join(observers::RECORDING_FILE).display(),
                r["scene_updates"],
                r["lost"]
            );
        }
    }
    anyhow::ensure!(
        end != End::Interrupted,
        "interrupted (Ctrl-C); the results so far are in {}",
        plan.run_dir.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn children_get_prefix_scenario_rate_stats_dir_and_a_longer_duration() {
        let (d, p) = child_args("pfx", "fig12", 500.0, Path::new("/r/stats"), 12.0);
        assert_eq!(
            d.join(" "),
            "--prefix pfx --scenario fig12 --rate 500 --stats-dir /r/stats --duration 22"
        );
        assert_eq!(p.join(" "), "--prefix pfx --scenario fig12 --duration 22");
        assert_eq!(scenario_arg("fig12"), "fig12");
        let here = std::env::current_dir().expect("cwd");
        assert_eq!(
            scenario_arg("Cargo.toml"),
            here.join("Cargo.toml")
                .canonicalize()
                .expect("exists")
                .display()
                .to_string()
        );
    }
}
