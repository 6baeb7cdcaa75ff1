//! `pursuit record`'s loop: every [`POLL_PERIOD`], drain every service into the file;
//! every 1 / [`SCENE_RATE_HZ`] s, draw the scene; on every observation (or ground
//! truth), write the errors object.
//!
//! It runs in its own process, off the daemon's control CPU (the caller pins it), and
//! touches the control thread only through iceoryx2: one more subscriber on each
//! service, i.e. one more queue the daemon's publisher pushes an offset into per
//! command. Its subscribers buffer what the services allow ([`Tap`]), so a poll
//! every 5 ms, or a stall of a few hundred milliseconds (a chunk being compressed,
//! the machine busy), loses nothing; whatever is lost anyway is counted per channel
//! and written into the file's [`LOSSES_METADATA`](crate::writer::LOSSES_METADATA).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::prelude::{Config, ipc};
use pursuit_core::arm::ArmModel;
use pursuit_interface::{
    ControlRequest, DaemonStatus, GroundTruth, InterfaceError, JointCommand, JointState, Message,
    Observation, PlantDescription, ServiceNames, Topic, open_node,
};
use pursuit_rt::clock::{monotonic_ns, unix_ns};

use crate::derive::{Derived, SCENE_RATE_HZ};
use crate::schema::Wire;
use crate::tap::Tap;
use crate::writer::{ChannelCounts, Recording, WriteError};

/// How often the services are drained.
pub const POLL_PERIOD: Duration = Duration::from_millis(5);

/// What to record.
#[derive(Debug, Clone)]
pub struct RecordPlan {
    /// The file (replaced if it exists; the caller decides whether it may be).
    pub out: PathBuf,
    /// Stop after this long (else on the stop flag only).
    pub duration: Option<Duration>,
    /// The arm's link lengths, for the scene.
    pub arm: ArmModel,
    /// Where the arm came from (scenario name or file), for the metadata.
    pub arm_source: String,
}

/// A failure of the recorder.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// Shared memory could not be set up or read.
    #[error(transparent)]
    Interface(#[from] InterfaceError),
    /// The file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// Progress, reported about every [`PROGRESS_EVERY`] and once at the end.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Since the recorder subscribed, s.
    pub elapsed_s: f64,
    /// Per service: counts so far.
    pub channels: Vec<(Topic, ChannelCounts)>,
    /// Scene updates written.
    pub scenes: u64,
    /// Errors objects written.
    pub errors: u64,
    /// Joint states not drawn because their joint count differs from the arm's.
    pub joint_count_mismatches: u64,
}

impl Progress {
    /// Messages of every service.
    pub fn received(&self) -> u64 {
        self.channels.iter().map(|(_, c)| c.received).sum()
    }

    /// Samples lost on every service.
    pub fn lost(&self) -> u64 {
        self.channels.iter().map(|(_, c)| c.lost).sum()
    }
}

/// How often [`record`] reports progress.
pub const PROGRESS_EVERY: Duration = Duration::from_secs(5);

/// The seven taps.
struct Taps {
    joint_state: Tap<JointState>,
    joint_command: Tap<JointCommand>,
    observation: Tap<Observation>,
    ground_truth: Tap<GroundTruth>,
    status: Tap<DaemonStatus>,
    control: Tap<ControlRequest>,
    plant_description: Tap<PlantDescription>,
}

fn counts<T: Message>(t: &Tap<T>) -> (Topic, ChannelCounts) {
    (
        T::TOPIC,
        ChannelCounts {
            received: t.losses.received,
            lost: t.losses.lost,
            out_of_order: t.losses.out_of_order,
            buffer: t.buffer,
            wanted: t.wanted,
        },
    )
}

impl Taps {
    fn counts(&self) -> Vec<(Topic, ChannelCounts)> {
        vec![
            counts(&self.joint_state),
            counts(&self.joint_command),
            counts(&self.observation),
            counts(&self.ground_truth),
            counts(&self.status),
            counts(&self.control),
            counts(&self.plant_description),
        ]
    }
}

/// The state one poll works on.
struct Sink<'a> {
    file: &'a mut Recording,
    scratch: &'a mut Vec<u8>,
    derived: &'a mut Derived,
    errors_written: u64,
    unix_ns: u64,
    mono_ns: u64,
    failed: Option<WriteError>,
}

impl Sink<'_> {
    fn write<T: Message + Wire>(&mut self, m: &T) {
        if self.failed.is_some() {
            return;
        }
        self.scratch.clear();
        m.put(self.scratch);
        let h = m.header();
        if let Err(e) =
            self.file
                .write_service(T::TOPIC, h.sequence, h.stamp_ns, self.unix_ns, self.scratch)
        {
            self.failed = Some(e);
        }
    }

    fn errors(&mut self, v: Option<serde_json::Value>) {
        if let (Some(v), None) = (v, &self.failed) {
            match self.file.write_errors(&v, self.unix_ns, self.mono_ns) {
                Ok(()) => self.errors_written += 1,
                Err(e) => self.failed = Some(e),
            }
        }
    }
}

fn drain<T: Message + Wire>(
    tap: &mut Tap<T>,
    sink: &mut Sink<'_>,
    mut derive: impl FnMut(&mut Sink<'_>, &T),
) -> Result<(), RecordError> {
    tap.drain(|m| {
        sink.write(m);
        derive(sink, m);
    })?;
    match sink.failed.take() {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}

fn poll(taps: &mut Taps, sink: &mut Sink<'_>) -> Result<(), RecordError> {
    let now = sink.mono_ns;
    drain(&mut taps.joint_state, sink, |s, m| {
        s.derived.offer_joint_state(now, m);
    })?;
    drain(&mut taps.joint_command, sink, |_, _| {})?;
    drain(&mut taps.status, sink, |s, m| {
        s.derived.offer_status(now, m)
    })?;
    drain(&mut taps.ground_truth, sink, |s, m| {
        let v = s.derived.offer_ground_truth(now, m);
        s.errors(v);
    })?;
    drain(&mut taps.observation, sink, |s, m| {
        let v = s.derived.offer_observation(now, m);
        s.errors(v);
    })?;
    drain(&mut taps.control, sink, |_, _| {})?;
    drain(&mut taps.plant_description, sink, |_, _| {})
}

/// The session metadata of a recording.
pub fn session_metadata(
    names: &ServiceNames,
    plan: &RecordPlan,
    taps: &[(Topic, ChannelCounts)],
) -> BTreeMap<String, String> {
    let mut m = BTreeMap::from([
        ("prefix".to_owned(), names.prefix().to_owned()),
        (
            "protocol_version".to_owned(),
            pursuit_interface::PROTOCOL_VERSION.to_string(),
        ),
        ("recorder_pid".to_owned(), std::process::id().to_string()),
        ("start_monotonic_ns".to_owned(), monotonic_ns().to_string()),
        ("start_unix_ns".to_owned(), unix_ns().to_string()),
        (
            "log_time".to_owned(),
            "receive time, CLOCK_REALTIME ns".to_owned(),
        ),
        (
            "publish_time".to_owned(),
            "header.stamp_ns as sent, CLOCK_MONOTONIC ns".to_owned(),
        ),
        ("arm_source".to_owned(), plan.arm_source.clone()),
        (
            "arm_lengths_mm".to_owned(),
            format!("{:?}", plan.arm.lengths()),
        ),
        (
            "poll_period_ms".to_owned(),
            POLL_PERIOD.as_millis().to_string(),
        ),
    ]);
    for (t, c) in taps {
        m.insert(format!("{}.buffer", t.suffix()), c.buffer.to_string());
    }
    m
}

/// Records until `stop` is set or the plan's duration has passed. `ready` is called
/// once every subscriber exists and the file is open (with the counts, which give
/// each buffer), `progress` every [`PROGRESS_EVERY`]; the final counts are returned
/// (also written into the file).
pub fn record(
    names: &ServiceNames,
    iceoryx2: &Config,
    plan: &RecordPlan,
    stop: &AtomicBool,
    ready: impl FnOnce(&[(Topic, ChannelCounts)]),
    mut progress: impl FnMut(&Progress),
) -> Result<Progress, RecordError> {
    let node = open_node::<ipc::Service>(iceoryx2, "pursuit-record")?;
    let mut taps = Taps {
        joint_state: Tap::open(&node, names)?,
        joint_command: Tap::open(&node, names)?,
        observation: Tap::open(&node, names)?,
        ground_truth: Tap::open(&node, names)?,
        status: Tap::open(&node, names)?,
        control: Tap::open(&node, names)?,
        plant_description: Tap::open(&node, names)?,
    };
    let mut file = Recording::create(&plan.out, session_metadata(names, plan, &taps.counts()))?;
    let mut derived = Derived::new(plan.arm);
    ready(&taps.counts());
    let start = Instant::now();
    let scene_period = Duration::from_secs_f64(1.0 / SCENE_RATE_HZ);
    let mut next_scene = start;
    let mut next_progress = start + PROGRESS_EVERY;
    let mut scenes = 0u64;
    let mut errors = 0u64;
    let mut scratch = Vec::with_capacity(2048);
    let report = |taps: &Taps, scenes, errors, d: &Derived| Progress {
        elapsed_s: start.elapsed().as_secs_f64(),
        channels: taps.counts(),
        scenes,
        errors,
        joint_count_mismatches: d.joint_count_mismatches,
    };
    loop {
        let last =
            stop.load(Ordering::SeqCst) || plan.duration.is_some_and(|d| start.elapsed() >= d);
        let mono_ns = monotonic_ns();
        let mut sink = Sink {
            file: &mut file,
            scratch: &mut scratch,
            derived: &mut derived,
            errors_written: 0,
            unix_ns: unix_ns(),
            mono_ns,
            failed: None,
        };
        poll(&mut taps, &mut sink)?;
        errors += sink.errors_written;
        let now = Instant::now();
        if now >= next_scene {
            if let Some(scene) = derived.scene(mono_ns) {
                file.write_scene(&scene, unix_ns(), mono_ns)?;
                scenes += 1;
            }
            while next_scene <= now {
                next_scene += scene_period;
            }
        }
        if now >= next_progress {
            progress(&report(&taps, scenes, errors, &derived));
            next_progress += PROGRESS_EVERY;
        }
        if last {
            break;
        }
        std::thread::sleep(POLL_PERIOD);
    }
    let done = report(&taps, scenes, errors, &derived);
    let extra = BTreeMap::from([
        ("elapsed_s".to_owned(), format!("{:.3}", done.elapsed_s)),
        ("scene_updates".to_owned(), scenes.to_string()),
        ("errors_messages".to_owned(), errors.to_string()),
        (
            "joint_count_mismatches".to_owned(),
            done.joint_count_mismatches.to_string(),
        ),
    ]);
    file.finish(&done.channels, extra)?;
    drop(taps);
    drop(node);
    Ok(done)
}
