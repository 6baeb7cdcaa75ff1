//! A minimal Rust plant: a first-order arm (each joint follows its target as
//! `q' = (p + v tau - q) / tau`, speed-limited, within its limits) behind the plant
//! library. The struct and its five methods are the whole plant; the library does
//! the interface's rules, the 1 kHz loop, the logging and the clean-up.
//!
//! `cargo run --release -p pursuit-plant --example first_order_plant -- --prefix P`,
//! then `pursuit check-plant --prefix P`. Its joints, initial angles and limits are
//! a scenario's `[arm]` (default `fig12`): the daemon grasps with it while
//! `sim-plant --no-arm` runs the scene (`tests/example_plant.rs`). Stops at SIGINT.

use std::process::ExitCode;

use clap::Parser;
use pursuit_core::scenario::{Scenario, builtin};
use pursuit_interface::MAX_JOINTS;
use pursuit_plant::{Limits, Options, Plant, Target, run_process};
use pursuit_rt::errors::chain_text;
use pursuit_rt::source::load_named;

/// A first-order simulated arm served as a Pursuit plant.
#[derive(Debug, Parser)]
struct Args {
    /// Service prefix shared with the daemon.
    #[arg(long, default_value = pursuit_interface::DEFAULT_PREFIX)]
    prefix: String,
    /// The scenario whose `[arm]` this arm is: a built-in name or a file.
    #[arg(long, default_value = builtin::DEFAULT)]
    scenario: String,
    /// Time constant of every joint, ms.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..))]
    tau_ms: u32,
}

/// The arm: joint angles, velocities, the target, the limits.
struct FirstOrderArm {
    lengths_mm: [f64; MAX_JOINTS],
    limits: Limits,
    tau_s: f64,
    q: [f64; MAX_JOINTS],
    v: [f64; MAX_JOINTS],
    target: Target,
}

impl Plant for FirstOrderArm {
    fn name(&self) -> &str {
        "first-order plant"
    }

    fn link_lengths_mm(&self) -> &[f64; MAX_JOINTS] {
        &self.lengths_mm
    }

    fn limits(&self) -> &Limits {
        &self.limits
    }

    fn command(&mut self, target: &Target) {
        self.target = *target;
    }

    fn step(&mut self, _now_ns: u64, dt: f64) {
        let Target::Move {
            position_rad: p,
            velocity_rad_s: v,
        } = self.target
        else {
            self.v = [0.0; MAX_JOINTS];
            return;
        };
        if dt <= 0.0 {
            return;
        }
        let l = &self.limits;
        let decay = (-dt / self.tau_s).exp();
        for i in 0..l.joint_count {
            let goal = p[i] + v[i] * self.tau_s;
            let max_step = l.max_velocity_rad_s[i] * dt;
            let step = ((goal - self.q[i]) * (1.0 - decay)).clamp(-max_step, max_step);
            let next = (self.q[i] + step).clamp(l.min_rad[i], l.max_rad[i]);
            self.v[i] = (next - self.q[i]) / dt;
            self.q[i] = next;
        }
    }

    fn position(&self) -> &[f64; MAX_JOINTS] {
        &self.q
    }

    fn velocity(&self) -> &[f64; MAX_JOINTS] {
        &self.v
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let s = load_named(
        "scenario",
        &args.scenario,
        builtin::BUILTIN,
        Scenario::from_toml,
    )?;
    let (a, n) = (&s.arm, s.arm.initial_rad.len());
    let limits = Limits::uniform(n, a.joint_min_rad, a.joint_max_rad, a.max_velocity_rad_s)?;
    let mut q = [0.0; MAX_JOINTS];
    q[..n].copy_from_slice(&a.initial_rad);
    limits.check(&q)?;
    let mut lengths_mm = [0.0; MAX_JOINTS];
    lengths_mm[..n].copy_from_slice(&a.lengths_mm[..n]);
    let arm = FirstOrderArm {
        lengths_mm,
        limits,
        tau_s: f64::from(args.tau_ms) / 1000.0,
        q,
        v: [0.0; MAX_JOINTS],
        target: Target::Hold,
    };
    let options = Options {
        prefix: args.prefix.clone(),
        node_name: "first-order-plant".into(),
        ..Options::default()
    };
    run_process(arm, &options)?;
    Ok(())
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .init();
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("first_order_plant: error: {}", chain_text(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}
