//! Scoring the algorithm offline, in seconds instead of a scene's real duration:
//! `pursuit simulate` runs one scene through `pursuit_core::sim` (the same
//! `Guidance` + `ScenePlanner` path the daemon takes) and `pursuit suite` scores many
//! seeded random scenes (`pursuit_core::scenegen`) on every core.

pub mod output;
pub mod scene;
pub mod simulate;
pub mod suite;
