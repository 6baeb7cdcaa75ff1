//! The scenario files of `config/scenarios/`, compiled in, so that every binary
//! works from any directory.

/// Built-in scenarios: (name, TOML text).
pub const BUILTIN: &[(&str, &str)] = &[
    ("fig3", include_str!("../../../config/scenarios/fig3.toml")),
    ("fig4", include_str!("../../../config/scenarios/fig4.toml")),
    (
        "fig10-static",
        include_str!("../../../config/scenarios/fig10-static.toml"),
    ),
    (
        "fig10-moving",
        include_str!("../../../config/scenarios/fig10-moving.toml"),
    ),
    (
        "fig11-36",
        include_str!("../../../config/scenarios/fig11-36.toml"),
    ),
    (
        "fig11-63",
        include_str!("../../../config/scenarios/fig11-63.toml"),
    ),
    (
        "fig11-90",
        include_str!("../../../config/scenarios/fig11-90.toml"),
    ),
    (
        "fig12",
        include_str!("../../../config/scenarios/fig12.toml"),
    ),
    ("arm8", include_str!("../../../config/scenarios/arm8.toml")),
    (
        "lagged",
        include_str!("../../../config/scenarios/lagged.toml"),
    ),
];

/// The default scenario of `pursuit run`, `pursuitd` and `sim-plant`.
pub const DEFAULT: &str = "fig12";

/// The TOML text of a built-in scenario.
pub fn text(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The names of the built-in scenarios.
pub fn names() -> impl Iterator<Item = &'static str> {
    BUILTIN.iter().map(|(n, _)| *n)
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_builtin_scenario_parses_and_validates() {
        for (name, text) in super::BUILTIN {
            let s =
                super::super::Scenario::from_toml(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(&s.name, name);
        }
        assert!(super::text(super::DEFAULT).is_some());
    }
}
