//! The echo peer of the `ipc` section: `pursuit bench-peer --transport T --prefix P
//! [--port N] [--cpu C]` (hidden). It opens its end of transport `T` under prefix
//! `P` and answers every ping at once, until the bench says stop (or nothing
//! arrives for [`IDLE_EXIT`]), then exits dropping its ports.
//!
//! It runs like a real-time plant that knows the command rate: `SCHED_FIFO`
//! [`PEER_FIFO_PRIORITY`] (below the sender's 80), pinned to `--cpu` when given,
//! timer slack 1 ns, each where permitted. After answering a ping it sleeps (absolute
//! deadline) until [`LEAD_NS`] before the next ping is due (one period after this
//! one arrived), then spins on a non-blocking receive for at most [`SPIN_BUDGET_NS`]
//! before sleeping [`RETRY_NS`] and spinning again. So it spins about 40 % of the
//! time at real-time priority, never long enough for the kernel's RT throttling,
//! and a busy machine's `SCHED_OTHER` load cannot preempt it while it waits.

use std::time::Duration;

use anyhow::{Context, Result, bail};
use pursuit_interface::ServiceNames;
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::rt::RtConfig;
use pursuit_rt::timing::sleep_until;

use super::link::{self, Echoer, Polled, Transport};

/// The peer exits after this long without a ping.
pub const IDLE_EXIT: Duration = Duration::from_secs(15);
/// The peer's `SCHED_FIFO` priority.
pub const PEER_FIFO_PRIORITY: i32 = 70;
/// Ping period the peer expects, ns (the bench's 1 kHz).
pub const PERIOD_NS: u64 = 1_000_000;
/// The peer starts spinning this long before the next ping is due, ns.
pub const LEAD_NS: u64 = 400_000;
/// Longest spin before a short sleep, ns.
pub const SPIN_BUDGET_NS: u64 = 800_000;
/// The short sleep between spins when no ping came, ns.
pub const RETRY_NS: u64 = 100_000;

/// Arguments of `pursuit bench-peer`.
#[derive(Debug, Clone, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct PeerArgs {
    /// Which transport to answer on.
    #[arg(long, value_enum)]
    pub transport: Transport,
    /// Service prefix (iceoryx2) or socket name prefix (Unix socket).
    #[arg(long)]
    pub prefix: String,
    /// The bench's UDP port on 127.0.0.1 (UDP only).
    #[arg(long)]
    pub port: Option<u16>,
    /// The CPU to pin to.
    #[arg(long)]
    pub cpu: Option<usize>,
}

/// Runs the peer until stopped.
pub fn execute(args: &PeerArgs) -> Result<()> {
    // Where refused, it runs on without (the sender's report shows the machine's).
    let _ = pursuit_rt::rt::apply(&RtConfig {
        mlock: false,
        fifo_priority: Some(PEER_FIFO_PRIORITY),
        cpus: args.cpu.map(|c| vec![c]),
        timer_slack_ns: Some(1),
    });
    let names =
        ServiceNames::new(&args.prefix).with_context(|| format!("prefix {}", args.prefix))?;
    match args.transport {
        Transport::Iceoryx2 => serve(link::IceEchoer::new(&names)?),
        Transport::Floor => serve(link::FloorLink::new(&names, false)?),
        Transport::Uds => serve(link::uds_peer(&args.prefix)?),
        Transport::Udp => serve(link::udp_peer(args.port)?),
    }
}

fn serve<E: Echoer>(mut e: E) -> Result<()> {
    let idle = IDLE_EXIT.as_nanos() as u64;
    let mut last = monotonic_ns();
    loop {
        // Spin until a ping comes or the budget is spent.
        let spin_start = monotonic_ns();
        loop {
            match e.poll_echo()? {
                Polled::Stop => return Ok(()),
                Polled::Echoed => {
                    last = monotonic_ns();
                    break;
                }
                Polled::Nothing => std::hint::spin_loop(),
            }
            let now = monotonic_ns();
            if now - last > idle {
                bail!("no ping for {IDLE_EXIT:?}");
            }
            if now - spin_start > SPIN_BUDGET_NS {
                let _ = sleep_until(now + RETRY_NS);
                break;
            }
        }
        if last >= spin_start {
            // Answered: sleep until shortly before the next ping is due.
            let _ = sleep_until(last + PERIOD_NS - LEAD_NS);
        }
    }
}
