#!/usr/bin/env python3
"""A Pursuit plant in Python: an ideal simulated arm behind the shared-memory contract.

Written from docs/interface.md only (sections 1-3 and 6): the iceoryx2 0.10.0 package
from PyPI, ctypes structures with the documented layout and type names, the documented
service settings, and the plant's duties of section 3.2 (validate each command, apply
it clamped to the limits, hold on command silence, publish a JointState at a fixed rate)
and 3.7 (publish its description: name, joints, link lengths, limits, every 100 ms).

The arm is ideal: each period every joint moves towards its target by at most its speed
limit times the period, and never leaves its limits. Its link lengths, initial angles
and limits come from the `[arm]` table of a scenario file (default: fig12's).

    python3 plants/python/plant.py [--prefix P] [--scenario FILE] [--rate-hz HZ]
                                   [--watchdog-ms MS] [--duration S] [--name NAME]

Stops cleanly on SIGINT/SIGTERM (one last holding state, ports and node released).
"""

import argparse
import ctypes
import math
import os
import signal
import sys
import time
import tomllib

import iceoryx2 as iox2

MAX_JOINTS = 12
PROTOCOL_VERSION = 2
PLANT_NAME_BYTES = 32
DESCRIPTION_PERIOD_NS = 100_000_000  # 3.7: at least every 100 ms
J = ctypes.c_double * MAX_JOINTS

# JointState.flags (3.1)
HOLDING_WATCHDOG = 0x01
HOLDING_REQUESTED = 0x02
POSITION_CLAMPED = 0x04
VELOCITY_CLAMPED = 0x08
COMMAND_REFUSED = 0x10
# JointCommand.flags (3.2)
HOLD = 0x01
COMMAND_KNOWN_FLAGS = HOLD

MAX_ABS_ANGLE = 4.0 * math.pi  # 3.2 (1)
MAX_ABS_VELOCITY = 50.0  # rad/s, 3.2 (1)
MAX_FUTURE_NS = 1_000_000  # 2.2
MAX_AGE_NS = 500_000_000  # 2.2

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


class Header(ctypes.Structure):
    _fields_ = [
        ("protocol_version", ctypes.c_uint32),
        ("source_id", ctypes.c_uint32),
        ("sequence", ctypes.c_uint64),
        ("stamp_ns", ctypes.c_uint64),
    ]


class JointState(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("joint_count", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("last_command_sequence", ctypes.c_uint64),
        ("last_command_stamp_ns", ctypes.c_uint64),
        ("commands_refused", ctypes.c_uint64),
        ("watchdog_holds", ctypes.c_uint64),
        ("position_rad", J),
        ("velocity_rad_s", J),
        ("position_min_rad", J),
        ("position_max_rad", J),
        ("velocity_max_rad_s", J),
    ]

    @staticmethod
    def type_name() -> str:
        return "pursuit::JointState"


class JointCommand(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("joint_count", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("position_rad", J),
        ("velocity_rad_s", J),
    ]

    @staticmethod
    def type_name() -> str:
        return "pursuit::JointCommand"


class PlantDescription(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("joint_count", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("name", ctypes.c_uint8 * PLANT_NAME_BYTES),
        ("link_length_mm", J),
        ("position_min_rad", J),
        ("position_max_rad", J),
        ("velocity_max_rad_s", J),
    ]

    @staticmethod
    def type_name() -> str:
        return "pursuit::PlantDescription"


# Section 8: sizes and alignment.
assert ctypes.sizeof(Header) == 24
assert ctypes.sizeof(JointState) == 544 and ctypes.alignment(JointState) == 8
assert ctypes.sizeof(JointCommand) == 224 and ctypes.alignment(JointCommand) == 8
assert ctypes.sizeof(PlantDescription) == 448 and ctypes.alignment(PlantDescription) == 8


class Arm:
    """The ideal arm and the plant's duties of section 3.2, without any I/O."""

    def __init__(self, initial, lengths, lo, hi, vmax, watchdog_ns):
        self.n = len(initial)
        self.lengths = list(lengths)
        self.q = list(initial)
        self.v = [0.0] * self.n
        self.lo, self.hi, self.vmax = list(lo), list(hi), list(vmax)
        self.watchdog_ns = watchdog_ns
        self.target = None  # (positions, velocities) or "hold"
        self.newest_valid_stamp = None
        self.applied = (0, 0)  # (sequence, stamp_ns) of the last applied command
        self.refused = 0
        self.last_refused = False
        self.holds = 0
        self.watchdog_holding = True
        self.position_clamped = False
        self.velocity_clamped = False
        self.last_seq = {}  # source_id -> last accepted sequence
        self.commander = None  # source_id of the newest valid command (3.2 (5))

    def refusal(self, c, now_ns):
        """Why `c` is refused (3.2 (1), 2.2, 2.3), or None when it is valid."""
        h = c.header
        if h.protocol_version != PROTOCOL_VERSION:
            return f"protocol version {h.protocol_version} from source {h.source_id}, expected {PROTOCOL_VERSION}"
        if h.stamp_ns > now_ns + MAX_FUTURE_NS:
            return f"stamp {h.stamp_ns - now_ns} ns in the future"
        if now_ns - h.stamp_ns > MAX_AGE_NS:
            return f"stamp {now_ns - h.stamp_ns} ns old"
        if c.joint_count != self.n:
            return f"joint_count {c.joint_count}, this plant has {self.n}"
        if c.flags & ~COMMAND_KNOWN_FLAGS:
            return f"unknown flags {c.flags:#x}"
        if not c.flags & HOLD:
            for i in range(self.n):
                p, v = c.position_rad[i], c.velocity_rad_s[i]
                if not (math.isfinite(p) and math.isfinite(v)):
                    return f"joint {i}: target not finite"
                if abs(p) > MAX_ABS_ANGLE or abs(v) > MAX_ABS_VELOCITY:
                    return f"joint {i}: target out of range"
        last = self.last_seq.get(h.source_id)
        if last is not None and h.sequence <= last:
            return f"sequence {h.sequence} after {last} from source {h.source_id}"
        # One commander at a time (3.2 (5)): another source only once ours is silent
        # for a watchdog period.
        if (
            self.commander is not None
            and h.source_id != self.commander
            and self.newest_valid_stamp is not None
            and now_ns - self.newest_valid_stamp <= self.watchdog_ns
        ):
            return f"second commander: source {h.source_id} while source {self.commander} commands"
        return None

    def offer(self, c, now_ns):
        """Takes a received command; returns the refusal text or None."""
        why = self.refusal(c, now_ns)
        if why is not None:
            self.refused += 1
            self.last_refused = True
            return why
        self.last_refused = False
        self.last_seq[c.header.source_id] = c.header.sequence
        self.commander = c.header.source_id
        self.newest_valid_stamp = c.header.stamp_ns
        self.applied = (c.header.sequence, c.header.stamp_ns)
        if c.flags & HOLD:
            self.target = "hold"
            self.position_clamped = self.velocity_clamped = False
            return None
        pos, vel = [], []
        pc = vc = False
        for i in range(self.n):
            p = min(max(c.position_rad[i], self.lo[i]), self.hi[i])
            v = min(max(c.velocity_rad_s[i], -self.vmax[i]), self.vmax[i])
            pc |= p != c.position_rad[i]
            vc |= v != c.velocity_rad_s[i]
            pos.append(p)
            vel.append(v)
        self.position_clamped, self.velocity_clamped = pc, vc
        self.target = (pos, vel)
        return None

    def step(self, now_ns, dt):
        """Watchdog (3.2 (3)), then motion towards the target over `dt` s."""
        fresh = self.newest_valid_stamp is not None and now_ns - self.newest_valid_stamp <= self.watchdog_ns
        if not fresh:
            if not self.watchdog_holding:
                self.watchdog_holding = True
                self.holds += 1
            self.target = None
            self.position_clamped = self.velocity_clamped = False
            self.v = [0.0] * self.n
            return
        self.watchdog_holding = False
        if self.target is None or self.target == "hold" or dt <= 0.0:
            self.v = [0.0] * self.n
            return
        pos, _vel = self.target
        for i in range(self.n):
            step = self.vmax[i] * dt
            nxt = self.q[i] + min(max(pos[i] - self.q[i], -step), step)
            nxt = min(max(nxt, self.lo[i]), self.hi[i])
            self.v[i] = (nxt - self.q[i]) / dt
            self.q[i] = nxt

    def stop(self):
        """Hold from now on (shutdown)."""
        self.target = None
        self.newest_valid_stamp = None
        self.watchdog_holding = True
        self.v = [0.0] * self.n

    def flags(self):
        f = 0
        if self.watchdog_holding:
            f |= HOLDING_WATCHDOG
        elif self.target == "hold":
            f |= HOLDING_REQUESTED
        if self.position_clamped:
            f |= POSITION_CLAMPED
        if self.velocity_clamped:
            f |= VELOCITY_CLAMPED
        if self.last_refused:
            f |= COMMAND_REFUSED
        return f

    def describe(self, d, name, sequence, stamp_ns):
        """Writes the plant's description (3.7) into `d`."""
        d.header.protocol_version = PROTOCOL_VERSION
        d.header.source_id = os.getpid()
        d.header.sequence = sequence
        d.header.stamp_ns = stamp_ns
        d.joint_count = self.n
        d.flags = 0
        raw = name.encode("utf-8")[:PLANT_NAME_BYTES]
        for i in range(PLANT_NAME_BYTES):
            d.name[i] = raw[i] if i < len(raw) else 0
        for i in range(self.n):
            d.link_length_mm[i] = self.lengths[i]
            d.position_min_rad[i] = self.lo[i]
            d.position_max_rad[i] = self.hi[i]
            d.velocity_max_rad_s[i] = self.vmax[i]

    def fill(self, s, sequence, stamp_ns):
        """Writes the joint state (3.1) into `s`."""
        s.header.protocol_version = PROTOCOL_VERSION
        s.header.source_id = os.getpid()
        s.header.sequence = sequence
        s.header.stamp_ns = stamp_ns
        s.joint_count = self.n
        s.flags = self.flags()
        s.last_command_sequence, s.last_command_stamp_ns = self.applied
        s.commands_refused = self.refused
        s.watchdog_holds = self.holds
        for i in range(self.n):
            s.position_rad[i] = self.q[i]
            s.velocity_rad_s[i] = self.v[i]
            s.position_min_rad[i] = self.lo[i]
            s.position_max_rad[i] = self.hi[i]
            s.velocity_max_rad_s[i] = self.vmax[i]


def arm_from_scenario(path, watchdog_ns):
    """The `[arm]` table of a scenario file: link lengths, initial angles, limits (defaults -2.9, 2.9, 2.0)."""
    with open(path, "rb") as f:
        arm = tomllib.load(f)["arm"]
    initial = arm["initial_rad"]
    n = len(initial)
    if not 1 <= n <= MAX_JOINTS:
        raise SystemExit(f"plant.py: {path}: arm.initial_rad has {n} joints, need 1..={MAX_JOINTS}")
    lengths = arm["lengths_mm"]
    if len(lengths) != n:
        raise SystemExit(f"plant.py: {path}: arm.lengths_mm has {len(lengths)} links, arm.initial_rad {n}")

    def per_joint(key, default):
        v = arm.get(key, default)
        return list(v) if isinstance(v, list) else [float(v)] * n

    return Arm(
        initial,
        lengths,
        per_joint("joint_min_rad", -2.9),
        per_joint("joint_max_rad", 2.9),
        per_joint("max_velocity_rad_s", 2.0),
        watchdog_ns,
    )


def open_ports(prefix):
    """Node, JointState and PlantDescription publishers, JointCommand subscriber (settings of 1.2)."""
    cfg_file = os.path.join(REPO, "config", "iceoryx2.toml")
    if os.path.isfile(cfg_file):
        config = iox2.config.from_file(iox2.FilePath.new(cfg_file))
    else:
        config = iox2.config.default()
    config.global_cfg.prefix = iox2.FileName.new(prefix + "_")
    node = (
        iox2.NodeBuilder.new()
        .name(iox2.NodeName.new("python-plant"))
        .config(config)
        .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
        .create(iox2.ServiceType.Ipc)
    )
    node.try_cleanup_dead_nodes()

    def service(suffix, payload, buffer):
        return (
            node.service_builder(iox2.ServiceName.new(f"{prefix}/{suffix}"))
            .publish_subscribe(payload)
            .history_size(1)
            # Room for a recorder, per service (docs/interface.md 1.2): whoever
            # creates the service sets it, and opening requires at most that, so
            # every program must ask the table's figure. This plant reads 1.
            .subscriber_max_buffer_size(buffer)
            .enable_safe_overflow(True)
            .open_or_create()
        )

    state_service = service("joint_state", JointState, 256)
    command_service = service("joint_command", JointCommand, 256)
    description_service = service("plant_description", PlantDescription, 8)
    publisher = state_service.publisher_builder().create()
    describer = description_service.publisher_builder().create()
    subscriber = command_service.subscriber_builder().buffer_size(1).create()
    services = (state_service, command_service, description_service)
    return node, services, (publisher, describer), subscriber


def latest(subscriber):
    """Drains the subscriber; a copy of the newest command, or None (latest-value, 1.2)."""
    newest = None
    while True:
        sample = subscriber.receive()
        if sample is None:
            return newest
        newest = JointCommand.from_buffer_copy(sample.payload().contents)
        sample.delete()


def main():
    global PROTOCOL_VERSION
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--prefix", default="pursuit", help="service prefix [pursuit]")
    ap.add_argument(
        "--scenario",
        default=os.path.join(REPO, "config", "scenarios", "fig12.toml"),
        help="scenario file whose [arm] gives the joints, initial angles and limits [fig12]",
    )
    ap.add_argument("--rate-hz", type=float, default=1000.0, help="JointState rate, Hz [1000]")
    ap.add_argument("--watchdog-ms", type=float, default=10.0, help="command watchdog, ms [10]")
    ap.add_argument("--duration", type=float, default=None, help="exit after this many seconds")
    ap.add_argument("--name", default="python plant", help="name in the description [python plant]")
    ap.add_argument(
        "--protocol-version",
        type=int,
        default=PROTOCOL_VERSION,
        help="pretend to speak another protocol version (to see what a mismatched plant sees) [2]",
    )
    a = ap.parse_args()
    PROTOCOL_VERSION = a.protocol_version
    if not 10.0 <= a.rate_hz <= 10000.0:
        raise SystemExit(f"plant.py: --rate-hz {a.rate_hz}: must be in [10, 10000]")
    if not 1.0 <= a.watchdog_ms <= 1000.0:
        raise SystemExit(f"plant.py: --watchdog-ms {a.watchdog_ms}: must be in [1, 1000]")

    stop = False

    def on_signal(_sig, _frame):
        nonlocal stop
        stop = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    arm = arm_from_scenario(a.scenario, int(a.watchdog_ms * 1e6))
    if not 1 <= len(a.name.encode("utf-8")) <= PLANT_NAME_BYTES:
        raise SystemExit(f"plant.py: --name {a.name!r}: 1 to {PLANT_NAME_BYTES} bytes of UTF-8")
    node, services, (publisher, describer), subscriber = open_ports(a.prefix)
    print(
        f"plant.py: {a.name!r}, prefix {a.prefix}, {arm.n} joints, links {arm.lengths} mm, {a.rate_hz:g} Hz, watchdog {a.watchdog_ms:g} ms",
        file=sys.stderr,
    )

    period_ns = int(1e9 / a.rate_hz)
    state = JointState()
    description = PlantDescription()
    sequence = 0
    described = [0, 0]  # descriptions sent, stamp of the last
    logged = set()

    def describe(now_ns):
        described[0] += 1
        described[1] = now_ns
        arm.describe(description, a.name, described[0], now_ns)
        describer.loan_uninit().write_payload(description).send()

    def publish(now_ns):
        nonlocal sequence
        sequence += 1
        arm.fill(state, sequence, now_ns)
        publisher.loan_uninit().write_payload(state).send()

    last_ns = time.monotonic_ns()
    describe(last_ns)  # before the first state (3.7)
    publish(last_ns)
    deadline = last_ns + period_ns
    end_ns = None if a.duration is None else last_ns + int(a.duration * 1e9)
    while not stop and (end_ns is None or last_ns < end_ns):
        wait = deadline - time.monotonic_ns()
        if wait > 0:
            time.sleep(wait / 1e9)
        now = time.monotonic_ns()
        # A whole period late: skip the missed deadlines rather than bunch up.
        if now - deadline > period_ns:
            deadline = now
        deadline += period_ns
        cmd = latest(subscriber)
        now = time.monotonic_ns()
        if cmd is not None:
            why = arm.offer(cmd, now)
            if why is not None and why.split(" ")[0] not in logged:
                logged.add(why.split(" ")[0])
                print(f"plant.py: command refused: {why} (first of this kind)", file=sys.stderr)
        arm.step(now, (now - last_ns) / 1e9)
        last_ns = now
        publish(now)
        if now - described[1] >= DESCRIPTION_PERIOD_NS:
            describe(now)

    arm.stop()
    publish(time.monotonic_ns())
    del subscriber, publisher, describer, services
    node.try_cleanup_dead_nodes()
    del node
    print(f"plant.py: stopped after {sequence} states, {arm.refused} commands refused", file=sys.stderr)


if __name__ == "__main__":
    main()
