//! Where a process's TOML comes from, by one rule for every process: a named source
//! (a scenario: a built-in text by name, else a file by path) with `KEY=VALUE`
//! overrides applied before it is parsed, and a config file (the one given, else the
//! default file if there is one, else the built-in defaults).
//!
//! ```
//! use pursuit_rt::source::{Override, load_named};
//! const BUILTIN: &[(&str, &str)] = &[("small", "size = 1\nname = \"small\"\n")];
//! let parse = |t: &str| toml::from_str::<toml::Table>(t);
//! let plain = load_named("scenario", "small", BUILTIN, &[], parse).expect("built in");
//! assert_eq!(plain["size"].as_integer(), Some(1));
//! let set: Override = "size=2".parse().expect("KEY=VALUE");
//! let bigger = load_named("scenario", "small", BUILTIN, &[set], parse).expect("built in");
//! assert_eq!(bigger["size"].as_integer(), Some(2));
//! ```

use std::path::{Path, PathBuf};
use std::str::FromStr;

/// One `KEY=VALUE` override of a TOML source: a dotted key (`arm.lengths_mm`,
/// `obstacles.0.radius_mm` for the first `[[obstacles]]`) and a TOML value (`2.5`,
/// `[1, 2]`, `true`, `"text"`; anything that is not a TOML value is taken as a
/// string, so `controller.law=common` works without quotes).
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The dotted key.
    pub key: String,
    /// The value it gets.
    pub value: toml::Value,
}

/// Why a `KEY=VALUE` text is not an override.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("override {text:?}: {reason}")]
pub struct OverrideError {
    /// The text given.
    pub text: String,
    /// What is wrong with it.
    pub reason: String,
}

impl FromStr for Override {
    type Err = OverrideError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |reason: &str| OverrideError {
            text: s.to_owned(),
            reason: reason.to_owned(),
        };
        let (key, value) = s.split_once('=').ok_or_else(|| err("expected KEY=VALUE"))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(err("the key must be a dotted path such as arm.lengths_mm"));
        }
        let value = value.trim();
        let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"));
        Ok(Self {
            key: key.to_owned(),
            value: parsed.unwrap_or_else(|| toml::Value::String(value.to_owned())),
        })
    }
}

/// Why a named source could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SourceError<E: std::error::Error + 'static> {
    /// Neither a built-in name nor an existing file.
    #[error("no {what} named {given:?} (built-in: {known}) and no such file")]
    NotFound {
        /// What kind of source (`scenario`).
        what: &'static str,
        /// What was given.
        given: String,
        /// The built-in names, comma-separated.
        known: String,
    },
    /// The file could not be read.
    #[error("{what} file {}: cannot read it: {source}", path.display())]
    Read {
        /// What kind of source.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An override could not be applied (the text is not TOML, or the key runs
    /// through a value that is not a table or an array).
    #[error("{origin}: {reason}")]
    Override {
        /// `built-in scenario fig12` or `scenario file PATH`.
        origin: String,
        /// What is wrong.
        reason: String,
    },
    /// The parser refused it.
    #[error("{origin}: {error}")]
    Invalid {
        /// `built-in scenario fig12` or `scenario file PATH` (with overrides: `..., with
        /// overrides a=1, b=2`).
        origin: String,
        /// The parser's error (not a `source()`: its text is already in the message).
        error: E,
    },
}

/// Loads the source `name_or_path` of kind `what`: the built-in text of that name in
/// `builtin` if there is one, else the file of that path (an error naming the
/// built-ins when there is neither); applies `overrides` in order; parses the text
/// with `parse`.
pub fn load_named<T, E: std::error::Error + 'static>(
    what: &'static str,
    name_or_path: &str,
    builtin: &[(&str, &str)],
    overrides: &[Override],
    parse: impl FnOnce(&str) -> Result<T, E>,
) -> Result<T, SourceError<E>> {
    let (origin, text) = match builtin.iter().find(|(n, _)| *n == name_or_path) {
        Some((_, text)) => (
            format!("built-in {what} {name_or_path}"),
            (*text).to_owned(),
        ),
        None => {
            let path = Path::new(name_or_path);
            if !path.is_file() {
                return Err(SourceError::NotFound {
                    what,
                    given: name_or_path.to_owned(),
                    known: builtin
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            let text = std::fs::read_to_string(path).map_err(|source| SourceError::Read {
                what,
                path: path.to_path_buf(),
                source,
            })?;
            (format!("{what} file {}", path.display()), text)
        }
    };
    let (origin, text) = if overrides.is_empty() {
        (origin, text)
    } else {
        let text = apply_overrides(&text, overrides).map_err(|reason| SourceError::Override {
            origin: origin.clone(),
            reason,
        })?;
        let list: Vec<String> = overrides
            .iter()
            .map(|o| format!("{}={}", o.key, o.value))
            .collect();
        (
            format!("{origin}, with overrides {}", list.join(", ")),
            text,
        )
    };
    parse(&text).map_err(|error| SourceError::Invalid { origin, error })
}

/// `text` with every override applied, as TOML text again. A key whose tables do
/// not exist yet creates them (the parser then refuses the ones it does not know); a
/// number names an element of an array (`obstacles.0.radius_mm`).
pub fn apply_overrides(text: &str, overrides: &[Override]) -> Result<String, String> {
    let doc: toml::Table =
        toml::from_str(text).map_err(|e| format!("not valid TOML: {}", e.message().trim()))?;
    let mut doc = toml::Value::Table(doc);
    for o in overrides {
        let parts: Vec<&str> = o.key.split('.').collect();
        set(&mut doc, &parts, "", o.value.clone())?;
    }
    toml::to_string(&doc).map_err(|e| format!("cannot write the overridden text: {e}"))
}

/// Sets `parts` (a dotted key split, below the key `done`) of `here` to `value`.
fn set(
    here: &mut toml::Value,
    parts: &[&str],
    done: &str,
    value: toml::Value,
) -> Result<(), String> {
    let Some((first, rest)) = parts.split_first() else {
        *here = value;
        return Ok(());
    };
    let at = if done.is_empty() {
        (*first).to_owned()
    } else {
        format!("{done}.{first}")
    };
    match here {
        toml::Value::Table(t) => {
            let slot = t
                .entry((*first).to_owned())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            set(slot, rest, &at, value)
        }
        toml::Value::Array(items) => {
            let j = first
                .parse::<usize>()
                .map_err(|_| format!("`{done}` is an array: name an element, e.g. {done}.0"))?;
            let n = items.len();
            let item = items
                .get_mut(j)
                .ok_or_else(|| format!("`{done}` has {n} elements, no element {j}"))?;
            if rest.is_empty() {
                return Err(format!("`{at}` names an array element; name a key in it"));
            }
            set(item, rest, &at, value)
        }
        other => Err(format!("`{done}` is a {}, not a table", other.type_str())),
    }
}

/// The config file to read: `explicit` when given (the caller reports it if it
/// cannot be read), else `default` when it is a file, else none (the built-in
/// defaults).
pub fn config_file<'a>(explicit: Option<&'a Path>, default: &'a Path) -> Option<&'a Path> {
    match explicit {
        Some(p) => Some(p),
        None => default.is_file().then_some(default),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BUILTIN: &[(&str, &str)] = &[(
        "one",
        "name = \"one\"\n[arm]\nlengths_mm = [1.0, 2.0]\n[[obstacles]]\nr = 1.0\n[[obstacles]]\nr = 2.0\n",
    )];

    fn table(t: &str) -> Result<toml::Table, toml::de::Error> {
        toml::from_str(t)
    }

    fn ov(s: &str) -> Override {
        s.parse().expect(s)
    }

    #[test]
    fn builtin_first_then_files_and_unknown_names_list_the_builtins() {
        let t = load_named("scenario", "one", BUILTIN, &[], table).expect("built in");
        assert_eq!(t["name"].as_str(), Some("one"));
        let dir = std::env::temp_dir().join(format!("pursuit-rt-source-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let file = dir.join("s.toml");
        std::fs::write(&file, "name = \"file\"\n").expect("write");
        let t = load_named(
            "scenario",
            file.to_str().expect("utf-8"),
            BUILTIN,
            &[],
            table,
        )
        .expect("file");
        assert_eq!(t["name"].as_str(), Some("file"));
        // A directory is no scenario file.
        let e = load_named(
            "scenario",
            dir.to_str().expect("utf-8"),
            BUILTIN,
            &[],
            table,
        )
        .expect_err("a directory");
        assert!(matches!(e, SourceError::NotFound { .. }), "{e}");
        let e = load_named("scenario", "two", BUILTIN, &[], table).expect_err("unknown");
        assert_eq!(
            e.to_string(),
            "no scenario named \"two\" (built-in: one) and no such file"
        );
        std::fs::write(&file, "name = = 1\n").expect("write");
        let e = load_named(
            "scenario",
            file.to_str().expect("utf-8"),
            BUILTIN,
            &[],
            table,
        )
        .expect_err("bad toml");
        assert!(e.to_string().starts_with("scenario file "), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn overrides_set_values_tables_and_array_elements() {
        let sets = [
            ov("arm.lengths_mm = [3.0, 4.0, 5.0]"),
            ov("controller.law=common"),
            ov("obstacles.1.r=7"),
            ov("duration_s=1e3"),
        ];
        let t = load_named("scenario", "one", BUILTIN, &sets, table).expect("overridden");
        assert_eq!(t["arm"]["lengths_mm"].as_array().map(Vec::len), Some(3));
        assert_eq!(t["controller"]["law"].as_str(), Some("common"));
        assert_eq!(t["obstacles"][1]["r"].as_integer(), Some(7));
        assert_eq!(t["obstacles"][0]["r"].as_float(), Some(1.0));
        assert_eq!(t["duration_s"].as_float(), Some(1000.0));
        for (bad, why) in [
            ("obstacles.r=1", "name an element"),
            ("obstacles.5.r=1", "no element 5"),
            ("name.x=1", "not a table"),
            ("obstacles.0=1", "name a key in it"),
        ] {
            let e = load_named("scenario", "one", BUILTIN, &[ov(bad)], table).expect_err(bad);
            assert!(
                e.to_string().contains(why) && e.to_string().contains("built-in scenario one"),
                "{bad}: {e}"
            );
        }
        assert!("no-equals".parse::<Override>().is_err());
        assert!("a..b=1".parse::<Override>().is_err());
        assert!("=1".parse::<Override>().is_err());
    }

    #[test]
    fn parse_errors_name_the_origin_and_the_overrides() {
        let parse = |t: &str| -> Result<(), toml::de::Error> {
            #[derive(Debug, serde::Deserialize)]
            #[serde(deny_unknown_fields)]
            #[allow(dead_code)]
            struct Strict {
                name: u32,
            }
            toml::from_str::<Strict>(t).map(|_| ())
        };
        let e = load_named("scenario", "one", BUILTIN, &[ov("name=2")], parse)
            .expect_err("unknown keys");
        let text = e.to_string();
        assert!(
            text.starts_with("built-in scenario one, with overrides name=2: "),
            "{text}"
        );
    }

    #[test]
    fn config_file_prefers_the_explicit_one_then_an_existing_default() {
        let missing = Path::new("/nonexistent/x.toml");
        assert_eq!(config_file(Some(missing), missing), Some(missing));
        assert_eq!(config_file(None, missing), None);
        let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        assert_eq!(config_file(None, &here), Some(here.as_path()));
        // A directory is not a config file.
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
        assert_eq!(config_file(None, dir), None);
    }
}
