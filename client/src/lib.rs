//! The `pursuit` command's library: everything the binary does, callable from tests.
//!
//! Four products, each readable alone, and what they share:
//!
//! | module | what |
//! |---|---|
//! | [`reproduction`] | `pursuit reproduce` (the paper, offline) and `pursuit predict` |
//! | [`operations`] | `pursuit run`, `status`, `stop`, `check-plant`: the real-time system |
//! | [`measurement`] | `pursuit bench`: tick, wake-up, IPC, planner, rate, memory and suite figures |
//! | [`score`] | `pursuit simulate` (one scene offline) and `pursuit suite` (a scoreboard over seeded random scenes) |
//! | [`link`] | the client's end of the shared-memory contract (status, ground truth, joint state, control requests) |
//! | [`children`] | starting and stopping `pursuitd` and `sim-plant` (`run`, `bench`) |
//! | [`plot`] | the SVG figure builder every product draws with |
//! | [`scenarios`] | `--scenario NAME|FILE` |

pub mod children;
pub mod link;
pub mod measurement;
pub mod observe;
pub mod operations;
pub mod plot;
pub mod reproduction;
pub mod scenarios;
pub mod score;
