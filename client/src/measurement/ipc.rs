//! `ipc`: command to joint-state round trip through iceoryx2 against the same
//! payload over a Unix datagram socket and over UDP on loopback, and iceoryx2's
//! bare ping-pong as the floor ([`super::link`]).
//!
//! For each transport in turn (never two at once; [`ROUNDS`] rounds of all four)
//! the bench re-executes its own
//! binary as the echo peer (`pursuit bench-peer --transport T --prefix P`, a
//! separate process at `SCHED_OTHER`), each under its own prefix
//! (`bench{pid}{transport}`), and then, on a thread with the daemon's real-time
//! settings ([`sender_rt`], applied after the peer was started so the peer does
//! not inherit them; sender and peer pinned to two different CPUs), sends at
//! 1 kHz on a [`Periodic`] and measures send to echo received.
//!
//! **Polling, the same for all four.** The peer spins on a non-blocking receive
//! from shortly before each ping is due and answers at once (see [`super::peer`]).
//! The bench, after each send, spins
//! on a non-blocking receive for up to [`SPIN_NS`], then polls every
//! [`SLEEP_POLL_NS`] (sleeping in between, so a peer sharing its CPU can run)
//! until [`GIVE_UP_NS`] after the send; an echo not back by then is counted lost.
//! Before measuring, it waits for the first echo and discards [`WARM_UP`] round
//! trips. Afterwards it sends stop, waits for the peer to exit and removes the
//! prefix's shared-memory files ([`transport::remove_shm_files`]).

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use hdrhistogram::Histogram;
use pursuit_interface::ServiceNames;
use pursuit_interface::transport;
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::rt::{self, RtConfig};
use pursuit_rt::timing::{Periodic, sleep_until};

use super::link::{self, Pinger, STOP, Transport};
use super::stats;

/// Send rate, Hz.
pub const RATE_HZ: f64 = 1000.0;
/// Spin on the receive this long after a send, ns.
pub const SPIN_NS: u64 = 200_000;
/// Then poll at this interval, ns.
pub const SLEEP_POLL_NS: u64 = 20_000;
/// Give an echo up this long after its send, ns.
pub const GIVE_UP_NS: u64 = 900_000;
/// Round trips discarded before measuring.
pub const WARM_UP: usize = 100;

/// One transport's round trips.
#[derive(Debug, Clone)]
pub struct IpcRun {
    /// The transport.
    pub transport: Transport,
    /// Round-trip times, ns.
    pub rtt: Histogram<u64>,
    /// Echoes not back within [`GIVE_UP_NS`].
    pub lost: u64,
    /// The sender's real-time settings as applied.
    pub rt: String,
}

/// Alternations of the four transports.
pub const ROUNDS: u32 = 4;

/// Runs every transport for `each` in total, one after the other, in [`ROUNDS`]
/// rounds (iceoryx2, uds, udp, floor, iceoryx2, ...) so all see the same machine.
pub fn run(each: Duration, exe: &Path) -> Result<Vec<IpcRun>> {
    let mut runs: Vec<IpcRun> = Vec::new();
    let result = (|| -> Result<()> {
        for _ in 0..ROUNDS {
            for t in Transport::ALL {
                let r = run_one(t, each / ROUNDS, exe)
                    .with_context(|| format!("ipc over {}", t.name()))?;
                match runs.iter_mut().find(|x| x.transport == t) {
                    Some(x) => {
                        x.rtt.add(&r.rtt).context("merging round trips")?;
                        x.lost += r.lost;
                    }
                    None => runs.push(r),
                }
            }
        }
        Ok(())
    })();
    let _ = rt::unlock_memory();
    result.map(|()| runs)
}

/// The sender's real-time settings: the daemon's ([`RtConfig::default`]), pinned
/// to `cpu` when given. The sender and the peer are pinned to different CPUs: a
/// `SCHED_FIFO` thread spinning for its echo would otherwise keep a peer sharing
/// its CPU off it until the spin ends (measured here unpinned: iceoryx2 p99 500 us
/// against 12 us for the same exchange on separate CPUs).
pub fn sender_rt(cpu: Option<usize>) -> RtConfig {
    RtConfig {
        cpus: cpu.map(|c| vec![c]),
        ..RtConfig::default()
    }
}

/// The CPUs for sender and peer: the first two this thread may use, if two.
pub fn cpus() -> (Option<usize>, Option<usize>) {
    match rt::current_affinity() {
        Ok(c) if c.len() >= 2 => (Some(c[0]), Some(c[1])),
        _ => (None, None),
    }
}

/// The prefix of `t` for this process.
pub fn prefix(t: Transport) -> String {
    format!("bench{}{}", std::process::id(), t.name())
}

fn run_one(t: Transport, each: Duration, exe: &Path) -> Result<IpcRun> {
    let prefix = prefix(t);
    let names = ServiceNames::new(&prefix).with_context(|| format!("prefix {prefix}"))?;
    let _ = transport::remove_shm_files(&names);
    let exe = exe.to_path_buf();
    let thread_names = names.clone();
    let result = std::thread::Builder::new()
        .name(format!("bench-ipc-{}", t.name()))
        .spawn(move || -> Result<IpcRun> {
            // Ports are !Send: everything of this transport lives on this thread.
            match t {
                Transport::Iceoryx2 => {
                    let p = link::IcePinger::new(&thread_names)?;
                    with_peer(t, &prefix, &exe, None, || Ok(p), each)
                }
                Transport::Floor => {
                    let p = link::FloorLink::new(&thread_names, true)?;
                    with_peer(t, &prefix, &exe, None, || Ok(p), each)
                }
                Transport::Uds => {
                    let s = link::uds_bench_bind(&prefix)?;
                    with_peer(t, &prefix, &exe, None, || link::uds_bench_accept(s), each)
                }
                Transport::Udp => {
                    let s = link::udp_bench_bind()?;
                    let port = s.local_addr()?.port();
                    with_peer(
                        t,
                        &prefix,
                        &exe,
                        Some(port),
                        || link::udp_bench_accept(s),
                        each,
                    )
                }
            }
        })
        .context("spawning the ipc thread")?
        .join()
        .map_err(|_| anyhow::anyhow!("the ipc thread panicked"))?;
    let _ = transport::remove_shm_files(&names);
    result
}

/// Starts the peer, connects (`connect`), measures, stops the peer.
fn with_peer<P: Pinger>(
    t: Transport,
    prefix: &str,
    exe: &Path,
    port: Option<u16>,
    connect: impl FnOnce() -> Result<P>,
    each: Duration,
) -> Result<IpcRun> {
    let mut cmd = Command::new(exe);
    cmd.args(["bench-peer", "--transport", t.name(), "--prefix", prefix]);
    if let Some(p) = port {
        cmd.args(["--port", &p.to_string()]);
    }
    let (own_cpu, peer_cpu) = cpus();
    if let Some(c) = peer_cpu {
        cmd.args(["--cpu", &c.to_string()]);
    }
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .with_context(|| format!("starting the echo peer {}", exe.display()))?;
    let mut pinger = connect();
    let measured = match &mut pinger {
        Ok(p) => {
            // After the spawn, so the peer inherits none of it.
            let report = rt::apply(&sender_rt(own_cpu)).to_string();
            let r = measure(p, each).map(|(h, lost)| (h, lost, report));
            for _ in 0..3 {
                let _ = p.send(STOP, monotonic_ns());
            }
            r
        }
        Err(e) => Err(anyhow::anyhow!("{e:#}")),
    };
    // Our end stays open until the peer is gone: it may still answer a last ping.
    let status = wait_or_kill(&mut child, Duration::from_secs(5))?;
    drop(pinger);
    let (rtt, lost, rt) = measured?;
    if !status {
        bail!("the echo peer did not exit cleanly");
    }
    Ok(IpcRun {
        transport: t,
        rtt,
        lost,
        rt,
    })
}

/// Waits up to `limit` for the child; kills it after. True for a clean exit.
fn wait_or_kill(child: &mut Child, limit: Duration) -> Result<bool> {
    let end = monotonic_ns() + limit.as_nanos() as u64;
    loop {
        if let Some(s) = child.try_wait().context("waiting for the echo peer")? {
            return Ok(s.success());
        }
        if monotonic_ns() > end {
            let _ = child.kill();
            let _ = child.wait();
            return Ok(false);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits for the echo of `seq` sent at `sent_ns`: its arrival time, if in time.
fn await_echo<P: Pinger>(p: &mut P, seq: u64, sent_ns: u64) -> Result<Option<u64>> {
    let spin_end = sent_ns + SPIN_NS;
    let give_up = sent_ns + GIVE_UP_NS;
    loop {
        if p.poll()? == Some(seq) {
            return Ok(Some(monotonic_ns()));
        }
        let now = monotonic_ns();
        if now >= give_up {
            return Ok(None);
        }
        if now < spin_end {
            std::hint::spin_loop();
        } else {
            let _ = sleep_until(now + SLEEP_POLL_NS);
        }
    }
}

/// Waits for the peer, warms up, then measures for `each`.
fn measure<P: Pinger>(p: &mut P, each: Duration) -> Result<(Histogram<u64>, u64)> {
    let mut periodic = Periodic::new(RATE_HZ).context("1 kHz periodic")?;
    let mut seq = 0u64;
    let start = monotonic_ns();
    let mut answered = 0usize;
    while answered < WARM_UP {
        periodic.wait();
        seq += 1;
        let sent = monotonic_ns();
        p.send(seq, sent)?;
        if await_echo(p, seq, sent)?.is_some() {
            answered += 1;
        } else if monotonic_ns() - start > link::HELLO_TIMEOUT.as_nanos() as u64 {
            bail!(
                "the echo peer did not answer within {:?}",
                link::HELLO_TIMEOUT
            );
        }
    }
    let mut h = stats::histogram();
    let mut lost = 0;
    let end = monotonic_ns() + each.as_nanos() as u64;
    while monotonic_ns() < end {
        periodic.wait();
        seq += 1;
        let sent = monotonic_ns();
        p.send(seq, sent)?;
        match await_echo(p, seq, sent)? {
            Some(at) => stats::record(&mut h, at - sent),
            None => lost += 1,
        }
    }
    Ok((h, lost))
}
