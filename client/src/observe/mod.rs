//! `pursuit record`, `pursuit view`, `pursuit replay`: the command-line side of the
//! `pursuit-record` crate (issue 13). Each runs as its own process, pinned off the
//! daemon's control CPU before it opens anything ([`off_control_cpu`]), so its
//! threads (the SDK server's too) never run there.

pub mod record;
pub mod replay;
pub mod view;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use iceoryx2::prelude::Config;
use pursuit_core::arm::ArmModel;
use pursuit_interface::{ServiceNames, iceoryx2_config};

use crate::link::iceoryx2_config_file;
use crate::scenarios;

/// Pins this process off the CPU the daemon's control thread takes by default (the
/// rule sim-plant and `pursuit run` follow); returns a note for the log. Best effort:
/// a refused pin leaves the process where it was, and says so.
pub fn off_control_cpu() -> String {
    match pursuit_rt::cpus::pin_peer_process(&pursuit_rt::config::CpuChoice::Auto) {
        Ok(Some(cpus)) => format!("pinned to CPUs {cpus:?} (off the control CPU)"),
        Ok(None) => "not pinned (a single CPU)".to_owned(),
        Err(e) => format!("not pinned: {e}"),
    }
}

/// Service names and the iceoryx2 config of `prefix` (the `config/iceoryx2.toml`
/// lookup every client uses).
pub fn ipc(prefix: &str) -> Result<(ServiceNames, Config)> {
    let names = ServiceNames::new(prefix).context("--prefix")?;
    let file = iceoryx2_config_file();
    let config = iceoryx2_config(&names, file.as_deref())?;
    Ok((names, config))
}

/// The arm of a scenario (its link lengths draw the scene).
pub fn arm_of(scenario: &str) -> Result<ArmModel> {
    let s = scenarios::load(scenario, &[])?;
    ArmModel::new(&s.arm.lengths_mm).with_context(|| format!("scenario {}: arm.lengths_mm", s.name))
}

/// After this process dropped its nodes: when no other node uses the prefix, removes
/// the prefix's last files from `/dev/shm` (iceoryx2's global management segment), as
/// the daemon and the plant do on exit; an observer is often the last to go. A
/// failure is only a note.
pub fn tidy(config: &Config, names: &ServiceNames) {
    let t = pursuit_interface::cleanup::last_one_out(config, names);
    if t.error.is_some() {
        eprintln!(
            "pursuit: note: could not remove the shared memory of prefix {}: {t}",
            names.prefix()
        );
    }
}

/// A flag set by Ctrl-C (SIGINT) and SIGTERM.
pub fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, Ordering::SeqCst))
        .context("cannot install the Ctrl-C handler")?;
    Ok(stop)
}

/// A `--duration` in seconds, checked.
pub fn duration(v: Option<f64>) -> Result<Option<std::time::Duration>> {
    v.map(|s| {
        anyhow::ensure!(
            s.is_finite() && s > 0.0 && s < 1e7,
            "--duration {s}: must be a positive number of seconds"
        );
        Ok(std::time::Duration::from_secs_f64(s))
    })
    .transpose()
}
