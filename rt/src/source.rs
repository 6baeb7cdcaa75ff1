//! Where a process's TOML comes from, by one rule for every process: a named source
//! (a scenario: a built-in text by name, else a file by path) handed to the caller's
//! parser, and a config file (the one given, else the default file if there is one,
//! else the built-in defaults). `KEY=VALUE` overrides of a scenario belong to the
//! scenario's own parser (`pursuit_core::scenario::Scenario::from_toml_with`), which
//! the caller passes in as `parse`.
//!
//! ```
//! use pursuit_rt::source::load_named;
//! const BUILTIN: &[(&str, &str)] = &[("small", "size = 1\nname = \"small\"\n")];
//! let parse = |t: &str| toml::from_str::<toml::Table>(t);
//! let plain = load_named("scenario", "small", BUILTIN, parse).expect("built in");
//! assert_eq!(plain["size"].as_integer(), Some(1));
//! ```

use std::path::{Path, PathBuf};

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
    /// The parser refused it.
    #[error("{origin}: {error}")]
    Invalid {
        /// `built-in scenario fig12` or `scenario file PATH`.
        origin: String,
        /// The parser's error (not a `source()`: its text is already in the message).
        error: E,
    },
}

/// Loads the source `name_or_path` of kind `what`: the built-in text of that name in
/// `builtin` if there is one, else the file of that path (an error naming the
/// built-ins when there is neither); parses the text with `parse`.
pub fn load_named<T, E: std::error::Error + 'static>(
    what: &'static str,
    name_or_path: &str,
    builtin: &[(&str, &str)],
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
    parse(&text).map_err(|error| SourceError::Invalid { origin, error })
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

    #[test]
    fn builtin_first_then_files_and_unknown_names_list_the_builtins() {
        let t = load_named("scenario", "one", BUILTIN, table).expect("built in");
        assert_eq!(t["name"].as_str(), Some("one"));
        let dir = std::env::temp_dir().join(format!("pursuit-rt-source-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let file = dir.join("s.toml");
        std::fs::write(&file, "name = \"file\"\n").expect("write");
        let t =
            load_named("scenario", file.to_str().expect("utf-8"), BUILTIN, table).expect("file");
        assert_eq!(t["name"].as_str(), Some("file"));
        // A directory is no scenario file.
        let e = load_named("scenario", dir.to_str().expect("utf-8"), BUILTIN, table)
            .expect_err("a directory");
        assert!(matches!(e, SourceError::NotFound { .. }), "{e}");
        let e = load_named("scenario", "two", BUILTIN, table).expect_err("unknown");
        assert_eq!(
            e.to_string(),
            "no scenario named \"two\" (built-in: one) and no such file"
        );
        std::fs::write(&file, "name = = 1\n").expect("write");
        let e = load_named("scenario", file.to_str().expect("utf-8"), BUILTIN, table)
            .expect_err("bad toml");
        assert!(e.to_string().starts_with("scenario file "), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn parse_errors_name_the_origin() {
        let parse = |t: &str| -> Result<(), toml::de::Error> {
            #[derive(Debug, serde::Deserialize)]
            #[serde(deny_unknown_fields)]
            #[allow(dead_code)]
            struct Strict {
                name: u32,
            }
            toml::from_str::<Strict>(t).map(|_| ())
        };
        let e = load_named("scenario", "one", BUILTIN, parse).expect_err("unknown keys");
        let text = e.to_string();
        assert!(text.starts_with("built-in scenario one: "), "{text}");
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
