//! `pursuit view [--prefix P] [--port 8765] [--host 127.0.0.1] [--scenario NAME|FILE]`:
//! the derived channels served live over the Foxglove WebSocket protocol until
//! Ctrl-C, SIGTERM or `--duration`. Prints [`READY`] and the address once the server
//! listens (with `--port 0`, the port it got).

use anyhow::{Context, Result};
use clap::Args;
use pursuit_interface::DEFAULT_PREFIX;
use pursuit_record::derive::{ERRORS_TOPIC, SCENE_RATE_HZ, SCENE_TOPIC};
use pursuit_record::live::{DEFAULT_PORT, ViewPlan, view};

use crate::scenarios;

/// The first words of the line printed once the server listens.
pub const READY: &str = "pursuit view: serving";

/// `pursuit view` arguments.
#[derive(Debug, Clone, Args)]
pub struct ViewArgs {
    /// Service prefix.
    #[arg(long, value_name = "P", default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// TCP port (0: any free port, printed).
    #[arg(long, value_name = "PORT", default_value_t = DEFAULT_PORT)]
    pub port: u16,
    /// Address to listen on (`0.0.0.0` for other machines; there is no authentication).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    pub host: String,
    /// Scenario whose arm the 3D scene is drawn with (link lengths).
    #[arg(long, value_name = "NAME|FILE", default_value = scenarios::DEFAULT)]
    pub scenario: String,
    /// Stop after this many seconds (default: at Ctrl-C or SIGTERM).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
}

/// Runs `pursuit view`.
pub fn execute(args: &ViewArgs) -> Result<()> {
    let pinned = super::off_control_cpu();
    let (names, config) = super::ipc(&args.prefix)?;
    let plan = ViewPlan {
        host: args.host.clone(),
        port: args.port,
        arm: super::arm_of(&args.scenario)?,
        duration: super::duration(args.duration)?,
    };
    let stop = super::stop_flag()?;
    let done = view(&names, &config, &plan, &stop, |port| {
        eprintln!(
            "{READY} prefix {} on ws://{}:{port} ({pinned}): in Foxglove, Open connection > Foxglove WebSocket > ws://localhost:{port}; channels {SCENE_TOPIC} (foxglove.SceneUpdate, {SCENE_RATE_HZ} Hz) and {ERRORS_TOPIC}",
            args.prefix, args.host
        );
    })
    .with_context(|| format!("pursuit view on prefix {}", args.prefix));
    super::tidy(&config, &names);
    let done = done?;
    eprintln!(
        "pursuit view: stopped after {:.1} s: {} scene updates ({} with a client subscribed), {} errors messages",
        done.elapsed_s, done.scenes, done.scenes_with_clients, done.errors
    );
    Ok(())
}
