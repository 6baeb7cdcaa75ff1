//! The four transports of the `ipc` section, each end of each: iceoryx2 with the
//! contract's `JointCommand`/`JointState` ([`pursuit_interface::transport`]), the
//! same payload bytes over a Unix datagram socket and over UDP on 127.0.0.1, and
//! iceoryx2's bare ping-pong (two services of `u64`, the contract's QoS) as the
//! floor. Every receive is non-blocking: whoever waits polls.
//!
//! A round trip: the bench sends ping `seq` stamped `CLOCK_MONOTONIC`; the peer
//! answers with the echo of `seq` (and the stamp: `JointState::last_command_*`).
//! `seq == STOP` tells the peer to exit.
//!
//! Socket set-up: the bench binds first (UDS: abstract name `{prefix}.bench`; UDP:
//! 127.0.0.1 on a free port, passed to the peer as `--port`); the peer binds its
//! own (UDS `{prefix}.peer`, UDP a free port), connects to the bench and sends a
//! one-byte hello; the bench connects back to where the hello came from.

use std::io::ErrorKind;
use std::net::{Ipv4Addr, SocketAddr as InetAddr, UdpSocket};
use std::os::linux::net::SocketAddrExt;
use std::os::unix::net::{SocketAddr as UnixAddr, UnixDatagram};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use pursuit_interface::daemon_to_plant::JOINT_COMMAND_SIZE;
use pursuit_interface::plant_to_daemon::JOINT_STATE_SIZE;
use pursuit_interface::transport::{self, LatestPublisher, LatestSubscriber};
use pursuit_interface::{Header, JointCommand, JointState, Message, ServiceNames};
use pursuit_rt::clock::monotonic_ns;

use super::wire;

/// The sequence number that stops the peer.
pub const STOP: u64 = u64::MAX;
/// How long the bench waits for the peer's hello.
pub const HELLO_TIMEOUT: Duration = Duration::from_secs(10);
/// Joints in the messages (the paper arm).
const JOINTS: u32 = 6;

/// Which transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Transport {
    /// iceoryx2 with `JointCommand` out and `JointState` back.
    Iceoryx2,
    /// The same bytes over a Unix datagram socket.
    Uds,
    /// The same bytes over UDP on 127.0.0.1.
    Udp,
    /// iceoryx2's bare ping-pong: `u64` out, `u64` back.
    Floor,
}

impl Transport {
    /// Every transport, in the order the bench runs them.
    pub const ALL: [Transport; 4] = [Self::Iceoryx2, Self::Uds, Self::Udp, Self::Floor];

    /// The JSON key and command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Iceoryx2 => "iceoryx2",
            Self::Uds => "uds",
            Self::Udp => "udp",
            Self::Floor => "floor",
        }
    }
}

/// The bench's end: sends pings, polls for echoes.
pub trait Pinger {
    /// Sends ping `seq` stamped `stamp_ns`.
    fn send(&mut self, seq: u64, stamp_ns: u64) -> Result<()>;
    /// One non-blocking poll: the sequence number echoed, if a reply arrived.
    fn poll(&mut self) -> Result<Option<u64>>;
}

/// What one poll of the peer's end saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Polled {
    /// Nothing new.
    Nothing,
    /// A ping arrived and was answered.
    Echoed,
    /// The bench said stop.
    Stop,
}

/// The peer's end: polls for pings and answers each.
pub trait Echoer {
    /// One non-blocking poll; answers a ping at once.
    fn poll_echo(&mut self) -> Result<Polled>;
}

/// The command the bench sends for ping `seq`.
pub fn command(seq: u64, stamp_ns: u64) -> JointCommand {
    let mut c = JointCommand {
        header: Header::new(std::process::id(), seq, stamp_ns),
        joint_count: JOINTS,
        ..JointCommand::default()
    };
    for i in 0..JOINTS as usize {
        c.position_rad[i] = 0.1 * i as f64;
        c.velocity_rad_s[i] = 0.01;
    }
    c
}

/// The peer's answer to `c`: a joint state echoing its sequence and stamp.
pub fn echo_state(c: &JointCommand, seq: u64) -> JointState {
    let mut s = JointState {
        header: Header::new(std::process::id(), seq, monotonic_ns()),
        joint_count: c.joint_count,
        last_command_sequence: c.header.sequence,
        last_command_stamp_ns: c.header.stamp_ns,
        ..JointState::default()
    };
    s.position_rad = c.position_rad;
    s.velocity_rad_s = c.velocity_rad_s;
    s.position_min_rad = [-2.9; pursuit_interface::MAX_JOINTS];
    s.position_max_rad = [2.9; pursuit_interface::MAX_JOINTS];
    s.velocity_max_rad_s = [2.0; pursuit_interface::MAX_JOINTS];
    s
}

/// The iceoryx2 node for `prefix` (its own shared memory, no signal handlers).
pub fn node(names: &ServiceNames, name: &str) -> Result<Node<ipc::Service>> {
    let config = transport::iceoryx2_config(names, None)?;
    Ok(transport::open_node::<ipc::Service>(&config, name)?)
}

/// A node with a latest-value publisher of `Out` and subscriber of `In` under one
/// prefix: either end of the iceoryx2 ping-pong.
#[derive(Debug)]
pub struct IcePorts<In: Message, Out: Message> {
    publisher: LatestPublisher<ipc::Service, Out>,
    subscriber: LatestSubscriber<ipc::Service, In>,
    _node: Node<ipc::Service>,
}

impl<In: Message, Out: Message> IcePorts<In, Out> {
    /// Opens a node called `node_name` and the two ports under `names`.
    pub fn open(names: &ServiceNames, node_name: &str) -> Result<Self> {
        let node = node(names, node_name)?;
        Ok(Self {
            publisher: transport::publisher(&node, names)?,
            subscriber: transport::subscriber(&node, names)?,
            _node: node,
        })
    }
}

/// iceoryx2 with the contract's messages, bench end.
#[derive(Debug)]
pub struct IcePinger(IcePorts<JointState, JointCommand>);

impl IcePinger {
    /// Opens the ports under `names`.
    pub fn new(names: &ServiceNames) -> Result<Self> {
        IcePorts::open(names, "bench").map(Self)
    }
}

impl Pinger for IcePinger {
    fn send(&mut self, seq: u64, stamp_ns: u64) -> Result<()> {
        self.0.publisher.send(&command(seq, stamp_ns))?;
        Ok(())
    }
    fn poll(&mut self) -> Result<Option<u64>> {
        Ok(self
            .0
            .subscriber
            .latest()?
            .map(|r| r.message.last_command_sequence))
    }
}

/// iceoryx2 with the contract's messages, peer end.
#[derive(Debug)]
pub struct IceEchoer {
    ports: IcePorts<JointCommand, JointState>,
    seq: u64,
}

impl IceEchoer {
    /// Opens the ports under `names`.
    pub fn new(names: &ServiceNames) -> Result<Self> {
        Ok(Self {
            ports: IcePorts::open(names, "bench-peer")?,
            seq: 0,
        })
    }
}

impl Echoer for IceEchoer {
    fn poll_echo(&mut self) -> Result<Polled> {
        let Some(r) = self.ports.subscriber.latest()? else {
            return Ok(Polled::Nothing);
        };
        if r.message.header.sequence == STOP {
            return Ok(Polled::Stop);
        }
        self.seq += 1;
        self.ports
            .publisher
            .send(&echo_state(&r.message, self.seq))?;
        Ok(Polled::Echoed)
    }
}

type Pub = Publisher<ipc::Service, u64, ()>;
type Sub = Subscriber<ipc::Service, u64, ()>;

/// The floor's two ports: publisher on `out`, subscriber on `back`.
fn floor_ports(
    node: &Node<ipc::Service>,
    prefix: &str,
    out: &str,
    back: &str,
) -> Result<(Pub, Sub)> {
    let open = |suffix: &str| {
        let name = format!("{prefix}/{suffix}");
        let sn = ServiceName::new(&name).with_context(|| format!("service name {name}"))?;
        node.service_builder(&sn)
            .publish_subscribe::<u64>()
            .history_size(transport::HISTORY_SIZE)
            .subscriber_max_buffer_size(transport::SUBSCRIBER_BUFFER_SIZE)
            .enable_safe_overflow(true)
            .open_or_create()
            .with_context(|| format!("service {name}"))
    };
    let p = open(out)?
        .publisher_builder()
        .create()
        .with_context(|| format!("publisher on {prefix}/{out}"))?;
    let s = open(back)?
        .subscriber_builder()
        .buffer_size(transport::SUBSCRIBER_BUFFER_SIZE)
        .create()
        .with_context(|| format!("subscriber on {prefix}/{back}"))?;
    Ok((p, s))
}

/// Drains `s` and returns the newest value.
fn latest_u64(s: &Sub) -> Result<Option<u64>> {
    let mut last = None;
    while let Some(sample) = s.receive().context("receive on the floor service")? {
        last = Some(*sample.payload());
    }
    Ok(last)
}

/// iceoryx2 bare ping-pong, either end.
#[derive(Debug)]
pub struct FloorLink {
    publisher: Pub,
    subscriber: Sub,
    _node: Node<ipc::Service>,
}

impl FloorLink {
    /// The bench end (publishes `ping`, reads `pong`) or the peer end.
    pub fn new(names: &ServiceNames, bench_end: bool) -> Result<Self> {
        let node = node(names, if bench_end { "bench" } else { "bench-peer" })?;
        let (out, back) = if bench_end {
            ("ping", "pong")
        } else {
            ("pong", "ping")
        };
        let (publisher, subscriber) = floor_ports(&node, names.prefix(), out, back)?;
        Ok(Self {
            publisher,
            subscriber,
            _node: node,
        })
    }
}

impl Pinger for FloorLink {
    fn send(&mut self, seq: u64, _stamp_ns: u64) -> Result<()> {
        self.publisher.send_copy(seq).context("send on ping")?;
        Ok(())
    }
    fn poll(&mut self) -> Result<Option<u64>> {
        latest_u64(&self.subscriber)
    }
}

impl Echoer for FloorLink {
    fn poll_echo(&mut self) -> Result<Polled> {
        match latest_u64(&self.subscriber)? {
            None => Ok(Polled::Nothing),
            Some(STOP) => Ok(Polled::Stop),
            Some(seq) => {
                self.publisher.send_copy(seq).context("send on pong")?;
                Ok(Polled::Echoed)
            }
        }
    }
}

/// A connected datagram socket (Unix or UDP).
pub trait Datagram {
    /// Sends one datagram.
    fn send_dgram(&self, b: &[u8]) -> std::io::Result<usize>;
    /// Receives one datagram.
    fn recv_dgram(&self, b: &mut [u8]) -> std::io::Result<usize>;
}

impl Datagram for UnixDatagram {
    fn send_dgram(&self, b: &[u8]) -> std::io::Result<usize> {
        self.send(b)
    }
    fn recv_dgram(&self, b: &mut [u8]) -> std::io::Result<usize> {
        self.recv(b)
    }
}

impl Datagram for UdpSocket {
    fn send_dgram(&self, b: &[u8]) -> std::io::Result<usize> {
        self.send(b)
    }
    fn recv_dgram(&self, b: &mut [u8]) -> std::io::Result<usize> {
        self.recv(b)
    }
}

/// One non-blocking receive: `Ok(None)` when nothing is pending.
fn try_recv<D: Datagram>(d: &D, buf: &mut [u8]) -> Result<Option<usize>> {
    match d.recv_dgram(buf) {
        Ok(n) => Ok(Some(n)),
        Err(e) if e.kind() == ErrorKind::WouldBlock => Ok(None),
        Err(e) => Err(e).context("socket receive"),
    }
}

/// Either end over a datagram socket.
#[derive(Debug)]
pub struct SocketLink<D> {
    socket: D,
    buf: [u8; 1024],
    seq: u64,
}

impl<D> SocketLink<D> {
    /// A link over `socket` (connected and non-blocking).
    fn over(socket: D) -> Self {
        Self {
            socket,
            buf: [0; 1024],
            seq: 0,
        }
    }
}

impl<D: Datagram> Pinger for SocketLink<D> {
    fn send(&mut self, seq: u64, stamp_ns: u64) -> Result<()> {
        if seq == STOP {
            self.socket.send_dgram(&[0xff]).context("socket send")?;
            return Ok(());
        }
        let mut b = [0u8; JOINT_COMMAND_SIZE];
        wire::encode_command(&command(seq, stamp_ns), &mut b);
        self.socket.send_dgram(&b).context("socket send")?;
        Ok(())
    }
    fn poll(&mut self) -> Result<Option<u64>> {
        let mut last = None;
        while let Some(n) = try_recv(&self.socket, &mut self.buf)? {
            if let Some(s) = JointState::from_bytes(&self.buf[..n]) {
                last = Some(s.last_command_sequence);
            }
        }
        Ok(last)
    }
}

impl<D: Datagram> Echoer for SocketLink<D> {
    fn poll_echo(&mut self) -> Result<Polled> {
        let Some(n) = try_recv(&self.socket, &mut self.buf)? else {
            return Ok(Polled::Nothing);
        };
        if n == 1 && self.buf[0] == 0xff {
            return Ok(Polled::Stop);
        }
        let Some(c) = JointCommand::from_bytes(&self.buf[..n]) else {
            return Ok(Polled::Nothing);
        };
        self.seq += 1;
        let mut b = [0u8; JOINT_STATE_SIZE];
        wire::encode_state(&echo_state(&c, self.seq), &mut b);
        self.socket.send_dgram(&b).context("socket send")?;
        Ok(Polled::Echoed)
    }
}

fn abstract_addr(prefix: &str, end: &str) -> Result<UnixAddr> {
    let name = format!("{prefix}.{end}");
    UnixAddr::from_abstract_name(name.as_bytes())
        .with_context(|| format!("abstract socket name {name}"))
}

/// The bench's Unix datagram socket, bound, not yet connected.
pub fn uds_bench_bind(prefix: &str) -> Result<UnixDatagram> {
    let a = abstract_addr(prefix, "bench")?;
    UnixDatagram::bind_addr(&a).with_context(|| format!("binding unix socket @{prefix}.bench"))
}

/// The bench's UDP socket on 127.0.0.1, bound to a free port.
pub fn udp_bench_bind() -> Result<UdpSocket> {
    UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).context("binding UDP 127.0.0.1:0")
}

/// Waits for the peer's hello on a bound socket, connects back, goes non-blocking.
pub fn uds_bench_accept(s: UnixDatagram) -> Result<SocketLink<UnixDatagram>> {
    s.set_read_timeout(Some(HELLO_TIMEOUT))?;
    let mut b = [0u8; 16];
    let (_, from) = s
        .recv_from(&mut b)
        .context("no hello from the unix-socket peer")?;
    s.connect_addr(&from)
        .context("connecting to the unix-socket peer")?;
    s.set_nonblocking(true)?;
    Ok(SocketLink::over(s))
}

/// As [`uds_bench_accept`] for UDP.
pub fn udp_bench_accept(s: UdpSocket) -> Result<SocketLink<UdpSocket>> {
    s.set_read_timeout(Some(HELLO_TIMEOUT))?;
    let mut b = [0u8; 16];
    let (_, from) = s.recv_from(&mut b).context("no hello from the UDP peer")?;
    s.connect(from).context("connecting to the UDP peer")?;
    s.set_nonblocking(true)?;
    Ok(SocketLink::over(s))
}

/// The peer's end over a Unix datagram socket (bound, connected, hello sent).
pub fn uds_peer(prefix: &str) -> Result<SocketLink<UnixDatagram>> {
    let s = UnixDatagram::bind_addr(&abstract_addr(prefix, "peer")?)
        .with_context(|| format!("binding unix socket @{prefix}.peer"))?;
    s.connect_addr(&abstract_addr(prefix, "bench")?)
        .with_context(|| format!("connecting to @{prefix}.bench"))?;
    s.send(&[0]).context("sending hello")?;
    s.set_nonblocking(true)?;
    Ok(SocketLink::over(s))
}

/// The peer's end over UDP to the bench at 127.0.0.1:`port`.
pub fn udp_peer(port: Option<u16>) -> Result<SocketLink<UdpSocket>> {
    let Some(port) = port else {
        bail!("--port is required with --transport udp");
    };
    let s = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).context("binding UDP 127.0.0.1:0")?;
    s.connect(InetAddr::from((Ipv4Addr::LOCALHOST, port)))
        .with_context(|| format!("connecting to 127.0.0.1:{port}"))?;
    s.send(&[0]).context("sending hello")?;
    s.set_nonblocking(true)?;
    Ok(SocketLink::over(s))
}
