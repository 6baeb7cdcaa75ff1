//! One function per clause of docs/interface.md. Each drives the plant through the
//! [`Probe`] and returns a [`Clause`] with what it measured.

use std::time::Duration;

use anyhow::Result;
use pursuit_interface::plant_description::DESCRIPTION_PERIOD_NS;
use pursuit_interface::plant_to_daemon::{
    JOINT_STATE_COMMAND_REFUSED, JOINT_STATE_HOLDING_WATCHDOG, JOINT_STATE_POSITION_CLAMPED,
    JOINT_STATE_VELOCITY_CLAMPED,
};
use pursuit_interface::{JointState, MAX_JOINTS, PlantDescription, ValidationParams};

use super::probe::{Got, Probe};
use super::{CheckParams, Clause};

/// Tolerance for "reached the target", rad.
pub const REACHED_RAD: f64 = 2e-3;
/// Longest a refusal clause waits for the arm to come to rest before its window.
const SETTLE_MAX: Duration = Duration::from_millis(1000);
/// The arm is at rest when it moves less than [`STILL_RAD`] between two states in
/// this many states in a row (a noisy sensor never is: then [`SETTLE_MAX`]).
const STILL_STATES: usize = 20;
/// Motion below this between two states counts as standing still, rad.
pub const STILL_RAD: f64 = 1e-6;
/// Allowance on top of distance / speed limit for actuator lag and delays, s.
pub const LAG_ALLOWANCE_S: f64 = 0.25;
/// Longest a single motion clause waits, s.
pub const MAX_WAIT_S: f64 = 8.0;

/// The plant's joints and limits, from its first valid state.
#[derive(Debug, Clone, Copy)]
pub struct Arm {
    /// Joints in use.
    pub n: usize,
    /// Lower limits, rad.
    pub min: [f64; MAX_JOINTS],
    /// Upper limits, rad.
    pub max: [f64; MAX_JOINTS],
    /// Speed limits, rad/s.
    pub vmax: [f64; MAX_JOINTS],
}

impl Arm {
    /// From a state (assumed validated).
    pub fn of(s: &JointState) -> Self {
        Self {
            n: s.joint_count as usize,
            min: s.position_min_rad,
            max: s.position_max_rad,
            vmax: s.velocity_max_rad_s,
        }
    }

    fn count(&self) -> u32 {
        self.n as u32
    }
}

fn q(g: &Got, n: usize) -> &[f64] {
    &g.state.position_rad[..n]
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn latest(probe: &Probe) -> Result<Got> {
    probe
        .last
        .ok_or_else(|| anyhow::anyhow!("no joint state received yet"))
}

/// §1.1 / §3.2 item 4: joint states at the declared rate, measured over `states`
/// (recorded without commanding) as 1 / the median interval between the stamps of
/// consecutively received states (robust to the few samples a latest-value reader
/// misses on a busy machine), beside the plain count per second.
pub fn rate(states: &[Got], p: &CheckParams) -> Clause {
    let mut c = Clause::new("joint_state_rate", "3.2 (4), 1.1", "Hz");
    c.limit = format!(
        "{} Hz +/- {:.0} %",
        p.declared_rate_hz,
        p.rate_tolerance * 100.0
    );
    let (Some(first), Some(last)) = (states.first(), states.last()) else {
        return c.fail(0.0, "no joint state in the window".into());
    };
    let span_s = last
        .state
        .header
        .stamp_ns
        .saturating_sub(first.state.header.stamp_ns) as f64
        / 1e9;
    let mut gaps: Vec<u64> = states
        .windows(2)
        .map(|w| {
            w[1].state
                .header
                .stamp_ns
                .saturating_sub(w[0].state.header.stamp_ns)
        })
        .collect();
    gaps.sort_unstable();
    let Some(&median) = gaps.get(gaps.len() / 2) else {
        return c.fail(0.0, format!("{} state(s) in the window", states.len()));
    };
    if median == 0 || span_s <= 0.0 {
        return c.fail(
            0.0,
            format!("{} states, stamps do not advance", states.len()),
        );
    }
    let hz = 1e9 / median as f64;
    let ok = (hz - p.declared_rate_hz).abs() <= p.rate_tolerance * p.declared_rate_hz;
    c.verdict(
        ok,
        hz,
        format!(
            "median stamp interval {:.3} ms; {} states received over {:.3} s of stamps ({:.0} per s)",
            median as f64 / 1e6,
            states.len(),
            span_s,
            (states.len() - 1) as f64 / span_s
        ),
    )
}

/// §2.1-2.3: sequences strictly increase per source, stamps move forward and are
/// within the receiver's limits (1 ms ahead, 500 ms behind).
pub fn stamps_and_sequences(states: &[Got]) -> Clause {
    let mut c = Clause::new("stamps_and_sequences", "2.1, 2.2, 2.3", "violations");
    c.limit = "0".into();
    let p = ValidationParams::default();
    let mut bad = 0u64;
    let mut first_bad = String::new();
    let mut note = |bad: &mut u64, what: String| {
        if *bad == 0 {
            first_bad = what;
        }
        *bad += 1;
    };
    for w in states.windows(2) {
        let (a, b) = (&w[0].state.header, &w[1].state.header);
        if a.source_id == b.source_id && b.sequence <= a.sequence {
            note(
                &mut bad,
                format!("sequence {} after {}", b.sequence, a.sequence),
            );
        }
        if b.stamp_ns <= a.stamp_ns {
            note(
                &mut bad,
                format!("stamp {} after {}", b.stamp_ns, a.stamp_ns),
            );
        }
    }
    for g in states {
        let s = g.state.header.stamp_ns;
        if s > g.at_ns + p.max_future_ns {
            note(
                &mut bad,
                format!("stamp {} ns ahead of receipt", s - g.at_ns),
            );
        } else if g.at_ns.saturating_sub(s) > p.max_age_ns {
            note(&mut bad, format!("stamp {} ns old at receipt", g.at_ns - s));
        }
    }
    let detail = if bad == 0 {
        format!("{} states checked", states.len())
    } else {
        format!("first: {first_bad}")
    };
    c.verdict(bad == 0, bad as f64, detail)
}

/// §3.1: every state valid (joint count 1..=12, finite values in range, min < max,
/// speed limit > 0, defined flags) and the count and limits the same in all.
pub fn count_and_limits(states: &[Got]) -> Clause {
    let mut c = Clause::new("joint_count_and_limits", "3.1", "invalid states");
    c.limit = "0".into();
    let p = ValidationParams::default();
    let Some(first) = states.first() else {
        return c.fail(0.0, "no joint state".into());
    };
    let arm = Arm::of(&first.state);
    let mut bad = 0u64;
    let mut first_bad = String::new();
    for g in states {
        let why = match g.state.validate(g.at_ns, &p, None) {
            Err(e) => Some(e.to_string()),
            Ok(v) => {
                let n = v.joint_count;
                let same = n == arm.n
                    && g.state.position_min_rad[..n] == arm.min[..n]
                    && g.state.position_max_rad[..n] == arm.max[..n]
                    && g.state.velocity_max_rad_s[..n] == arm.vmax[..n];
                (!same).then(|| "joint count or limits changed".to_string())
            }
        };
        if let Some(w) = why {
            if bad == 0 {
                first_bad = w;
            }
            bad += 1;
        }
    }
    let detail = if bad == 0 {
        let n = arm.n;
        format!(
            "{n} joints; limits [{:.3}, {:.3}] .. rad, speed {:.3} .. rad/s (joint 0)",
            arm.min[0], arm.max[0], arm.vmax[0]
        ) + &format!(" in all {} states", states.len())
    } else {
        format!("first: {first_bad}")
    };
    c.verdict(bad == 0, bad as f64, detail)
}

/// Longest gap accepted between two descriptions: the documented 100 ms and one
/// period of scheduling slack on a loaded machine, ms.
pub const DESCRIPTION_GAP_MS: f64 = 150.0;

/// Section 3.7: the plant publishes a valid description at least every 100 ms, and
/// it agrees with its joint states (joint count and limits). Measured: the longest
/// gap between two descriptions.
pub fn description(got: &[(PlantDescription, u64)], arm: &Arm) -> Clause {
    let mut c = Clause::new("description", "3.7", "ms max gap");
    c.limit = format!(
        "valid, same joints and limits as the states, every <= {} ms (+ slack: {DESCRIPTION_GAP_MS} ms)",
        DESCRIPTION_PERIOD_NS / 1_000_000
    );
    let p = ValidationParams::default();
    let Some((first, _)) = got.first() else {
        return c.fail(
            f64::NAN,
            "no PlantDescription on {prefix}/plant_description (protocol version 2 requires one)"
                .into(),
        );
    };
    let mut gap_ms: f64 = 0.0;
    for pair in got.windows(2) {
        gap_ms = gap_ms.max((pair[1].1.saturating_sub(pair[0].1)) as f64 / 1e6);
    }
    let mut summary = String::new();
    for (i, (d, at)) in got.iter().enumerate() {
        let v = match d.validate(*at, &p) {
            Ok(v) => v,
            Err(e) => return c.fail(gap_ms, format!("description {i} refused: {e}")),
        };
        let n = v.joint_count;
        let same = n == arm.n
            && d.position_min_rad[..n] == arm.min[..n]
            && d.position_max_rad[..n] == arm.max[..n]
            && d.velocity_max_rad_s[..n] == arm.vmax[..n];
        if !same {
            return c.fail(
                gap_ms,
                format!(
                    "description {i} ({n} joints) disagrees with the joint states ({} joints) on the joint count or limits",
                    arm.n
                ),
            );
        }
        if i == 0 {
            summary = format!(
                "{:?}: {n} joints, links {:?} mm (reach {:.1} mm), protocol {}",
                v.name(),
                &v.link_length_mm[..n],
                v.reach_mm(),
                first.header.protocol_version
            );
        }
    }
    let passed = got.len() >= 2 && gap_ms <= DESCRIPTION_GAP_MS;
    let detail = format!("{summary}; {} descriptions", got.len());
    c.verdict(passed, gap_ms, detail)
}

/// A target `step` rad away from `from` on every joint, in the direction with room.
fn offset_target(arm: &Arm, from: &[f64], step: f64) -> Vec<f64> {
    (0..arm.n)
        .map(|i| {
            let margin = 0.05;
            if from[i] + step <= arm.max[i] - margin {
                from[i] + step
            } else if from[i] - step >= arm.min[i] + margin {
                from[i] - step
            } else {
                from[i]
            }
        })
        .collect()
}

/// §3.2 items 1-2: a small offset on every joint is reached within distance / speed
/// limit + lag allowance, and the state echoes the applied command.
pub fn follows(probe: &mut Probe, arm: &Arm) -> Result<Clause> {
    let mut c = Clause::new("follows_command", "3.2 (1, 2)", "s");
    let start = latest(probe)?;
    let target = offset_target(arm, q(&start, arm.n), 0.1);
    let bound = (0..arm.n)
        .map(|i| (target[i] - start.state.position_rad[i]).abs() / arm.vmax[i])
        .fold(0.0, f64::max)
        + LAG_ALLOWANCE_S;
    c.limit = format!("<= {bound:.3} s (distance / speed limit + {LAG_ALLOWANCE_S} s)");
    let first_seq = probe.sent.len() as u64 + 1;
    let zeros = vec![0.0; arm.n];
    let n = arm.n;
    let t0 = start.at_ns;
    let seen = probe.drive(
        Duration::from_secs_f64(bound.min(MAX_WAIT_S) + 0.1),
        |p| Some(p.command(arm.count(), &target, &zeros)),
        |g| max_abs_diff(q(g, n), &target) <= REACHED_RAD,
    )?;
    let Some(end) = seen.last() else {
        return Ok(c.fail(f64::NAN, "no joint state while commanding".into()));
    };
    let err = max_abs_diff(q(end, n), &target);
    let took = end.at_ns.saturating_sub(t0) as f64 / 1e9;
    let echo = end.state.last_command_sequence;
    let echo_ok = echo >= first_seq
        && probe
            .sent
            .iter()
            .any(|&(s, t)| s == echo && t == end.state.last_command_stamp_ns);
    let ok = err <= REACHED_RAD && took <= bound && echo_ok;
    Ok(c.verdict(
        ok,
        took,
        format!(
            "error {err:.2e} rad at the end (<= {REACHED_RAD:.0e}); echo of sequence {echo} {}",
            if echo_ok {
                "matches a command sent"
            } else {
                "does NOT match a command sent (sequence and stamp)"
            }
        ),
    ))
}

/// The joint and direction (+1 / -1) with the most room, and that room, rad.
fn most_room(arm: &Arm, from: &[f64]) -> (usize, f64, f64) {
    let mut best = (0, 1.0, f64::MIN);
    for i in 0..arm.n {
        for (dir, room) in [(1.0, arm.max[i] - from[i]), (-1.0, from[i] - arm.min[i])] {
            if room > best.2 {
                best = (i, dir, room);
            }
        }
    }
    best
}

/// §3.2 item 3: commands toward a far target for 30 ms, then silence: within
/// watchdog + margin of the last command's stamp the plant flags `HOLDING_WATCHDOG`
/// and stands still, and counts the hold.
pub fn holds(probe: &mut Probe, arm: &Arm, p: &CheckParams) -> Result<Clause> {
    let mut c = Clause::new("holds_on_silence", "3.2 (3)", "ms");
    let limit_ms = p.watchdog_ms + p.margin_ms;
    c.limit = format!(
        "<= {limit_ms} ms (watchdog {} + margin {})",
        p.watchdog_ms, p.margin_ms
    );
    let start = latest(probe)?;
    let n = arm.n;
    let from = q(&start, n).to_vec();
    let (j, dir, room) = most_room(arm, &from);
    let dist = (room - 0.05).min(arm.vmax[j] * 0.3);
    if dist <= 0.02 {
        return Ok(c.fail(
            f64::NAN,
            format!("no joint has room to move (best: joint {j}, {room:.3} rad)"),
        ));
    }
    let mut target = from.clone();
    target[j] += dir * dist;
    let zeros = vec![0.0; n];
    let holds0 = start.state.watchdog_holds;
    probe.drive(
        Duration::from_millis(30),
        |pr| Some(pr.command(arm.count(), &target, &zeros)),
        |_| false,
    )?;
    let last_stamp = probe.sent.last().map_or(0, |&(_, t)| t);
    let moving_from = latest(probe)?;
    let seen = probe.listen(Duration::from_millis(300))?;
    let Some(end) = seen.last() else {
        return Ok(c.fail(f64::NAN, "no joint state after the commands stopped".into()));
    };
    let moved = (moving_from.state.position_rad[j] - from[j]).abs();
    let flagged = seen
        .iter()
        .find(|g| g.state.flags & JOINT_STATE_HOLDING_WATCHDOG != 0)
        .map(|g| g.state.header.stamp_ns.saturating_sub(last_stamp) as f64 / 1e6);
    // The first state from which the arm no longer moves.
    let still_from = seen
        .iter()
        .rposition(|g| max_abs_diff(q(g, n), q(end, n)) > STILL_RAD)
        .map_or(Some(0), |k| (k + 1 < seen.len()).then_some(k + 1))
        .map(|k| seen[k].state.header.stamp_ns.saturating_sub(last_stamp) as f64 / 1e6);
    let counted = end.state.watchdog_holds > holds0;
    let reached = max_abs_diff(q(end, n), &target) <= REACHED_RAD;
    let measured = match (flagged, still_from) {
        (Some(a), Some(b)) => a.max(b),
        _ => f64::NAN,
    };
    let ok = moved > 1e-3 && !reached && measured <= limit_ms && counted;
    let show = |x: Option<f64>| {
        x.map_or("never (300 ms window)".to_string(), |v| {
            format!("{v:.1} ms")
        })
    };
    Ok(c.verdict(
        ok,
        measured,
        format!(
            "joint {j} moved {moved:.3} rad under command; after the last command HOLDING_WATCHDOG at {}, still at {}; watchdog_holds {} -> {}{}",
            show(flagged),
            show(still_from),
            holds0,
            end.state.watchdog_holds,
            if reached { "; reached the old target anyway (kept moving)" } else { "" }
        ),
    ))
}

/// After 20 ms of valid commands holding the current position, lets `window` make
/// the commands of the next 100 ms (given the probe, the held position and the
/// period's count from 0; `None` sends nothing that period) and listens; returns
/// (refusals counted, COMMAND_REFUSED seen, largest joint motion from the held
/// position).
fn refusal(
    probe: &mut Probe,
    arm: &Arm,
    mut window: impl FnMut(&mut Probe, &[f64], u64) -> Option<pursuit_interface::JointCommand>,
) -> Result<(u64, bool, f64)> {
    let n = arm.n;
    let zeros = vec![0.0; n];
    // At rest first: a plant that keeps moving after the last clause (one that does
    // not hold on silence, say) would have that motion counted against this window.
    let at = q(&latest(probe)?, n).to_vec();
    let mut prev: Option<Vec<f64>> = None;
    let mut still = 0;
    probe.drive(
        SETTLE_MAX,
        |pr| Some(pr.command(arm.count(), &at, &zeros)),
        |g| {
            let p = q(g, n);
            match &prev {
                Some(pp) if max_abs_diff(p, pp) < STILL_RAD => still += 1,
                _ => still = 0,
            }
            prev = Some(p.to_vec());
            still >= STILL_STATES
        },
    )?;
    let start = latest(probe)?;
    let here = q(&start, n).to_vec();
    probe.drive(
        Duration::from_millis(20),
        |pr| Some(pr.command(arm.count(), &here, &zeros)),
        |_| false,
    )?;
    let before = latest(probe)?;
    let refused0 = before.state.commands_refused;
    let mut k = 0u64;
    let seen = probe.drive(
        Duration::from_millis(100),
        |pr| {
            k += 1;
            window(pr, &here, k - 1)
        },
        |_| false,
    )?;
    let flagged = seen
        .iter()
        .any(|g| g.state.flags & JOINT_STATE_COMMAND_REFUSED != 0);
    let refused = seen.last().map_or(refused0, |g| g.state.commands_refused) - refused0;
    let motion = seen
        .iter()
        .map(|g| {
            let p = q(g, n);
            if p.iter().all(|x| x.is_finite()) {
                max_abs_diff(p, &here)
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max);
    Ok((refused, flagged, motion))
}

/// A refusal clause ([`refusal`] with `bad` and `stream_bad`): the commands are
/// refused, counted and flagged, and the arm does not move on them; `prefix`
/// starts the detail line.
fn refusal_clause(
    probe: &mut Probe,
    arm: &Arm,
    c: Clause,
    prefix: &str,
    bad: impl Fn(&mut Probe, &[f64]) -> pursuit_interface::JointCommand,
    stream_bad: bool,
) -> Result<Clause> {
    refusal_verdict(probe, arm, c, prefix, |pr, here, k| {
        (stream_bad || k == 0).then(|| bad(pr, here))
    })
}

/// [`refusal`] with `window`, judged: at least one refusal counted, COMMAND_REFUSED
/// seen, no motion beyond [`REACHED_RAD`]; `prefix` starts the detail line.
fn refusal_verdict(
    probe: &mut Probe,
    arm: &Arm,
    mut c: Clause,
    prefix: &str,
    window: impl FnMut(&mut Probe, &[f64], u64) -> Option<pursuit_interface::JointCommand>,
) -> Result<Clause> {
    c.limit = ">= 1, COMMAND_REFUSED, motion <= 2e-3 rad".into();
    let (refused, flagged, motion) = refusal(probe, arm, window)?;
    let ok = refused >= 1 && flagged && motion <= REACHED_RAD;
    Ok(c.verdict(
        ok,
        refused as f64,
        format!(
            "{prefix}COMMAND_REFUSED {}; largest motion {motion:.2e} rad",
            if flagged { "seen" } else { "NOT seen" }
        ),
    ))
}

/// §3.2 item 1: a command with NaN targets is refused, counted and flagged, and the
/// arm does not move on it.
pub fn refuses_nan(probe: &mut Probe, arm: &Arm) -> Result<Clause> {
    let c = Clause::new("refuses_nan", "3.2 (1)", "commands_refused");
    let nan = |pr: &mut Probe, here: &[f64]| {
        let mut t = here.to_vec();
        t[0] = f64::NAN;
        pr.command(arm.count(), &t, &vec![0.0; here.len()])
    };
    refusal_clause(probe, arm, c, "", nan, false)
}

/// §3.2 item 1, §5: commands of the next protocol version toward an offset are refused,
/// counted and flagged, and the arm does not move toward them.
pub fn refuses_wrong_version(probe: &mut Probe, arm: &Arm) -> Result<Clause> {
    let c = Clause::new("refuses_wrong_version", "3.2 (1), 5", "commands_refused");
    let version = pursuit_interface::PROTOCOL_VERSION + 1;
    let other = |pr: &mut Probe, here: &[f64]| {
        let t = offset_target(arm, here, 0.1);
        let mut cmd = pr.command(arm.count(), &t, &vec![0.0; here.len()]);
        cmd.header.protocol_version = version;
        cmd
    };
    let prefix = format!("version {version} commands; ");
    refusal_clause(probe, arm, c, &prefix, other, true)
}

/// How far ahead of the clock the `refuses_future_stamp` commands are stamped: well
/// beyond the 1 ms tolerance of 2.2, ns.
pub const FUTURE_LEAD_NS: u64 = 5_000_000;

/// §2.2, §3.2 (1): commands stamped 5 ms ahead of the clock (beyond the 1 ms
/// tolerance) toward an offset: refused, counted, flagged, no motion.
pub fn refuses_future_stamp(probe: &mut Probe, arm: &Arm) -> Result<Clause> {
    let c = Clause::new("refuses_future_stamp", "2.2, 3.2 (1)", "commands_refused");
    let ahead = |pr: &mut Probe, here: &[f64]| {
        let t = offset_target(arm, here, 0.1);
        let mut cmd = pr.command(arm.count(), &t, &vec![0.0; here.len()]);
        cmd.header.stamp_ns += FUTURE_LEAD_NS;
        cmd
    };
    let prefix = format!("commands stamped {} ms ahead; ", FUTURE_LEAD_NS / 1_000_000);
    refusal_clause(probe, arm, c, &prefix, ahead, true)
}

/// The source id the `refuses_second_commander` clause's intruder uses: the probe's
/// own (its pid) with the top bit flipped, so never the probe's and never 0.
fn intruder(pid: u32) -> u32 {
    pid ^ 0x8000_0000
}

/// §3.2 (5): while the probe commands the arm (holding it where it is, every
/// millisecond), valid commands from a second source toward an offset are refused,
/// counted and flagged, and the arm does not move toward them.
pub fn refuses_second_commander(probe: &mut Probe, arm: &Arm) -> Result<Clause> {
    let c = Clause::new("refuses_second_commander", "3.2 (5)", "commands_refused");
    // Alternate: ours (the commander, never silent for more than 2 ms) and the
    // intruder's, toward the offset.
    let window = |pr: &mut Probe, here: &[f64], k: u64| {
        let zeros = vec![0.0; here.len()];
        if k % 2 == 1 {
            return Some(pr.command(arm.count(), here, &zeros));
        }
        let mut cmd = pr.command(arm.count(), &offset_target(arm, here, 0.1), &zeros);
        cmd.header.source_id = intruder(cmd.header.source_id);
        Some(cmd)
    };
    refusal_verdict(
        probe,
        arm,
        c,
        "a second source's commands between ours; ",
        window,
    )
}

/// §3.2 (3): before its first command a plant holds still with `HOLDING_WATCHDOG`.
/// Judged on the states of the first window, when none echoes a command yet (a plant
/// commanded before, e.g. by an earlier check, cannot show it: restart it).
pub fn holds_before_first_command(states: &[Got]) -> Clause {
    let mut c = Clause::new(
        "holds_before_first_command",
        "3.2 (3)",
        "states not holding",
    );
    c.limit = "0 (HOLDING_WATCHDOG set, velocity 0, while no command was applied)".into();
    let fresh: Vec<&Got> = states
        .iter()
        .filter(|g| g.state.last_command_sequence == 0)
        .collect();
    if fresh.is_empty() {
        let passed = !states.is_empty();
        return c.verdict(
            passed,
            0.0,
            "not observable: the plant has applied a command before (restart it to check this clause)".into(),
        );
    }
    let n = (states[0].state.joint_count as usize).min(MAX_JOINTS);
    let bad = fresh
        .iter()
        .filter(|g| {
            g.state.flags & JOINT_STATE_HOLDING_WATCHDOG == 0
                || g.state.velocity_rad_s[..n].iter().any(|v| *v != 0.0)
        })
        .count();
    let detail = format!(
        "{} of {} states before any command lack HOLDING_WATCHDOG or report motion",
        bad,
        fresh.len()
    );
    c.verdict(bad == 0, bad as f64, detail)
}

/// §3.2 item 2: a target beyond the nearest limit with feedforward beyond the speed
/// limit: both clamp flags set, the joint stops at the limit and never passes it.
pub fn clamps(probe: &mut Probe, arm: &Arm) -> Result<Clause> {
    let mut c = Clause::new("clamps_limits", "3.2 (2)", "rad past the limit");
    c.limit = "<= 1e-9 rad past, reaches the limit, POSITION_CLAMPED and VELOCITY_CLAMPED".into();
    let start = latest(probe)?;
    let n = arm.n;
    let from = q(&start, n).to_vec();
    // The joint and side nearest (in time) to a limit.
    let mut best = (0, 1.0, f64::MAX);
    for i in 0..n {
        for (dir, room) in [(1.0, arm.max[i] - from[i]), (-1.0, from[i] - arm.min[i])] {
            let t = room.max(0.0) / arm.vmax[i];
            if t < best.2 {
                best = (i, dir, t);
            }
        }
    }
    let (j, dir, t) = best;
    let limit = if dir > 0.0 { arm.max[j] } else { arm.min[j] };
    let angle_cap = ValidationParams::default().max_abs_angle_rad - 1e-3;
    let beyond = (limit + dir * 0.5).clamp(-angle_cap, angle_cap);
    let speed_cap = ValidationParams::default().max_abs_joint_velocity_rad_s;
    let v_over = (2.0 * arm.vmax[j]).min(speed_cap);
    if (beyond - limit) * dir <= 0.0 || v_over <= arm.vmax[j] {
        return Ok(c.fail(
            f64::NAN,
            format!("joint {j}: no valid command lies beyond its limit {limit}"),
        ));
    }
    let mut target = from.clone();
    target[j] = beyond;
    let mut vel = vec![0.0; n];
    vel[j] = dir * v_over;
    let wait = (t + LAG_ALLOWANCE_S).min(MAX_WAIT_S);
    let mut flags = 0u32;
    let mut past = 0.0f64;
    let seen = probe.drive(
        Duration::from_secs_f64(wait),
        |pr| Some(pr.command(arm.count(), &target, &vel)),
        |g| {
            flags |= g.state.flags;
            past = past.max((g.state.position_rad[j] - limit) * dir);
            false
        },
    )?;
    let Some(end) = seen.last() else {
        return Ok(c.fail(f64::NAN, "no joint state while commanding".into()));
    };
    let gap = (limit - end.state.position_rad[j]).abs();
    let pc = flags & JOINT_STATE_POSITION_CLAMPED != 0;
    let vc = flags & JOINT_STATE_VELOCITY_CLAMPED != 0;
    let ok = pc && vc && past <= 1e-9 && gap <= REACHED_RAD;
    Ok(c.verdict(
        ok,
        past.max(0.0),
        format!(
            "joint {j} commanded to {beyond:.3} rad at {:.2} rad/s (limits {limit:.3} rad, {:.2} rad/s): ended {gap:.2e} rad from the limit; POSITION_CLAMPED {}, VELOCITY_CLAMPED {}",
            dir * v_over,
            arm.vmax[j],
            if pc { "seen" } else { "NOT seen" },
            if vc { "seen" } else { "NOT seen" }
        ),
    ))
}
