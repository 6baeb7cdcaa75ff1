//! [`run_process`]: a plant as a whole process, for a plant's `main`: the CPU layout
//! (off the daemon's control CPU), a SIGINT/SIGTERM handler, the [`PlantLoop`] on
//! the calling thread until a signal or the duration, then the last-one-out
//! clean-up of the prefix's shared memory.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use pursuit_interface::cleanup::{Tidy, last_one_out};
use pursuit_interface::{DEFAULT_PREFIX, PrefixError, ServiceNames, iceoryx2_config};
use pursuit_rt::config::RtSettings;
use pursuit_rt::cpus::{ProcessLayout, Role};

use crate::guard::{DEFAULT_WATCHDOG_MS, GuardParams, Guarded};
use crate::plant::Plant;
use crate::serve::{LoopConfig, PlantError, PlantLoop, PlantReport};

/// How a plant process runs; [`Options::default`] is the documented plant (prefix
/// `pursuit`, 1 kHz, 10 ms watchdog, the plant's `[rt]` defaults).
#[derive(Debug, Clone)]
pub struct Options {
    /// Service prefix shared with the daemon.
    pub prefix: String,
    /// iceoryx2 config file; `None`: iceoryx2's defaults (its `global.prefix` is
    /// `{prefix}_` either way).
    pub iceoryx2_config: Option<PathBuf>,
    /// iceoryx2 node name.
    pub node_name: String,
    /// Joint-state rate, Hz.
    pub rate_hz: f64,
    /// Command watchdog, ms.
    pub watchdog_ms: f64,
    /// Real-time setup (`[rt]`).
    pub rt: RtSettings,
    /// Stop after this long; `None`: at SIGINT/SIGTERM.
    pub duration: Option<Duration>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            prefix: DEFAULT_PREFIX.to_owned(),
            iceoryx2_config: None,
            node_name: "plant".to_owned(),
            rate_hz: 1000.0,
            watchdog_ms: DEFAULT_WATCHDOG_MS,
            rt: RtSettings::plant(),
            duration: None,
        }
    }
}

/// Why a plant process could not run.
#[derive(Debug, thiserror::Error)]
pub enum ProcessError {
    /// The prefix was refused.
    #[error("{0}")]
    Prefix(PrefixError),
    /// The iceoryx2 config file could not be loaded.
    #[error("{0}")]
    Config(pursuit_interface::InterfaceError),
    /// The signal handler could not be installed.
    #[error("installing the SIGINT/SIGTERM handler: {0}")]
    Signal(String),
    /// The loop could not start.
    #[error("{0}")]
    Loop(PlantError),
}

/// What a plant process did.
#[derive(Debug, Clone)]
pub struct ProcessReport {
    /// The loop.
    pub plant: PlantReport,
    /// The shared-memory clean-up at exit.
    pub tidy: Tidy,
}

/// Runs `plant` as this process's plant (see the module docs); logs the start, the
/// real-time setup and the end.
pub fn run_process<P: Plant>(plant: P, o: &Options) -> Result<ProcessReport, ProcessError> {
    let names = ServiceNames::new(&o.prefix).map_err(ProcessError::Prefix)?;
    let iceoryx2 =
        iceoryx2_config(&names, o.iceoryx2_config.as_deref()).map_err(ProcessError::Config)?;
    // Before any thread (the signal handler's too): they inherit it.
    let layout = ProcessLayout::of(Role::Peer, &o.rt);
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .map_err(|e| ProcessError::Signal(e.to_string()))?;
    if let Some(d) = o.duration {
        let flag = stop.clone();
        let until = Instant::now() + d;
        std::thread::spawn(move || {
            while Instant::now() < until && !flag.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(5));
            }
            flag.store(true, Ordering::Relaxed);
        });
    }
    let joints = plant.limits().joint_count;
    let guarded = Guarded::new(plant, GuardParams::new(o.watchdog_ms, 0.0, o.rate_hz));
    let config = LoopConfig {
        iceoryx2: iceoryx2.clone(),
        names: names.clone(),
        node_name: o.node_name.clone(),
        rate_hz: o.rate_hz,
        rt: layout.pin(&o.rt.thread_config(None)),
    };
    let report = PlantLoop::new(guarded, config).run(&stop, |rt| {
        tracing::info!(
            "{} pid {} prefix {:?}: {joints} joints at {} Hz, watchdog {} ms; rt: {rt}",
            o.node_name,
            std::process::id(),
            o.prefix,
            o.rate_hz,
            o.watchdog_ms
        );
    });
    drop(layout);
    let tidy = last_one_out(&iceoryx2, &names);
    let plant = report.map_err(ProcessError::Loop)?;
    let c = &plant.counters;
    tracing::info!(
        "{} stopped after {} states, {} missed deadlines, commands {} accepted / {} refused, {} watchdog holds; shared memory: {tidy}",
        o.node_name,
        plant.states,
        plant.missed_deadlines,
        c.accepted,
        c.refused,
        c.watchdog_holds
    );
    Ok(ProcessReport { plant, tidy })
}
