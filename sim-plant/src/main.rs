//! `sim-plant`: the simulated arm and scene (see the library docs and
//! `config/plant.toml`).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Parser;
use pursuit_rt::errors::chain_text;
use sim_plant::{PlantConfig, RunOptions};

/// The simulated plant: an arm that follows joint commands and a scene that observes
/// the object and obstacles and judges the run, over iceoryx2.
#[derive(Debug, Parser)]
#[command(name = "sim-plant", version, allow_negative_numbers = true)]
struct Args {
    /// Plant config file [default: config/plant.toml if present, else the defaults].
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Built-in scenario name or scenario file.
    #[arg(long, value_name = "NAME|FILE", default_value = pursuit_core::scenario::builtin::DEFAULT)]
    scenario: String,
    /// Service prefix (overrides the config's `prefix`) [default: pursuit].
    #[arg(long, value_name = "P")]
    prefix: Option<String>,
    /// Do not run the arm half (another plant publishes the joint states).
    #[arg(long)]
    no_arm: bool,
    /// Do not run the scene half (another source publishes the observations).
    #[arg(long)]
    no_scene: bool,
    /// Exit after this many seconds.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Override a scenario key by its dotted path (`sensor.noise_mm=1.0`), parsed as
    /// TOML and validated like the file; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sim-plant: error: {}", chain_text(e.as_ref()));
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<()> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    let args = Args::parse();
    let (mut config, file) = PlantConfig::load(args.config.as_deref())?;
    if let Some(p) = &args.prefix {
        config.set_prefix(p)?;
    }
    let duration = match args.duration {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 && s <= 1.0e6 => Some(Duration::from_secs_f64(s)),
        Some(s) => bail!("--duration {s}: must be a number of seconds in (0, 1e6]"),
    };
    let overrides = args
        .set
        .iter()
        .map(|a| pursuit_core::scenario::Override::parse(a))
        .collect::<Result<Vec<_>, _>>()?;
    let scenario = sim_plant::scenario::load(&args.scenario, &overrides)?;
    match &file {
        Some(f) => tracing::info!("config {}", f.display()),
        None => tracing::info!("config: defaults (no {})", sim_plant::config::DEFAULT_PATH),
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("installing the SIGINT/SIGTERM handler")?;
    sim_plant::run(
        RunOptions {
            config,
            scenario,
            arm: !args.no_arm,
            scene: !args.no_scene,
            duration,
        },
        &stop,
    )?;
    Ok(())
}
