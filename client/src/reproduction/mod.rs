//! Reproduction, one of the client's three products (apart from operations and
//! measurement; each reads alone): `pursuit reproduce` reruns the paper's
//! simulations offline, prints our figures beside the paper's and writes SVG
//! figures; `pursuit predict` ([`predict`]) runs the predictor on points of one's
//! own.
//!
//! Each section is a module with `pub fn run(out: Option<&Path>) -> anyhow::Result<Section>`.
//!
//! | module | what |
//! |---|---|
//! | [`section`] | what a section produces, the JSON of them all, figure paths |
//! | [`prediction`] | Simulation 4.1, Fig. 9, Table 3 |
//! | [`controller`] | Simulation 1, Fig. 3 and Fig. 11 |
//! | [`jacobian`] | Simulation 2, Fig. 4 |
//! | [`avoidance`] | Simulation 4.2, Fig. 10 |
//! | [`synthetic`] | Simulation 4.4, Fig. 12 |
//! | [`figures`] | the figures the sections share (error curves, arm snapshots, joint angles) |
//! | [`predict`] | `pursuit predict`: points in, predicted points out (CSV) |

use std::path::Path;

pub mod avoidance;
mod common;
pub mod controller;
pub mod figures;
pub mod jacobian;
pub mod predict;
pub mod prediction;
pub mod section;
pub mod synthetic;

pub use common::PAPER_METHOD;

pub use section::{Section, figure_path, to_json};

/// The simulations `pursuit reproduce` can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Simulation 4.1: path prediction (Fig. 9, Table 3).
    Prediction,
    /// Simulation 1 and Fig. 11: common method vs virtual controller.
    Controller,
    /// Simulation 2: a Jacobian with length errors (Fig. 4).
    JacobianError,
    /// Simulation 4.2: LRCM vs potential field (Fig. 10).
    Avoidance,
    /// Simulation 4.4: the synthetic algorithm (Fig. 12).
    Synthetic,
    /// All of the above.
    All,
}

/// Runs the chosen sections.
pub fn run(which: Which, out: Option<&Path>) -> anyhow::Result<Vec<Section>> {
    let all = which == Which::All;
    let mut v = Vec::new();
    if all || which == Which::Prediction {
        v.push(prediction::run(out)?);
    }
    if all || which == Which::Controller {
        v.push(controller::run(out)?);
    }
    if all || which == Which::JacobianError {
        v.push(jacobian::run(out)?);
    }
    if all || which == Which::Avoidance {
        v.push(avoidance::run(out)?);
    }
    if all || which == Which::Synthetic {
        v.push(synthetic::run(out)?);
    }
    Ok(v)
}
