//! `pursuit stop [--prefix P]`: asks the daemon to shut down (`ControlRequest` Stop)
//! and waits until its process is gone or its status stops updating.

use std::time::{Duration, Instant};

use anyhow::Result;
use clap::Args;
use pursuit_interface::{ControlCommand, DEFAULT_PREFIX, Topic};

use crate::link::{Link, fmt_secs};
use pursuit_rt::clock::monotonic_ns;

/// A status older than this means the daemon stopped publishing.
pub const STATUS_SILENCE: Duration = Duration::from_secs(1);
/// After the status stops, how long to wait for the process to exit, at most.
pub const EXIT_GRACE: Duration = Duration::from_secs(3);
/// How often the request is repeated while the daemon is still up.
pub const RESEND_PERIOD: Duration = Duration::from_secs(1);

/// `pursuit stop` arguments.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct StopArgs {
    /// Service prefix of the daemon to stop.
    #[arg(long, value_name = "P", default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// Give up after this many seconds.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub timeout: f64,
}

/// Whether process `pid` exists (a process of another user counts as existing).
pub fn pid_alive(pid: u32) -> bool {
    use nix::errno::Errno;
    use nix::sys::signal::kill;
    use nix::unistd::Pid;
    let Ok(raw) = i32::try_from(pid) else {
        return false;
    };
    if raw <= 0 {
        return false;
    }
    !matches!(kill(Pid::from_raw(raw), None), Err(Errno::ESRCH))
}

/// How the daemon went away.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stopped {
    /// Its process is gone.
    Exited,
    /// Its process may live on, but it no longer publishes status.
    Silent,
}

/// Runs `pursuit stop`; returns the report line.
pub fn execute(args: &StopArgs) -> Result<String> {
    anyhow::ensure!(
        args.timeout.is_finite() && args.timeout > 0.0,
        "--timeout {}: must be a positive number of seconds",
        args.timeout
    );
    let timeout = Duration::from_secs_f64(args.timeout);
    let mut link = Link::open(&args.prefix, "pursuit-stop", false)?;
    let service = link.service(Topic::Status).to_string();
    let status = link
        .wait_status(crate::operations::status::STATUS_TIMEOUT)
        .map_err(|e| e.context("nothing to stop"))?;
    let pid = status.pid;
    let start = Instant::now();
    let (how, reached) = stop_daemon(&mut link, pid, timeout)?;
    let took = fmt_secs(start.elapsed());
    let note = if reached == 0 {
        " (no daemon subscribed to the control service when the request was sent)"
    } else {
        ""
    };
    Ok(match how {
        Stopped::Exited => {
            format!("pursuitd (pid {pid}) on {service} stopped after {took} s{note}")
        }
        Stopped::Silent => format!(
            "pursuitd (pid {pid}) on {service} stopped publishing status after {took} s{note}"
        ),
    })
}

/// Sends Stop (repeated every [`RESEND_PERIOD`]) and waits until the process `pid`
/// is gone, or the status has been silent for [`STATUS_SILENCE`] and the process
/// still lives [`EXIT_GRACE`] later. Returns how it
/// ended and how many daemons the first request reached.
pub fn stop_daemon(link: &mut Link, pid: u32, timeout: Duration) -> Result<(Stopped, usize)> {
    let start = Instant::now();
    let reached = link.send_control(ControlCommand::Stop)?;
    let mut last_send = Instant::now();
    loop {
        link.poll()?;
        if !pid_alive(pid) {
            return Ok((Stopped::Exited, reached));
        }
        let silent = link.status.as_ref().is_none_or(|s| {
            monotonic_ns().saturating_sub(s.at_ns) > STATUS_SILENCE.as_nanos() as u64
        });
        if silent {
            // It stopped publishing; give the process a moment to exit (it may be
            // flushing its statistics) before settling for "silent".
            let grace = Instant::now();
            while grace.elapsed() < EXIT_GRACE && start.elapsed() < timeout {
                if !pid_alive(pid) {
                    return Ok((Stopped::Exited, reached));
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            return Ok((Stopped::Silent, reached));
        }
        if start.elapsed() >= timeout {
            anyhow::bail!(
                "pursuitd (pid {pid}) on {} still running {} s after the stop request",
                link.service(Topic::Status),
                fmt_secs(timeout)
            );
        }
        if last_send.elapsed() >= RESEND_PERIOD {
            link.send_control(ControlCommand::Stop)?;
            last_send = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn own_process_is_alive_and_an_exited_child_is_not() {
        assert!(pid_alive(std::process::id()));
        let mut child = std::process::Command::new("true")
            .spawn()
            .expect("spawn true");
        let pid = child.id();
        child.wait().expect("wait");
        assert!(!pid_alive(pid), "reaped child {pid}");
        assert!(!pid_alive(0));
        assert!(!pid_alive(u32::MAX));
    }
}
