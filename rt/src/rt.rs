//! Real-time setup where permitted (docs/architecture.md, "daemon"): locking memory,
//! `SCHED_FIFO` for the calling thread, pinning the calling thread to CPUs, and a
//! small timer slack for the calling thread (a `SCHED_OTHER` thread's deadline sleeps
//! are otherwise up to 50 us late by design; `SCHED_FIFO` threads get no slack). Each step
//! is optional, each reports whether it worked and the OS error when refused; the
//! daemon runs on without what was refused and shows the [`RtReport`] in its status.
//!
//! Order matters: threads inherit policy and affinity from the thread that spawns
//! them, so spawn the planner and stats threads *before* calling [`set_fifo`] /
//! [`pin_to_cpus`] on the control thread (or call [`set_normal`] in them).
//!
//! Never busy-poll at real-time priority: on a 2-core machine the kernel's RT
//! throttling (`sched_rt_runtime_us`) then stalls the whole thread.
//!
//! `unsafe` is denied workspace-wide; the two scheduler calls nix does not wrap
//! (`pthread_setschedparam`, `pthread_getschedparam`) are the only exceptions, each in
//! a one-line block with its SAFETY argument.

use std::fmt;

use nix::errno::Errno;
use nix::sched::{CpuSet, sched_getaffinity, sched_setaffinity};
use nix::sys::mman::{MlockAllFlags, mlockall, munlockall};
use nix::sys::prctl;
use nix::unistd::Pid;

/// Lowest `SCHED_FIFO` priority on Linux.
pub const FIFO_MIN_PRIORITY: i32 = 1;
/// Highest `SCHED_FIFO` priority on Linux.
pub const FIFO_MAX_PRIORITY: i32 = 99;

/// A real-time setup step that failed or was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RtError {
    /// `mlockall` refused (typically `EPERM` without `CAP_IPC_LOCK`, or `ENOMEM` over
    /// `RLIMIT_MEMLOCK`).
    #[error("mlockall(MCL_CURRENT|MCL_FUTURE) refused: {0}")]
    Mlock(Errno),
    /// `munlockall` failed.
    #[error("munlockall failed: {0}")]
    Munlock(Errno),
    /// The priority is outside [`FIFO_MIN_PRIORITY`]..=[`FIFO_MAX_PRIORITY`].
    #[error("SCHED_FIFO priority {priority} is outside {FIFO_MIN_PRIORITY}..={FIFO_MAX_PRIORITY}")]
    PriorityOutOfRange {
        /// The rejected priority.
        priority: i32,
    },
    /// `pthread_setschedparam` refused (typically `EPERM`: no `CAP_SYS_NICE`,
    /// `RLIMIT_RTPRIO` too low, or no RT bandwidth in this cgroup).
    #[error("setting scheduling policy {policy} priority {priority} refused: {errno}")]
    SetScheduler {
        /// The requested policy.
        policy: SchedPolicy,
        /// The requested priority.
        priority: i32,
        /// The OS error.
        errno: Errno,
    },
    /// `pthread_getschedparam` failed.
    #[error("reading the scheduling policy failed: {0}")]
    GetScheduler(Errno),
    /// An empty CPU list was given for pinning.
    #[error("CPU pinning requested with an empty CPU list")]
    EmptyCpuSet,
    /// A CPU number beyond what a CPU set can hold.
    #[error("CPU {cpu} is beyond the CPU set size {limit}")]
    CpuOutOfRange {
        /// The rejected CPU number.
        cpu: usize,
        /// Size of a CPU set (CPUs 0..limit).
        limit: usize,
    },
    /// `sched_setaffinity` refused (`EINVAL`: none of the CPUs is online or allowed
    /// in this cpuset cgroup; `EPERM`).
    #[error("pinning to CPUs {cpus:?} refused: {errno}")]
    Pin {
        /// The requested CPUs.
        cpus: Vec<usize>,
        /// The OS error.
        errno: Errno,
    },
    /// `sched_getaffinity` failed.
    #[error("reading the CPU affinity failed: {0}")]
    GetAffinity(Errno),
    /// A timer slack of 0 (which the kernel reads as "reset to the default").
    #[error("timer slack must be at least 1 ns, got {ns}")]
    ZeroTimerSlack {
        /// The rejected slack, ns.
        ns: u64,
    },
    /// `prctl(PR_SET_TIMERSLACK)` / `PR_GET_TIMERSLACK` failed.
    #[error("timer slack {ns} ns refused: {errno}")]
    TimerSlack {
        /// The requested slack, ns (0 for a read).
        ns: u64,
        /// The OS error.
        errno: Errno,
    },
}

/// A scheduling policy of a thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SchedPolicy {
    /// `SCHED_OTHER`, the normal time-sharing policy.
    Other,
    /// `SCHED_FIFO`, real-time first-in first-out.
    Fifo,
    /// `SCHED_RR`, real-time round robin.
    RoundRobin,
    /// `SCHED_BATCH`.
    Batch,
    /// `SCHED_IDLE`.
    Idle,
    /// Anything else, raw value.
    Unknown(i32),
}

impl SchedPolicy {
    fn from_raw(p: i32) -> Self {
        match p & !libc::SCHED_RESET_ON_FORK {
            libc::SCHED_OTHER => Self::Other,
            libc::SCHED_FIFO => Self::Fifo,
            libc::SCHED_RR => Self::RoundRobin,
            libc::SCHED_BATCH => Self::Batch,
            libc::SCHED_IDLE => Self::Idle,
            other => Self::Unknown(other),
        }
    }

    fn raw(self) -> i32 {
        match self {
            Self::Other => libc::SCHED_OTHER,
            Self::Fifo => libc::SCHED_FIFO,
            Self::RoundRobin => libc::SCHED_RR,
            Self::Batch => libc::SCHED_BATCH,
            Self::Idle => libc::SCHED_IDLE,
            Self::Unknown(p) => p,
        }
    }
}

impl fmt::Display for SchedPolicy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Other => f.write_str("SCHED_OTHER"),
            Self::Fifo => f.write_str("SCHED_FIFO"),
            Self::RoundRobin => f.write_str("SCHED_RR"),
            Self::Batch => f.write_str("SCHED_BATCH"),
            Self::Idle => f.write_str("SCHED_IDLE"),
            Self::Unknown(p) => write!(f, "policy {p}"),
        }
    }
}

/// Locks all current and future pages of the process in RAM
/// (`mlockall(MCL_CURRENT | MCL_FUTURE)`), so no page fault stalls a tick.
pub fn lock_memory() -> Result<(), RtError> {
    mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE).map_err(RtError::Mlock)
}

/// Undoes [`lock_memory`] (`munlockall`).
pub fn unlock_memory() -> Result<(), RtError> {
    munlockall().map_err(RtError::Munlock)
}

fn set_scheduler(policy: SchedPolicy, priority: i32) -> Result<(), RtError> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `pthread_self()` is always a valid handle for the calling thread, and
    // `param` is an initialised `sched_param` that lives across the call; the function
    // only reads it and keeps no pointer to it.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), policy.raw(), &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(RtError::SetScheduler {
            policy,
            priority,
            errno: Errno::from_raw(rc),
        })
    }
}

/// Puts the calling thread under `SCHED_FIFO` at `priority`
/// ([`FIFO_MIN_PRIORITY`]..=[`FIFO_MAX_PRIORITY`]).
pub fn set_fifo(priority: i32) -> Result<(), RtError> {
    if !(FIFO_MIN_PRIORITY..=FIFO_MAX_PRIORITY).contains(&priority) {
        return Err(RtError::PriorityOutOfRange { priority });
    }
    set_scheduler(SchedPolicy::Fifo, priority)
}

/// Puts the calling thread back under `SCHED_OTHER` (priority 0).
pub fn set_normal() -> Result<(), RtError> {
    set_scheduler(SchedPolicy::Other, 0)
}

/// Puts the calling thread under `SCHED_IDLE`: it runs only when nothing else on its
/// CPU wants to (used by [`crate::cpus::KeepAwake`]).
pub fn set_idle() -> Result<(), RtError> {
    set_scheduler(SchedPolicy::Idle, 0)
}

/// The calling thread's scheduling policy and priority.
pub fn current_scheduler() -> Result<(SchedPolicy, i32), RtError> {
    let mut policy: libc::c_int = 0;
    let mut param = libc::sched_param { sched_priority: 0 };
    // SAFETY: `pthread_self()` is a valid handle for the calling thread; both out
    // pointers refer to live, initialised locals that the call only writes during
    // the call.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::pthread_getschedparam(libc::pthread_self(), &mut policy, &mut param) };
    if rc == 0 {
        Ok((SchedPolicy::from_raw(policy), param.sched_priority))
    } else {
        Err(RtError::GetScheduler(Errno::from_raw(rc)))
    }
}

/// Pins the calling thread to `cpus` (`sched_setaffinity` on the calling thread).
pub fn pin_to_cpus(cpus: &[usize]) -> Result<(), RtError> {
    if cpus.is_empty() {
        return Err(RtError::EmptyCpuSet);
    }
    let mut set = CpuSet::new();
    for &cpu in cpus {
        set.set(cpu).map_err(|_| RtError::CpuOutOfRange {
            cpu,
            limit: CpuSet::count(),
        })?;
    }
    // Pid 0: the calling thread.
    sched_setaffinity(Pid::from_raw(0), &set).map_err(|errno| RtError::Pin {
        cpus: cpus.to_vec(),
        errno,
    })
}

/// The CPUs the calling thread may run on.
pub fn current_affinity() -> Result<Vec<usize>, RtError> {
    let set = sched_getaffinity(Pid::from_raw(0)).map_err(RtError::GetAffinity)?;
    Ok((0..CpuSet::count())
        .filter(|&c| set.is_set(c).unwrap_or(false))
        .collect())
}

/// Sets the calling thread's timer slack (`prctl(PR_SET_TIMERSLACK)`), ns >= 1.
pub fn set_timer_slack_ns(ns: u64) -> Result<(), RtError> {
    if ns == 0 {
        return Err(RtError::ZeroTimerSlack { ns });
    }
    let arg = libc::c_ulong::try_from(ns).unwrap_or(libc::c_ulong::MAX);
    prctl::set_timerslack(arg).map_err(|errno| RtError::TimerSlack { ns, errno })
}

/// The calling thread's timer slack, ns.
pub fn current_timer_slack_ns() -> Result<u64, RtError> {
    prctl::get_timerslack()
        .map(|v| u64::try_from(v).unwrap_or(0))
        .map_err(|errno| RtError::TimerSlack { ns: 0, errno })
}

/// Which real-time steps to try.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtConfig {
    /// Lock all memory (`mlockall`). Typical: true.
    pub mlock: bool,
    /// `SCHED_FIFO` priority for the control thread, 1..=99; `None` keeps
    /// `SCHED_OTHER`. Typical: `Some(80)` (below the kernel's own 99 threads).
    pub fifo_priority: Option<i32>,
    /// CPUs to pin the control thread to; `None` leaves the affinity alone. Typical
    /// on 2 cores: `None` (pinning pays off with an isolated CPU).
    pub cpus: Option<Vec<usize>>,
    /// Timer slack for the control thread, ns (>= 1); `None` leaves the default
    /// (50 us for `SCHED_OTHER`). Typical: `Some(1)`; matters when FIFO is refused.
    pub timer_slack_ns: Option<u64>,
}

impl Default for RtConfig {
    fn default() -> Self {
        Self {
            mlock: true,
            fifo_priority: Some(80),
            cpus: None,
            timer_slack_ns: Some(1),
        }
    }
}

/// What [`apply`] achieved: one flag per step (true = in effect) and the error of
/// every requested step that did not work.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtReport {
    /// What was requested.
    pub requested: RtConfig,
    /// `SCHED_FIFO` in effect for the calling thread.
    pub fifo: bool,
    /// Memory locked.
    pub mlock: bool,
    /// Calling thread pinned to the requested CPUs.
    pub pinned: bool,
    /// Requested timer slack in effect for the calling thread.
    pub slack: bool,
    /// Errors of the requested steps that failed, in the order tried.
    pub errors: Vec<RtError>,
}

impl RtReport {
    /// True when every requested step worked.
    pub fn all_ok(&self) -> bool {
        self.errors.is_empty()
    }
}

impl fmt::Display for RtReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let step = |requested: bool, ok: bool| match (requested, ok) {
            (false, _) => "off",
            (true, true) => "ok",
            (true, false) => "refused",
        };
        write!(f, "mlock {}", step(self.requested.mlock, self.mlock))?;
        match self.requested.fifo_priority {
            Some(p) => write!(f, ", SCHED_FIFO {p} {}", step(true, self.fifo))?,
            None => write!(f, ", SCHED_FIFO off")?,
        }
        match &self.requested.cpus {
            Some(c) => write!(f, ", pin {c:?} {}", step(true, self.pinned))?,
            None => write!(f, ", pin off")?,
        }
        match self.requested.timer_slack_ns {
            Some(ns) => write!(f, ", timer slack {ns} ns {}", step(true, self.slack))?,
            None => write!(f, ", timer slack default")?,
        }
        for e in &self.errors {
            write!(f, "; {e}")?;
        }
        Ok(())
    }
}

/// Applies `cfg` to the process (mlock) and the calling thread (pinning, slack,
/// FIFO), in the order mlock, pin, slack, FIFO; never fails, never panics: refusals land in the report.
pub fn apply(cfg: &RtConfig) -> RtReport {
    let mut report = RtReport {
        requested: cfg.clone(),
        fifo: false,
        mlock: false,
        pinned: false,
        slack: false,
        errors: Vec::new(),
    };
    if cfg.mlock {
        match lock_memory() {
            Ok(()) => report.mlock = true,
            Err(e) => report.errors.push(e),
        }
    }
    if let Some(cpus) = &cfg.cpus {
        match pin_to_cpus(cpus) {
            Ok(()) => report.pinned = true,
            Err(e) => report.errors.push(e),
        }
    }
    if let Some(ns) = cfg.timer_slack_ns {
        match set_timer_slack_ns(ns) {
            Ok(()) => report.slack = true,
            Err(e) => report.errors.push(e),
        }
    }
    if let Some(p) = cfg.fifo_priority {
        match set_fifo(p) {
            Ok(()) => report.fifo = true,
            Err(e) => report.errors.push(e),
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `f` on a fresh thread so policy and affinity changes die with it.
    fn on_fresh_thread<R: Send + 'static>(f: impl FnOnce() -> R + Send + 'static) -> R {
        std::thread::spawn(f).join().expect("test thread panicked")
    }

    #[test]
    fn fifo_works_or_is_refused_with_an_os_error() {
        on_fresh_thread(|| {
            let (before, _) = current_scheduler().expect("read policy");
            assert_eq!(before, SchedPolicy::Other);
            match set_fifo(10) {
                Ok(()) => {
                    assert_eq!(current_scheduler().expect("read"), (SchedPolicy::Fifo, 10));
                    set_normal().expect("back to SCHED_OTHER");
                    assert_eq!(current_scheduler().expect("read").0, SchedPolicy::Other);
                }
                Err(RtError::SetScheduler {
                    policy,
                    priority,
                    errno,
                }) => {
                    assert_eq!((policy, priority), (SchedPolicy::Fifo, 10));
                    assert!(matches!(errno, Errno::EPERM | Errno::EINVAL), "{errno}");
                    assert_eq!(current_scheduler().expect("read").0, SchedPolicy::Other);
                }
                Err(e) => panic!("unexpected error kind: {e}"),
            }
        });
    }

    #[test]
    fn fifo_priority_is_range_checked_before_the_os() {
        for p in [0, 100, -1] {
            assert_eq!(
                set_fifo(p),
                Err(RtError::PriorityOutOfRange { priority: p })
            );
        }
        assert!(set_fifo(0).expect_err("0").to_string().contains('0'));
    }

    #[test]
    fn pinning_works_or_is_refused_and_bad_sets_are_rejected() {
        on_fresh_thread(|| {
            let allowed = current_affinity().expect("read affinity");
            assert!(!allowed.is_empty());
            let one = [allowed[0]];
            match pin_to_cpus(&one) {
                Ok(()) => assert_eq!(current_affinity().expect("read"), one.to_vec()),
                Err(RtError::Pin { cpus, errno }) => {
                    assert_eq!(cpus, one.to_vec());
                    assert!(!errno.desc().is_empty());
                }
                Err(e) => panic!("unexpected error kind: {e}"),
            }
            assert_eq!(pin_to_cpus(&[]), Err(RtError::EmptyCpuSet));
            let limit = CpuSet::count();
            assert_eq!(
                pin_to_cpus(&[limit + 3]),
                Err(RtError::CpuOutOfRange {
                    cpu: limit + 3,
                    limit
                })
            );
            // A CPU that fits in the set but does not exist: the kernel says EINVAL.
            let absent = limit - 1;
            if !allowed.contains(&absent) {
                let e = pin_to_cpus(&[absent]).expect_err("absent CPU");
                assert_eq!(
                    e,
                    RtError::Pin {
                        cpus: vec![absent],
                        errno: Errno::EINVAL
                    }
                );
            }
        });
    }

    #[test]
    fn timer_slack_is_set_per_thread() {
        on_fresh_thread(|| {
            match set_timer_slack_ns(1) {
                Ok(()) => assert_eq!(current_timer_slack_ns().expect("read"), 1),
                Err(e) => assert!(matches!(e, RtError::TimerSlack { ns: 1, .. }), "{e}"),
            }
            set_timer_slack_ns(12_345).expect("any thread may raise its own slack");
            assert_eq!(current_timer_slack_ns().expect("read"), 12_345);
        });
        assert_eq!(
            set_timer_slack_ns(0),
            Err(RtError::ZeroTimerSlack { ns: 0 })
        );
    }

    #[test]
    fn mlock_works_or_is_refused() {
        match lock_memory() {
            Ok(()) => unlock_memory().expect("munlockall after mlockall"),
            Err(RtError::Mlock(errno)) => {
                assert!(
                    matches!(errno, Errno::EPERM | Errno::ENOMEM | Errno::EAGAIN),
                    "{errno}"
                )
            }
            Err(e) => panic!("unexpected error kind: {e}"),
        }
    }

    #[test]
    fn apply_reports_each_step_and_never_panics() {
        let cfg = RtConfig {
            mlock: false,
            fifo_priority: Some(5),
            cpus: Some(vec![CpuSet::count() + 1]),
            timer_slack_ns: Some(0),
        };
        let report = on_fresh_thread(move || apply(&cfg));
        assert!(!report.mlock, "mlock was not requested");
        assert!(!report.pinned, "impossible CPU cannot be pinned");
        assert!(
            report
                .errors
                .iter()
                .any(|e| matches!(e, RtError::CpuOutOfRange { .. }))
        );
        // FIFO either worked or its refusal is in the list.
        let fifo_err = report
            .errors
            .iter()
            .any(|e| matches!(e, RtError::SetScheduler { .. }));
        assert_ne!(report.fifo, fifo_err);
        let text = report.to_string();
        assert!(
            text.contains("mlock off") && text.contains("refused"),
            "{text}"
        );

        let none = RtConfig {
            mlock: false,
            fifo_priority: None,
            cpus: None,
            timer_slack_ns: None,
        };
        let r = apply(&none);
        assert!(r.all_ok() && !r.fifo && !r.mlock && !r.pinned && !r.slack);
    }
}
