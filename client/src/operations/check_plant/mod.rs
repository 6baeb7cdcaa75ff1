//! `pursuit check-plant [--json] [--prefix P]`: a conformance check of whatever plant
//! publishes `JointState` under a prefix, clause by clause of docs/interface.md, with
//! no daemon running (it refuses to run next to a live daemon, whose commands would
//! fight its own). Each clause reports pass or fail with the number it measured; the
//! command fails (non-zero exit) when any clause fails.
//!
//! The plant's rate cannot be read from the contract (a `JointState` does not carry
//! it): the declared rate is `--rate-hz` (default: the documented 1 kHz). Likewise the
//! watchdog time is `--watchdog-ms` (documented default 10 ms), plus `--margin-ms`.

pub mod clauses;
pub mod probe;

use std::fmt::Write as _;
use std::time::Duration;

use anyhow::{Result, bail};
use clap::Args;
use pursuit_interface::{DEFAULT_PREFIX, ValidationParams};
use serde_json::{Value, json};

use probe::Probe;
use pursuit_rt::clock::monotonic_ns;

/// How long the check waits for a daemon's status before concluding none runs.
pub const DAEMON_WAIT: Duration = Duration::from_millis(350);
/// How long it waits for the plant's first joint state.
pub const PLANT_WAIT: Duration = Duration::from_secs(3);
/// Window over which the rate, stamps and limits are measured.
pub const RATE_WINDOW: Duration = Duration::from_secs(1);
/// Window over which the plant's descriptions are collected (at least three at the
/// documented 100 ms).
pub const DESCRIPTION_WINDOW: Duration = Duration::from_millis(350);

/// `pursuit check-plant` arguments.
#[derive(Debug, Clone, Args)]
#[command(allow_negative_numbers = true)]
pub struct CheckPlantArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Service prefix of the plant to check.
    #[arg(long, value_name = "P", default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// The plant's declared JointState rate, Hz (docs/interface.md: 1 kHz default).
    #[arg(long, value_name = "HZ", default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// The plant's command watchdog, ms (docs/interface.md: 10 ms default).
    #[arg(long, value_name = "MS", default_value_t = 10.0)]
    pub watchdog_ms: f64,
    /// Allowance on top of the watchdog for the hold to show, ms (two 1 kHz periods,
    /// scheduling and any transport delay).
    #[arg(long, value_name = "MS", default_value_t = 10.0)]
    pub margin_ms: f64,
}

/// What the clauses measure against, from the arguments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckParams {
    /// Declared rate, Hz.
    pub declared_rate_hz: f64,
    /// Accepted relative deviation of the measured rate. Typical 0.1.
    pub rate_tolerance: f64,
    /// Watchdog time, ms. Typical 10.
    pub watchdog_ms: f64,
    /// Margin, ms. Typical 10.
    pub margin_ms: f64,
}

/// One clause's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Clause {
    /// Short name, e.g. `holds_on_silence`.
    pub name: &'static str,
    /// Section(s) of docs/interface.md.
    pub section: &'static str,
    /// Passed?
    pub passed: bool,
    /// The number measured (NaN when there was nothing to measure).
    pub measured: f64,
    /// Its unit.
    pub unit: &'static str,
    /// What passing needs.
    pub limit: String,
    /// What was seen.
    pub detail: String,
}

impl Clause {
    /// A clause not yet judged.
    pub fn new(name: &'static str, section: &'static str, unit: &'static str) -> Self {
        Self {
            name,
            section,
            passed: false,
            measured: f64::NAN,
            unit,
            limit: String::new(),
            detail: String::new(),
        }
    }

    /// Judged.
    pub fn verdict(mut self, passed: bool, measured: f64, detail: String) -> Self {
        self.passed = passed;
        self.measured = measured;
        self.detail = detail;
        self
    }

    /// Failed.
    pub fn fail(self, measured: f64, detail: String) -> Self {
        self.verdict(false, measured, detail)
    }

    fn to_json(&self) -> Value {
        json!({
            "clause": self.name,
            "section": self.section,
            "passed": self.passed,
            "measured": if self.measured.is_finite() { json!(self.measured) } else { Value::Null },
            "unit": self.unit,
            "limit": self.limit,
            "detail": self.detail,
        })
    }
}

/// Runs every clause against the plant under `args.prefix`. Errors when a daemon is
/// live there or no plant answers; otherwise returns the clauses, passed or not.
pub fn check(args: &CheckPlantArgs) -> Result<Vec<Clause>> {
    if !(args.rate_hz.is_finite() && args.rate_hz > 0.0 && args.rate_hz <= 1e5) {
        bail!("--rate-hz {}: must be in (0, 1e5]", args.rate_hz);
    }
    for (name, v) in [
        ("--watchdog-ms", args.watchdog_ms),
        ("--margin-ms", args.margin_ms),
    ] {
        if !(v.is_finite() && (0.0..=10_000.0).contains(&v)) {
            bail!("{name} {v}: must be in [0, 10000]");
        }
    }
    let p = CheckParams {
        declared_rate_hz: args.rate_hz,
        rate_tolerance: 0.1,
        watchdog_ms: args.watchdog_ms,
        margin_ms: args.margin_ms,
    };
    let mut probe = Probe::open(&args.prefix)?;
    if let Some(pid) = probe.live_daemon(DAEMON_WAIT)? {
        bail!(
            "a daemon (pid {pid}) is running under prefix {:?}: check-plant commands the arm itself; stop the daemon first (pursuit stop --prefix {})",
            args.prefix,
            args.prefix
        );
    }
    let vp = ValidationParams::default();
    let t0 = std::time::Instant::now();
    let first = loop {
        if let Some(g) = probe.poll()? {
            if g.state.validate(monotonic_ns(), &vp, None).is_ok() {
                break g;
            }
        }
        if t0.elapsed() > PLANT_WAIT {
            bail!(
                "no valid JointState on {}/joint_state within {:?}: is a plant running under this prefix?{}",
                args.prefix,
                PLANT_WAIT,
                probe
                    .last
                    .map(|g| match g.state.validate(monotonic_ns(), &vp, None) {
                        Err(e) => format!(" (the last one was refused: {e})"),
                        Ok(_) => String::new(),
                    })
                    .unwrap_or_default()
            );
        }
        std::thread::sleep(probe::POLL_PAUSE);
    };
    let arm = clauses::Arm::of(&first.state);
    let window = probe.listen(RATE_WINDOW)?;
    let mut out = vec![
        clauses::rate(&window, &p),
        clauses::stamps_and_sequences(&window),
        clauses::count_and_limits(&window),
        clauses::holds_before_first_command(&window),
        clauses::description(&probe.descriptions(DESCRIPTION_WINDOW)?, &arm),
    ];
    out.push(clauses::follows(&mut probe, &arm)?);
    out.push(clauses::holds(&mut probe, &arm, &p)?);
    out.push(clauses::refuses_nan(&mut probe, &arm)?);
    out.push(clauses::clamps(&mut probe, &arm)?);
    out.push(clauses::refuses_wrong_version(&mut probe, &arm)?);
    out.push(clauses::refuses_future_stamp(&mut probe, &arm)?);
    out.push(clauses::refuses_second_commander(&mut probe, &arm)?);
    Ok(out)
}

/// The report: a table, or one JSON object `{prefix, passed, clauses: [...]}`.
pub fn render(prefix: &str, clauses: &[Clause], as_json: bool) -> String {
    let passed = clauses.iter().all(|c| c.passed);
    if as_json {
        let v = json!({
            "prefix": prefix,
            "passed": passed,
            "failed": clauses.iter().filter(|c| !c.passed).map(|c| c.name).collect::<Vec<_>>(),
            "clauses": clauses.iter().map(Clause::to_json).collect::<Vec<_>>(),
        });
        return format!("{v:#}\n");
    }
    let mut s = format!("check-plant, prefix {prefix} (docs/interface.md)\n");
    for c in clauses {
        let _ = writeln!(
            s,
            "{} {:<24} §{:<12} measured {:>10.3} {:<16} need {}\n     {}",
            if c.passed { "PASS" } else { "FAIL" },
            c.name,
            c.section,
            c.measured,
            c.unit,
            c.limit,
            c.detail
        );
    }
    let _ = writeln!(
        s,
        "{}",
        if passed {
            "all clauses passed".to_string()
        } else {
            format!(
                "FAILED: {}",
                clauses
                    .iter()
                    .filter(|c| !c.passed)
                    .map(|c| c.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    s
}

/// Runs `pursuit check-plant`: prints the report; an error (non-zero exit) naming the
/// failed clauses when any failed.
pub fn execute(args: &CheckPlantArgs) -> Result<()> {
    let clauses = check(args)?;
    print!("{}", render(&args.prefix, &clauses, args.json));
    let failed: Vec<_> = clauses
        .iter()
        .filter(|c| !c.passed)
        .map(|c| c.name)
        .collect();
    if !failed.is_empty() {
        bail!(
            "plant under prefix {:?} failed: {}",
            args.prefix,
            failed.join(", ")
        );
    }
    Ok(())
}
