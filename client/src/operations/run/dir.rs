//! The run directory: its default name and its listing.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// Where runs go by default, relative to the working directory.
pub const RUNS_DIR: &str = "runs";

/// `YYYYmmdd-HHMMSS` (UTC) of `unix_s` seconds since 1970.
pub fn utc_stamp(unix_s: u64) -> String {
    // Days to civil date: H. Hinnant, "chrono-Compatible Low-Level Date Algorithms".
    let days = (unix_s / 86_400) as i64;
    let sod = unix_s % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        sod / 3600,
        sod % 3600 / 60,
        sod % 60
    )
}

/// `runs/<scenario>-<UTC timestamp>`, with `-2`, `-3`, .. appended when taken.
pub fn default_run_dir(scenario: &str) -> PathBuf {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let base = Path::new(RUNS_DIR).join(format!("{scenario}-{}", utc_stamp(now)));
    let mut dir = base.clone();
    let mut k = 2;
    while dir.exists() {
        dir = PathBuf::from(format!("{}-{k}", base.display()));
        k += 1;
    }
    dir
}

/// Every file under `dir`, relative to it, sorted.
pub fn list_files(dir: &Path) -> Result<Vec<String>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in
            std::fs::read_dir(&d).with_context(|| format!("cannot list {}", d.display()))?
        {
            let entry = entry.with_context(|| format!("cannot list {}", d.display()))?;
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if let Ok(rel) = path.strip_prefix(dir) {
                out.push(rel.display().to_string());
            }
        }
    }
    out.sort();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamps_of_known_instants() {
        assert_eq!(utc_stamp(0), "19700101-000000");
        assert_eq!(utc_stamp(951_782_400), "20000229-000000");
        assert_eq!(utc_stamp(1_700_000_000), "20231114-221320");
        assert_eq!(utc_stamp(4_102_444_799), "20991231-235959");
    }

    #[test]
    fn listing_is_recursive_relative_and_sorted() {
        let d = std::env::temp_dir().join(format!("pursuit-dir-{}", std::process::id()));
        std::fs::create_dir_all(d.join("stats")).expect("dirs");
        for f in ["b.csv", "a.json", "stats/x.hgrm"] {
            std::fs::write(d.join(f), "x").expect("write");
        }
        assert_eq!(
            list_files(&d).expect("list"),
            vec!["a.json", "b.csv", "stats/x.hgrm"]
        );
        std::fs::remove_dir_all(&d).expect("cleanup");
    }
}
