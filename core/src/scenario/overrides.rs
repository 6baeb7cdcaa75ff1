//! `--set KEY=VALUE`: one scenario key overridden by its dotted path.
//!
//! - `KEY` is a dotted path into the scenario file: `planner.prediction`,
//!   `controller.ee_avoidance`, `sensor.noise_mm`, and array elements by index:
//!   `obstacles[2].radius_mm`, `arm.initial_rad[0]`. Missing tables on the way are
//!   created (`planner.observe_s` works on a file without `[planner]`); a missing
//!   array element is an error naming the array's length.
//! - `VALUE` is parsed as a TOML value (`false`, `1.5`, `[0.1, 0.2]`,
//!   `{ kind = "static", at_mm = [0, 400] }`); text that is not a TOML value is taken
//!   as a string, so `controller.ee_avoidance=apf` needs no quotes.
//! - The result is deserialised and validated exactly like a file, and an error
//!   caused by an override names its key.

use toml::{Table, Value};

/// One `KEY=VALUE` override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The dotted key as given.
    pub key: String,
    /// The parsed path.
    path: Vec<Step>,
    /// The value.
    pub value: Value,
}

#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// Why an override could not be parsed or applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverrideError {
    /// No `=` in the argument.
    #[error("--set {given:?}: expected KEY=VALUE")]
    NoEquals {
        /// The argument.
        given: String,
    },
    /// The key is empty or malformed (an empty segment, a bad index).
    #[error("--set {key}: {reason}")]
    BadKey {
        /// The key.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The path runs through something that is not a table or array.
    #[error("--set {key}: `{at}` is a {found}, not a table or an array")]
    NotAContainer {
        /// The key.
        key: String,
        /// The part of the path that is not a container.
        at: String,
        /// What it is (`string`, `float`, ...).
        found: &'static str,
    },
    /// An array index past the end.
    #[error("--set {key}: `{at}` has {len} elements, there is no index {index}")]
    NoSuchElement {
        /// The key.
        key: String,
        /// The array's path.
        at: String,
        /// Its length.
        len: usize,
        /// The index asked for.
        index: usize,
    },
}

impl Override {
    /// Parses `KEY=VALUE`.
    pub fn parse(arg: &str) -> Result<Self, OverrideError> {
        let Some((key, raw)) = arg.split_once('=') else {
            return Err(OverrideError::NoEquals {
                given: arg.to_owned(),
            });
        };
        let key = key.trim();
        let path = parse_path(key)?;
        Ok(Self {
            key: key.to_owned(),
            path,
            value: parse_value(raw.trim()),
        })
    }

    /// Writes the value into the TOML document `root` (a table).
    pub fn apply(&self, root: &mut Value) -> Result<(), OverrideError> {
        let key = &self.key;
        let (last, inner) = self
            .path
            .split_last()
            .ok_or_else(|| bad(key, "empty key"))?;
        let mut here = root;
        let mut at = String::new();
        for (i, step) in inner.iter().enumerate() {
            let next_is_index = matches!(self.path[i + 1], Step::Index(_));
            here = descend(here, step, next_is_index, key, &mut at)?;
        }
        match (last, here) {
            (Step::Key(k), Value::Table(t)) => {
                t.insert(k.clone(), self.value.clone());
                Ok(())
            }
            (Step::Index(idx), Value::Array(a)) => {
                let len = a.len();
                match a.get_mut(*idx) {
                    Some(slot) => {
                        *slot = self.value.clone();
                        Ok(())
                    }
                    None => Err(OverrideError::NoSuchElement {
                        key: key.clone(),
                        at,
                        len,
                        index: *idx,
                    }),
                }
            }
            (_, v) => Err(OverrideError::NotAContainer {
                key: key.clone(),
                at: if at.is_empty() {
                    "the scenario".to_owned()
                } else {
                    at
                },
                found: v.type_str(),
            }),
        }
    }
}

/// Applies `overrides` in order to the TOML document `doc`.
pub fn apply_all(doc: &mut Table, overrides: &[Override]) -> Result<(), OverrideError> {
    let mut root = Value::Table(std::mem::take(doc));
    let r = overrides.iter().try_for_each(|o| o.apply(&mut root));
    if let Value::Table(t) = root {
        *doc = t;
    }
    r
}

fn bad(key: &str, reason: &str) -> OverrideError {
    OverrideError::BadKey {
        key: key.to_owned(),
        reason: reason.to_owned(),
    }
}

fn parse_path(key: &str) -> Result<Vec<Step>, OverrideError> {
    if key.is_empty() {
        return Err(bad(key, "empty key"));
    }
    let mut out = Vec::new();
    for seg in key.split('.') {
        let (name, mut rest) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        if name.is_empty() {
            return Err(bad(key, "empty segment in the dotted path"));
        }
        if !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(bad(key, &format!("`{name}` is not a bare TOML key")));
        }
        out.push(Step::Key(name.to_owned()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .ok_or_else(|| bad(key, "unclosed `[` in the path"))?;
            let idx: usize = rest[1..close]
                .trim()
                .parse()
                .map_err(|_| bad(key, &format!("`{}` is not an index", &rest[1..close])))?;
            out.push(Step::Index(idx));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad(key, "expected `.` or `[` after `]`"));
            }
        }
    }
    Ok(out)
}

fn parse_value(raw: &str) -> Value {
    let doc = format!("v = {raw}");
    match doc.parse::<Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| Value::String(raw.to_owned())),
        Err(_) => Value::String(raw.to_owned()),
    }
}

fn descend<'a>(
    here: &'a mut Value,
    step: &Step,
    next_is_index: bool,
    key: &str,
    at: &mut String,
) -> Result<&'a mut Value, OverrideError> {
    let found = here.type_str();
    let shown = if at.is_empty() {
        "the scenario".to_owned()
    } else {
        at.clone()
    };
    match (step, here) {
        (Step::Key(k), Value::Table(t)) => {
            if !at.is_empty() {
                at.push('.');
            }
            at.push_str(k);
            Ok(t.entry(k.clone()).or_insert_with(|| {
                if next_is_index {
                    Value::Array(Vec::new())
                } else {
                    Value::Table(Table::new())
                }
            }))
        }
        (Step::Index(i), Value::Array(a)) => {
            let len = a.len();
            let here_at = at.clone();
            at.push_str(&format!("[{i}]"));
            a.get_mut(*i).ok_or(OverrideError::NoSuchElement {
                key: key.to_owned(),
                at: here_at,
                len,
                index: *i,
            })
        }
        _ => Err(OverrideError::NotAContainer {
            key: key.to_owned(),
            at: shown,
            found,
        }),
    }
}
