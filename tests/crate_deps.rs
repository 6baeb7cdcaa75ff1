//! Who may use whom among the workspace's crates (issue 11; `docs/architecture.md`,
//! "Crates, and who may use whom"), read from `cargo metadata`: neither `sim-plant`
//! nor `pursuit-client` depends on the daemon `pursuitd` (they share `pursuit-rt`,
//! `pursuit-interface` and `pursuit-plant` instead), and every crate depends on
//! exactly the workspace crates the architecture's table names.

use std::collections::BTreeMap;
use std::process::Command;

/// Each workspace package's normal and build dependencies (dev-dependencies left
/// out: a test may use anything), by name.
fn workspace_deps() -> BTreeMap<String, Vec<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run cargo metadata");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata json");
    let packages = v["packages"].as_array().expect("packages");
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter(|d| d["kind"].as_str() != Some("dev"))
                .map(|d| d["name"].as_str().expect("name").to_string())
                .collect();
            (p["name"].as_str().expect("name").to_string(), deps)
        })
        .collect()
}

/// The table "Crates, and who may use whom" in `docs/architecture.md`: each
/// package and the workspace crates it depends on.
const WHO_USES_WHOM: [(&str, &[&str]); 8] = [
    ("pursuit-core", &[]),
    ("pursuit-interface", &[]),
    ("pursuit-rt", &[]),
    ("pursuit-plant", &["pursuit-interface", "pursuit-rt"]),
    (
        "pursuitd",
        &["pursuit-core", "pursuit-interface", "pursuit-rt"],
    ),
    (
        "sim-plant",
        &[
            "pursuit-core",
            "pursuit-interface",
            "pursuit-plant",
            "pursuit-rt",
        ],
    ),
    (
        "pursuit-record",
        &["pursuit-core", "pursuit-interface", "pursuit-rt"],
    ),
    (
        "pursuit-client",
        &[
            "pursuit-core",
            "pursuit-interface",
            "pursuit-record",
            "pursuit-rt",
        ],
    ),
];

#[test]
fn each_crate_depends_on_the_workspace_crates_the_architecture_names() {
    let deps = workspace_deps();
    for (package, expected) in WHO_USES_WHOM {
        let d = deps
            .get(package)
            .unwrap_or_else(|| panic!("{package} is not in the workspace"));
        let mut ours: Vec<&str> = d
            .iter()
            .map(String::as_str)
            .filter(|n| deps.contains_key(*n))
            .collect();
        ours.sort_unstable();
        ours.dedup();
        assert_eq!(ours, expected, "{package}'s workspace dependencies");
    }
}

#[test]
fn neither_the_plant_nor_the_client_depends_on_the_daemon() {
    let deps = workspace_deps();
    for user in [
        "sim-plant",
        "pursuit-client",
        "pursuit-plant",
        "pursuit-record",
    ] {
        assert!(
            !deps[user].iter().any(|n| n == "pursuitd"),
            "{user} depends on pursuitd: {:?}",
            deps[user]
        );
    }
}
