//! One `[rt]` table for every process, and the one TOML error locator every config
//! file of Pursuit uses.
//!
//! `[rt]` keys (the same in `config/daemon.toml` and `config/plant.toml`; each
//! process has its own defaults, [`RtSettings::daemon`] and [`RtSettings::plant`]):
//!
//! | key | unit | daemon | plant | values |
//! |---|---|---|---|---|
//! | `mlock` | | `true` | `false` | `true`, `false` |
//! | `fifo_priority` | | 80 | `"none"` | 1..=99, or `"none"` (stay `SCHED_OTHER`) |
//! | `cpus` | CPU numbers | `"auto"` | `"none"` | `"auto"`, `"none"` or a non-empty list, each <= 1023 |
//! | `process_cpus` | CPU numbers | `"auto"` | `"auto"` | as `cpus` |
//! | `keep_awake` | | `true` | `false` | `true`, `false` |
//! | `timer_slack_ns` | ns | 1 | 1 | 1..=10000000, or `"default"` (the kernel's 50 us) |
//!
//! `cpus` pins the process's real-time thread (the daemon's control thread, a
//! plant's arm thread), `process_cpus` every other thread; `"auto"` is resolved by
//! [`crate::cpus::Layout::resolve`]. `keep_awake` runs a `SCHED_IDLE` spinner on the
//! real-time thread's CPUs when they are pinned ([`crate::cpus::KeepAwake`]).

use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Unexpected, Visitor};

use crate::rt::{FIFO_MAX_PRIORITY, FIFO_MIN_PRIORITY, RtConfig};

/// Largest timer slack `[rt] timer_slack_ns` accepts, ns (10 ms).
pub const MAX_TIMER_SLACK_NS: u64 = 10_000_000;

/// Lowest control rate the daemon accepts (`rate_hz`, `--rate`), Hz. Here, not in the
/// daemon, so that `pursuit run` checks the same range before it starts anything.
pub const DAEMON_MIN_RATE_HZ: f64 = 100.0;
/// Highest control rate the daemon accepts, Hz (see [`DAEMON_MIN_RATE_HZ`]).
pub const DAEMON_MAX_RATE_HZ: f64 = 10_000.0;

/// Largest CPU number accepted in a CPU list (the size of a Linux CPU set).
pub const MAX_CPU: usize = 1023;

/// A CPU setting as written in a config file: `"auto"`, `"none"` or a list such
/// as `[1]`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum CpuChoice {
    /// Decided at start-up from the CPUs the process may use (see [`Layout::auto`]).
    #[default]
    Auto,
    /// No pinning.
    None,
    /// Exactly these CPUs.
    List(Vec<usize>),
}

impl CpuChoice {
    /// Checks a list: non-empty, each CPU at most [`MAX_CPU`]. Returns the reason.
    pub fn check(&self) -> Result<(), String> {
        match self {
            Self::List(l) if l.is_empty() => {
                Err("an empty list pins to nothing; write \"none\" for no pinning".into())
            }
            Self::List(l) => match l.iter().find(|&&c| c > MAX_CPU) {
                Some(c) => Err(format!("CPU {c} is above {MAX_CPU}")),
                None => Ok(()),
            },
            _ => Ok(()),
        }
    }
}

impl<'de> Deserialize<'de> for CpuChoice {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = CpuChoice;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("\"auto\", \"none\" or a list of CPU numbers such as [1]")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<CpuChoice, E> {
                match v {
                    "auto" => Ok(CpuChoice::Auto),
                    "none" => Ok(CpuChoice::None),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<CpuChoice, A::Error> {
                let mut l = Vec::new();
                while let Some(c) = seq.next_element::<usize>()? {
                    l.push(c);
                }
                Ok(CpuChoice::List(l))
            }
        }
        d.deserialize_any(V)
    }
}

/// `rt.fifo_priority` as written: a `SCHED_FIFO` priority or `"none"` (stay
/// `SCHED_OTHER`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FifoSetting(pub Option<i64>);

impl<'de> Deserialize<'de> for FifoSetting {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(IntOrWord {
            word: "none",
            expecting: "an integer priority 1..=99 or \"none\"",
        })
        .map(FifoSetting)
    }
}

/// `rt.timer_slack_ns` as written: a slack in ns or `"default"` (leave the kernel's
/// 50 us).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SlackSetting(pub Option<i64>);

impl<'de> Deserialize<'de> for SlackSetting {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(IntOrWord {
            word: "default",
            expecting: "an integer number of ns 1..=10000000 or \"default\"",
        })
        .map(SlackSetting)
    }
}

/// Accepts an integer (`Some`) or one fixed word (`None`).
struct IntOrWord {
    word: &'static str,
    expecting: &'static str,
}

impl Visitor<'_> for IntOrWord {
    type Value = Option<i64>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.expecting)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        Ok(Some(v))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        i64::try_from(v)
            .map(Some)
            .map_err(|_| E::invalid_value(Unexpected::Unsigned(v), &self))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        if v == self.word {
            Ok(None)
        } else {
            Err(E::invalid_value(Unexpected::Str(v), &self))
        }
    }
}

/// `[rt]` as written: every key optional; [`RtSection::resolve`] fills in a
/// process's defaults and checks the ranges.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RtSection {
    /// `mlock`: lock all memory (`mlockall`).
    pub mlock: Option<bool>,
    /// `fifo_priority`: `SCHED_FIFO` priority of the real-time thread, or `"none"`.
    pub fifo_priority: Option<FifoSetting>,
    /// `cpus`: CPUs of the real-time thread.
    pub cpus: Option<CpuChoice>,
    /// `process_cpus`: CPUs of every other thread.
    pub process_cpus: Option<CpuChoice>,
    /// `keep_awake`: a `SCHED_IDLE` spinner on the real-time thread's CPUs.
    pub keep_awake: Option<bool>,
    /// `timer_slack_ns`: timer slack of the real-time thread, or `"default"`.
    pub timer_slack_ns: Option<SlackSetting>,
}

/// A key of a config file that was refused, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("key `{key}`: {reason}")]
pub struct KeyError {
    /// Dotted key, e.g. `rt.fifo_priority`.
    pub key: String,
    /// What is wrong with it, with the numbers.
    pub reason: String,
}

impl KeyError {
    /// `key` refused for `reason`.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            reason: reason.into(),
        }
    }
}

/// The checked `[rt]` settings of one process.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtSettings {
    /// Lock all memory (`mlockall`).
    pub mlock: bool,
    /// `SCHED_FIFO` priority of the real-time thread; `None`: `SCHED_OTHER`.
    pub fifo_priority: Option<i32>,
    /// CPUs of the real-time thread, as written (resolved at start-up).
    pub cpus: CpuChoice,
    /// CPUs of every other thread, as written (resolved at start-up).
    pub process_cpus: CpuChoice,
    /// Keep the real-time thread's CPUs awake (only when they are pinned).
    pub keep_awake: bool,
    /// Timer slack of the real-time thread, ns; `None`: the kernel's default.
    pub timer_slack_ns: Option<u64>,
}

impl RtSettings {
    /// The daemon's defaults: everything on (mlock, FIFO 80, the last CPU for the
    /// control thread, kept awake, 1 ns slack).
    pub fn daemon() -> Self {
        Self {
            mlock: true,
            fifo_priority: Some(80),
            cpus: CpuChoice::Auto,
            process_cpus: CpuChoice::Auto,
            keep_awake: true,
            timer_slack_ns: Some(1),
        }
    }

    /// A plant's defaults: only what costs nothing (off the daemon's control CPU,
    /// 1 ns slack); `config/plant.toml` turns on mlock and FIFO 70.
    pub fn plant() -> Self {
        Self {
            mlock: false,
            fifo_priority: None,
            cpus: CpuChoice::None,
            process_cpus: CpuChoice::Auto,
            keep_awake: false,
            timer_slack_ns: Some(1),
        }
    }

    /// What [`crate::rt::apply`] should do on the real-time thread, pinned to `cpus`
    /// (the resolved `cpus`, see [`crate::cpus::Layout::resolve`]).
    pub fn thread_config(&self, cpus: Option<Vec<usize>>) -> RtConfig {
        RtConfig {
            mlock: self.mlock,
            fifo_priority: self.fifo_priority,
            cpus,
            timer_slack_ns: self.timer_slack_ns,
        }
    }
}

impl RtSection {
    /// The settings: what is written, `defaults` for the rest; every value checked.
    /// Errors name the key with its table (`rt.cpus`).
    pub fn resolve(&self, defaults: RtSettings) -> Result<RtSettings, KeyError> {
        let fifo_priority = match self.fifo_priority {
            None => defaults.fifo_priority,
            Some(FifoSetting(None)) => None,
            Some(FifoSetting(Some(p)))
                if (i64::from(FIFO_MIN_PRIORITY)..=i64::from(FIFO_MAX_PRIORITY)).contains(&p) =>
            {
                Some(p as i32)
            }
            Some(FifoSetting(Some(p))) => {
                return Err(KeyError::new(
                    "rt.fifo_priority",
                    format!(
                        "{p} is outside {FIFO_MIN_PRIORITY}..={FIFO_MAX_PRIORITY} (or use \"none\")"
                    ),
                ));
            }
        };
        let timer_slack_ns = match self.timer_slack_ns {
            None => defaults.timer_slack_ns,
            Some(SlackSetting(None)) => None,
            Some(SlackSetting(Some(ns))) if (1..=MAX_TIMER_SLACK_NS as i64).contains(&ns) => {
                Some(ns as u64)
            }
            Some(SlackSetting(Some(ns))) => {
                return Err(KeyError::new(
                    "rt.timer_slack_ns",
                    format!(
                        "{ns} ns is outside 1..={MAX_TIMER_SLACK_NS} ns (or use \"default\" for the kernel's own)"
                    ),
                ));
            }
        };
        let cpus = self.cpus.clone().unwrap_or(defaults.cpus);
        cpus.check().map_err(|r| KeyError::new("rt.cpus", r))?;
        let process_cpus = self.process_cpus.clone().unwrap_or(defaults.process_cpus);
        process_cpus
            .check()
            .map_err(|r| KeyError::new("rt.process_cpus", r))?;
        Ok(RtSettings {
            mlock: self.mlock.unwrap_or(defaults.mlock),
            fifo_priority,
            cpus,
            process_cpus,
            keep_awake: self.keep_awake.unwrap_or(defaults.keep_awake),
            timer_slack_ns,
        })
    }
}

/// A TOML parse or schema error, located: the dotted key it is about (when the
/// error points into a `key = value` line or a table header) and its line and column
/// (1-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TomlError {
    /// The dotted key with its table (`rt.fifo_priority`, `obstacles.radius_mm`).
    pub key: Option<String>,
    /// The parser's message, without its quote of the line.
    pub message: String,
    /// Line and column of the error, when it has a position.
    pub position: Option<(usize, usize)>,
    /// The parser's whole message (it quotes the line), for errors with no key.
    pub full: String,
}

impl TomlError {
    /// Locates `e`, an error in parsing `text`.
    pub fn of(text: &str, e: &toml::de::Error) -> Self {
        let start = e.span().map(|s| s.start.min(text.len()));
        Self {
            key: start.and_then(|s| key_at(text, s)),
            message: e.message().trim().to_owned(),
            position: start.map(|s| line_column(text, s)),
            full: e.to_string().trim_end().to_owned(),
        }
    }
}

impl fmt::Display for TomlError {
    /// "key `arm.rate_hz`: invalid type: ... (line 2, column 11)", or the parser's
    /// own message when the error is about no key.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.key, self.position) {
            (Some(k), Some((line, column))) => write!(
                f,
                "key `{k}`: {} (line {line}, column {column})",
                self.message
            ),
            (Some(k), None) => write!(f, "key `{k}`: {}", self.message),
            (None, _) => f.write_str(&self.full),
        }
    }
}

fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// 1-based line and column (in bytes) of byte `offset` of `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..floor_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// The name of a table header line (`[rt]` -> `rt`, `[[obstacles]]` -> `obstacles`),
/// or `None` when `line` is not one (an array value that starts with `[` is not).
fn header(line: &str) -> Option<String> {
    let l = line.trim();
    let inner = l.strip_prefix("[[").or_else(|| l.strip_prefix('['))?;
    let end = inner.find(']')?;
    let rest = inner[end..].trim_start_matches(']').trim();
    let name = inner[..end].trim();
    let is_key = |c: char| c.is_ascii_alphanumeric() || "_-.\" ".contains(c);
    (!name.is_empty() && name.chars().all(is_key) && (rest.is_empty() || rest.starts_with('#')))
        .then(|| name.replace(['"', ' '], ""))
}

/// The key of a `key = value` line (unquoted), or `None`.
fn line_key(line: &str) -> Option<&str> {
    let l = line.trim_start();
    if l.starts_with('#') || l.starts_with('[') {
        return None;
    }
    let (lhs, _) = l.split_once('=')?;
    let key = lhs.trim().trim_matches('"');
    (!key.is_empty()).then_some(key)
}

/// The dotted key an error at byte `offset` of `text` is about: the key of the
/// `key = value` line holding it (or, inside a value spread over several lines, of
/// the line that starts it), prefixed by the table it sits in; the table itself when
/// the offset is on a table header. `None` when it is about no key.
pub fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = floor_boundary(text, offset);
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let mut lines = std::iter::once(text[line_start..].lines().next().unwrap_or(""))
        .chain(text[..line_start].lines().rev());
    let key = loop {
        let line = lines.next()?;
        if let Some(table) = header(line) {
            // On a header (or above every key of the value): the table itself.
            return Some(table);
        }
        if let Some(k) = line_key(line) {
            break k;
        }
    };
    Some(match lines.find_map(header) {
        Some(t) => format!("{t}.{key}"),
        None => key.to_owned(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    struct T {
        cpus: CpuChoice,
    }

    fn parse_cpus(s: &str) -> Result<CpuChoice, String> {
        toml::from_str::<T>(s)
            .map(|t| t.cpus)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn parses_words_and_lists_and_names_what_it_expected() {
        assert_eq!(parse_cpus("cpus = \"auto\""), Ok(CpuChoice::Auto));
        assert_eq!(parse_cpus("cpus = \"none\""), Ok(CpuChoice::None));
        assert_eq!(parse_cpus("cpus = [1, 3]"), Ok(CpuChoice::List(vec![1, 3])));
        for bad in [
            "cpus = \"all\"",
            "cpus = 1",
            "cpus = [-1]",
            "cpus = [\"a\"]",
        ] {
            let e = parse_cpus(bad).expect_err(bad);
            assert!(!e.is_empty(), "{bad}");
        }
        assert!(
            parse_cpus("cpus = \"all\"")
                .expect_err("word")
                .contains("\"auto\", \"none\"")
        );
        assert!(CpuChoice::List(vec![]).check().is_err());
        assert!(CpuChoice::List(vec![MAX_CPU + 1]).check().is_err());
        assert!(CpuChoice::List(vec![0, MAX_CPU]).check().is_ok());
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct File {
        #[serde(default)]
        rate_hz: Option<f64>,
        #[serde(default)]
        rt: RtSection,
    }

    fn parse(text: &str) -> Result<RtSettings, String> {
        let f: File = toml::from_str(text).map_err(|e| TomlError::of(text, &e).to_string())?;
        let _ = f.rate_hz;
        f.rt.resolve(RtSettings::daemon())
            .map_err(|e| e.to_string())
    }

    #[test]
    fn missing_keys_take_the_process_defaults() {
        assert_eq!(parse(""), Ok(RtSettings::daemon()));
        let f: File = toml::from_str("[rt]\nmlock = true\n").expect("valid");
        let p = f.rt.resolve(RtSettings::plant()).expect("valid");
        assert_eq!(
            p,
            RtSettings {
                mlock: true,
                ..RtSettings::plant()
            }
        );
    }

    #[test]
    fn words_and_numbers_are_read() {
        let s = parse(
            "[rt]\nmlock = false\nfifo_priority = \"none\"\ncpus = [1]\nprocess_cpus = \"none\"\n\
             keep_awake = false\ntimer_slack_ns = \"default\"\n",
        )
        .expect("valid");
        assert_eq!(
            s,
            RtSettings {
                mlock: false,
                fifo_priority: None,
                cpus: CpuChoice::List(vec![1]),
                process_cpus: CpuChoice::None,
                keep_awake: false,
                timer_slack_ns: None,
            }
        );
        let s = parse("[rt]\nfifo_priority = 70\ntimer_slack_ns = 500\n").expect("valid");
        assert_eq!((s.fifo_priority, s.timer_slack_ns), (Some(70), Some(500)));
        assert_eq!(
            s.thread_config(Some(vec![0])),
            RtConfig {
                mlock: true,
                fifo_priority: Some(70),
                cpus: Some(vec![0]),
                timer_slack_ns: Some(500),
            }
        );
    }

    #[test]
    fn refusals_name_the_key_and_the_range() {
        for (text, key, reason) in [
            ("[rt]\nfifo_priority = 0", "rt.fifo_priority", "1..=99"),
            ("[rt]\nfifo_priority = 100", "rt.fifo_priority", "\"none\""),
            (
                "[rt]\ntimer_slack_ns = 0",
                "rt.timer_slack_ns",
                "\"default\"",
            ),
            (
                "[rt]\ntimer_slack_ns = 20000000",
                "rt.timer_slack_ns",
                "10000000",
            ),
            ("[rt]\ncpus = []", "rt.cpus", "\"none\""),
            ("[rt]\nprocess_cpus = [5000]", "rt.process_cpus", "1023"),
            (
                "[rt]\nfifo_priority = \"high\"",
                "rt.fifo_priority",
                "\"none\"",
            ),
            ("[rt]\nmlock = 1", "rt.mlock", "invalid type"),
            ("[rt]\npriority = 5", "rt", "unknown field `priority`"),
        ] {
            let e = parse(text).expect_err(text);
            assert!(
                e.contains(&format!("key `{key}")) && e.contains(reason),
                "{text}: {e}"
            );
        }
    }

    #[test]
    fn key_at_names_the_key_with_its_table() {
        let text = "a = 1\n[rt]\n# c = 2\nmlock = x\n[[obstacles]]\nr = [\n  1,\n  \"x\"]\n";
        let at = |needle: &str| key_at(text, text.find(needle).expect(needle));
        assert_eq!(at("1\n"), Some("a".into()));
        assert_eq!(at("x\n"), Some("rt.mlock".into()));
        assert_eq!(at("[rt]"), Some("rt".into()));
        assert_eq!(
            at("\"x\""),
            Some("obstacles.r".into()),
            "inside a long value"
        );
        assert_eq!(key_at("", 0), None);
        assert_eq!(key_at("= 3", 1), None);
        assert_eq!(
            key_at("x = [\n[1, 2],\n]", 7),
            Some("x".into()),
            "[1, 2] is no header"
        );
        assert_eq!(
            key_at("é = 1", 1),
            Some("é".into()),
            "never inside a character"
        );
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
    }

    #[test]
    fn toml_errors_print_the_key_line_and_column() {
        let text = "[arm]\nrate_hz = \"fast\"\n";
        let e = toml::from_str::<toml::Table>("x = = 1").expect_err("syntax");
        assert_eq!(TomlError::of("x = = 1", &e).key, Some("x".into()));
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Arm {
            arm: ArmT,
        }
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct ArmT {
            rate_hz: f64,
        }
        let e = toml::from_str::<Arm>(text).expect_err("type");
        let shown = TomlError::of(text, &e).to_string();
        assert!(
            shown.starts_with("key `arm.rate_hz`: invalid type: string \"fast\", expected f64")
                && shown.ends_with("(line 2, column 11)"),
            "{shown}"
        );
    }
}
