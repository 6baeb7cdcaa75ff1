//! Config fuzz (issue 4, "Fuzzing"): arbitrary text and bytes fed to the daemon's
//! config parser (`DaemonConfig::from_toml` and the range checks of `settings`), the
//! plant's (`PlantConfig::from_toml`, which checks ranges too) and the scenario
//! parser (`Scenario::from_toml`) never panic; they return a value or an error. The
//! inputs mix free text, arbitrary bytes (lossily decoded), and valid files with one
//! key replaced by a random value, so the parsers get past the TOML syntax into the
//! range checks.

use std::path::Path;

use proptest::prelude::*;
use pursuit_core::scenario::Scenario;
use pursuitd::config::{DaemonConfig, Overrides};
use sim_plant::PlantConfig;

const DAEMON: &str = include_str!("../config/daemon.toml");
const PLANT: &str = include_str!("../config/plant.toml");
const SCENARIO: &str = include_str!("../config/scenarios/fig12.toml");

fn all_parsers(text: &str) {
    if let Ok(c) = DaemonConfig::from_toml(text, Path::new("fuzz.toml")) {
        let _ = c.settings(Some(Path::new("fuzz.toml")), &Overrides::default());
    }
    let _ = PlantConfig::from_toml(text, "fuzz.toml");
    if let Ok(s) = Scenario::from_toml(text) {
        // A parsed scenario must also build its derived parts without panicking.
        let _ = s.sim_config(0.001);
    }
}

/// A valid file with the value of its `line`-th `key = value` line replaced.
fn spliced(base: &str, line: usize, value: &str) -> String {
    let lines: Vec<&str> = base.lines().collect();
    let keyed: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let l = lines[i].trim_start();
            !l.starts_with('#') && l.contains('=')
        })
        .collect();
    let mut out: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
    if let Some(&i) = keyed.get(line % keyed.len().max(1)) {
        let key = lines[i].split('=').next().unwrap_or("").trim_end();
        out[i] = format!("{key} = {value}");
    }
    out.join("\n")
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:?}")),
        any::<i64>().prop_map(|x| x.to_string()),
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("1e400".to_owned()),
        Just("\"\"".to_owned()),
        Just("[]".to_owned()),
        Just("{}".to_owned()),
        Just("[1e308, -1e308, 0]".to_owned()),
        Just("true".to_owned()),
        "[ -~]{0,20}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        all_parsers(&text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        all_parsers(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn valid_files_with_one_value_spoiled_never_panic(line in 0usize..64, v in value()) {
        all_parsers(&spliced(DAEMON, line, &v));
        all_parsers(&spliced(PLANT, line, &v));
        all_parsers(&spliced(SCENARIO, line, &v));
    }

    #[test]
    fn truncated_valid_files_never_panic(cut in 0usize..2000) {
        for base in [DAEMON, PLANT, SCENARIO] {
            let mut end = cut.min(base.len());
            while !base.is_char_boundary(end) {
                end -= 1;
            }
            all_parsers(&base[..end]);
        }
    }
}

#[test]
fn the_shipped_files_parse() {
    // The generators above start from these: they must be valid, or the spliced
    // cases never reach the range checks.
    let d = DaemonConfig::from_toml(DAEMON, Path::new("config/daemon.toml")).expect("daemon.toml");
    d.settings(Some(Path::new("config/daemon.toml")), &Overrides::default())
        .expect("daemon.toml ranges");
    PlantConfig::from_toml(PLANT, "config/plant.toml").expect("plant.toml");
    Scenario::from_toml(SCENARIO).expect("fig12.toml");
}
