//! Where the threads run: a CPU for the control thread alone, the rest for
//! everything else, and a keep-awake spinner that stops the control CPU from idling.
//!
//! Why (measured with `pursuit run --json` on the 2-vCPU KVM guest the README
//! names, with a per-stage timing probe in the tick): with no pinning the tick's
//! compute p99 was 22-32 us over six runs, with a p50 of 3-4 us. Every stage of the slow ticks was about four times slower, not one
//! stage: the CPU came back cold. Two causes, both fixed here:
//! - the other threads (planner, status, the plant's arm and scene threads, the
//!   client) ran on the control thread's CPU between ticks and evicted its caches:
//!   [`Layout::auto`] keeps the last allowed CPU for the control thread and pins the
//!   rest of the process (and `sim-plant`, by the same rule) to the others;
//! - an idle vCPU halts, and the hypervisor runs other work on the physical core
//!   until the next timer interrupt: [`KeepAwake`] runs a `SCHED_IDLE` spinner
//!   pinned to the control CPU, so that CPU never halts (what `idle=poll` does for
//!   one CPU). `SCHED_IDLE` runs only when nothing else wants the CPU, so it never
//!   delays the control thread or any normal thread; it costs that CPU's idle time
//!   (power, and on a VM the host's CPU time).
//!
//! Pinned and kept awake, three runs gave tick p99 10.0-16.5 us and wake-up p99
//! 34-52 us (unpinned: 113-172 us). `/dev/cpu_dma_latency = 0` (cyclictest's
//! trick) gave the same tick figures but keeps *every* CPU polling and tripled the
//! missed deadlines there, so it is not used.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

use crate::config::{CpuChoice, RtSettings};
use crate::rt::{self, RtConfig, RtError};

/// The CPUs of one process's threads: its real-time thread and all the others.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Layout {
    /// CPUs of the real-time thread (the daemon's control thread); `None`: not pinned.
    pub rt_thread: Option<Vec<usize>>,
    /// CPUs of every other thread of the process; `None`: not pinned.
    pub others: Option<Vec<usize>>,
}

impl Layout {
    /// The automatic layout on the CPUs `allowed` to the process: with two or more,
    /// the last one for the real-time thread and the rest for the others; with one,
    /// no pinning.
    pub fn auto(allowed: &[usize]) -> Self {
        match allowed.split_last() {
            Some((last, rest)) if !rest.is_empty() => Self {
                rt_thread: Some(vec![*last]),
                others: Some(rest.to_vec()),
            },
            _ => Self::default(),
        }
    }

    /// Resolves the daemon's two settings on `allowed`: `Auto` for the control
    /// thread takes [`Layout::auto`]'s choice; `Auto` for the others takes the
    /// allowed CPUs the control thread does not use (none left: not pinned).
    pub fn daemon(control: &CpuChoice, others: &CpuChoice, allowed: &[usize]) -> Self {
        let rt_thread = match control {
            CpuChoice::Auto => Self::auto(allowed).rt_thread,
            CpuChoice::None => None,
            CpuChoice::List(l) => Some(l.clone()),
        };
        let others = match others {
            CpuChoice::Auto => rt_thread.as_ref().and_then(|reserved| {
                let rest: Vec<usize> = allowed
                    .iter()
                    .copied()
                    .filter(|c| !reserved.contains(c))
                    .collect();
                (!rest.is_empty()).then_some(rest)
            }),
            CpuChoice::None => None,
            CpuChoice::List(l) => Some(l.clone()),
        };
        Self { rt_thread, others }
    }

    /// Resolves a peer process's setting (sim-plant, the `pursuit` client) on
    /// `allowed`: `Auto` keeps off the CPU
    /// that [`Layout::auto`] gives the daemon's control thread.
    pub fn peer_process(process: &CpuChoice, allowed: &[usize]) -> Option<Vec<usize>> {
        match process {
            CpuChoice::Auto => Self::auto(allowed).others,
            CpuChoice::None => None,
            CpuChoice::List(l) => Some(l.clone()),
        }
    }
}

/// Which side of the CPU layout a process is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The daemon: its control thread takes the reserved CPU ([`Layout::daemon`]).
    Owner,
    /// A plant or the client: keeps off the reserved CPU ([`Layout::peer_process`]);
    /// its own real-time thread is pinned only to an explicit list (`"auto"` leaves
    /// it on the process's CPUs).
    Peer,
}

impl Layout {
    /// Resolves a process's `[rt] cpus` (its real-time thread) and `process_cpus`
    /// (every other thread) on `allowed`, for its `role`.
    pub fn resolve(
        role: Role,
        rt_thread: &CpuChoice,
        others: &CpuChoice,
        allowed: &[usize],
    ) -> Self {
        match role {
            Role::Owner => Self::daemon(rt_thread, others, allowed),
            Role::Peer => Self {
                rt_thread: match rt_thread {
                    CpuChoice::List(l) => Some(l.clone()),
                    CpuChoice::Auto | CpuChoice::None => None,
                },
                others: Self::peer_process(others, allowed),
            },
        }
    }
}

/// The CPUs the calling thread may use now (empty if that cannot be read: then
/// `auto` pins nothing).
pub fn allowed_cpus() -> Vec<usize> {
    rt::current_affinity().unwrap_or_default()
}

/// Pins the calling thread (and so every thread and child it spawns afterwards) to
/// the CPUs `choice` gives a peer process ([`Layout::peer_process`] on [`allowed_cpus`]); returns them, or
/// `None` when that means no pinning.
pub fn pin_peer_process(choice: &CpuChoice) -> Result<Option<Vec<usize>>, RtError> {
    match Layout::peer_process(choice, &allowed_cpus()) {
        Some(cpus) => rt::pin_to_cpus(&cpus).map(|()| Some(cpus)),
        None => Ok(None),
    }
}

/// A process's CPU layout in force: set up once at start-up, on the main thread,
/// before any other thread is spawned (threads inherit their creator's affinity).
#[derive(Debug)]
pub struct ProcessLayout {
    /// The resolved layout.
    pub layout: Layout,
    /// The keep-awake spinner, while it runs (stopped on drop).
    pub keep_awake: Option<KeepAwake>,
}

impl ProcessLayout {
    /// Resolves `rt_thread` and `others` (`[rt] cpus`, `process_cpus`) for `role`
    /// on the CPUs this thread may use, pins the calling thread (so every thread it
    /// spawns afterwards) to the others' CPUs, and starts the keep-awake spinner on
    /// the real-time thread's CPUs when `keep_awake` and they are pinned. Logs what
    /// it did; a refused step is logged as a warning and the process runs on without
    /// it.
    pub fn start(role: Role, rt_thread: &CpuChoice, others: &CpuChoice, keep_awake: bool) -> Self {
        let layout = Layout::resolve(role, rt_thread, others, &allowed_cpus());
        if let Some(cpus) = &layout.others {
            match rt::pin_to_cpus(cpus) {
                Ok(()) => tracing::info!(
                    "threads other than the real-time thread pinned to CPUs {cpus:?} (rt.process_cpus)"
                ),
                Err(e) => tracing::warn!("rt.process_cpus: {e}; the other threads run unpinned"),
            }
        }
        let keep_awake = match (&layout.rt_thread, keep_awake) {
            (Some(cpus), true) => match KeepAwake::start(cpus) {
                Ok(k) => {
                    tracing::info!("keep-awake: SCHED_IDLE spinner on CPUs {cpus:?}");
                    Some(k)
                }
                Err(e) => {
                    tracing::warn!(
                        "rt.keep_awake: {e}; the real-time CPU may idle between periods"
                    );
                    None
                }
            },
            (None, true) => {
                tracing::info!("keep-awake off: the real-time thread is not pinned");
                None
            }
            (_, false) => None,
        };
        Self { layout, keep_awake }
    }

    /// Starts the layout of `settings` (see [`ProcessLayout::start`]).
    pub fn of(role: Role, settings: &RtSettings) -> Self {
        Self::start(
            role,
            &settings.cpus,
            &settings.process_cpus,
            settings.keep_awake,
        )
    }

    /// `thread` (what the real-time thread passes to [`rt::apply`]) pinned to the
    /// layout's real-time CPUs.
    pub fn pin(&self, thread: &RtConfig) -> RtConfig {
        RtConfig {
            cpus: self.layout.rt_thread.clone(),
            ..thread.clone()
        }
    }
}

/// A `SCHED_IDLE` thread spinning on the given CPUs so they never halt; stopped and
/// joined on drop.
#[derive(Debug)]
pub struct KeepAwake {
    cpus: Vec<usize>,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl KeepAwake {
    /// Starts the spinner pinned to `cpus` under `SCHED_IDLE`. Fails (and leaves no
    /// thread behind) if either step is refused or the thread cannot be spawned.
    pub fn start(cpus: &[usize]) -> Result<Self, KeepAwakeError> {
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = std::sync::mpsc::channel();
        let (s, c) = (stop.clone(), cpus.to_vec());
        let handle = std::thread::Builder::new()
            .name("keep-awake".into())
            .spawn(move || {
                let setup = rt::pin_to_cpus(&c).and_then(|()| rt::set_idle());
                let ok = setup.is_ok();
                let _ = tx.send(setup);
                if ok {
                    while !s.load(Ordering::Relaxed) {
                        std::hint::spin_loop();
                    }
                }
            })
            .map_err(|e| KeepAwakeError::Spawn(e.to_string()))?;
        let setup = rx
            .recv()
            .map_err(|_| KeepAwakeError::Spawn("the thread died during set-up".into()))?;
        let me = Self {
            cpus: cpus.to_vec(),
            stop,
            handle: Some(handle),
        };
        setup.map(|()| me).map_err(KeepAwakeError::Setup)
    }

    /// The CPUs kept awake.
    pub fn cpus(&self) -> &[usize] {
        &self.cpus
    }
}

impl Drop for KeepAwake {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// Why [`KeepAwake::start`] failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeepAwakeError {
    /// The thread could not be spawned.
    #[error("keep-awake thread not started: {0}")]
    Spawn(String),
    /// Pinning or `SCHED_IDLE` was refused.
    #[error("keep-awake thread refused: {0}")]
    Setup(RtError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_keeps_the_last_cpu_for_the_rt_thread() {
        assert_eq!(
            Layout::auto(&[0, 1]),
            Layout {
                rt_thread: Some(vec![1]),
                others: Some(vec![0])
            }
        );
        assert_eq!(
            Layout::auto(&[2, 3, 5]),
            Layout {
                rt_thread: Some(vec![5]),
                others: Some(vec![2, 3])
            }
        );
        assert_eq!(Layout::auto(&[4]), Layout::default());
        assert_eq!(Layout::auto(&[]), Layout::default());
    }

    #[test]
    fn daemon_others_auto_is_the_complement_of_the_control_cpus() {
        let l = Layout::daemon(&CpuChoice::List(vec![0]), &CpuChoice::Auto, &[0, 1, 2]);
        assert_eq!(l.rt_thread, Some(vec![0]));
        assert_eq!(l.others, Some(vec![1, 2]));
        // Nothing left: the others are not pinned.
        let l = Layout::daemon(&CpuChoice::List(vec![0]), &CpuChoice::Auto, &[0]);
        assert_eq!(l.others, None);
        // Control not pinned: neither are the others under auto.
        let l = Layout::daemon(&CpuChoice::None, &CpuChoice::Auto, &[0, 1]);
        assert_eq!(l, Layout::default());
        let l = Layout::daemon(&CpuChoice::None, &CpuChoice::List(vec![1]), &[0, 1]);
        assert_eq!(l.others, Some(vec![1]));
    }

    #[test]
    fn resolve_gives_the_owner_the_last_cpu_and_keeps_peers_off_it() {
        let auto = CpuChoice::Auto;
        assert_eq!(
            Layout::resolve(Role::Owner, &auto, &auto, &[0, 1]),
            Layout::daemon(&auto, &auto, &[0, 1])
        );
        let peer = Layout::resolve(Role::Peer, &auto, &auto, &[0, 1, 2]);
        assert_eq!(peer.others, Some(vec![0, 1]));
        assert_eq!(peer.rt_thread, None, "auto: the process's CPUs");
        let listed = Layout::resolve(Role::Peer, &CpuChoice::List(vec![1]), &auto, &[0, 1, 2]);
        assert_eq!(listed.rt_thread, Some(vec![1]));
    }

    #[test]
    fn the_plant_keeps_off_the_control_cpu() {
        assert_eq!(
            Layout::peer_process(&CpuChoice::Auto, &[0, 1]),
            Some(vec![0])
        );
        assert_eq!(Layout::peer_process(&CpuChoice::Auto, &[0]), None);
        assert_eq!(Layout::peer_process(&CpuChoice::None, &[0, 1]), None);
    }

    #[test]
    fn keep_awake_runs_idle_on_its_cpu_and_stops_on_drop() {
        let allowed = allowed_cpus();
        let cpu = *allowed.last().expect("a CPU");
        let k = KeepAwake::start(&[cpu]).expect("SCHED_IDLE and pinning to an allowed CPU");
        assert_eq!(k.cpus(), &[cpu]);
        let t0 = std::time::Instant::now();
        drop(k);
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(2),
            "joined promptly"
        );
        let e = KeepAwake::start(&[]).expect_err("empty set");
        assert_eq!(e, KeepAwakeError::Setup(RtError::EmptyCpuSet));
    }
}
