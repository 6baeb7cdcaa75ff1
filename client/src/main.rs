//! `pursuit`: the command users type. See `pursuit --help`.

use anyhow::Result;
use clap::{Parser, Subcommand};
use pursuit_client::{bench, check_plant, observe, predict_cmd, reproduce, run, status, stop};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Parser)]
#[command(
    name = "pursuit",
    version,
    about = "Pursuit: catch a moving object among moving obstacles with a planar redundant arm"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Rerun the paper's simulations; print our figures beside the paper's; write SVG figures.
    Reproduce {
        /// Which simulation.
        #[arg(value_enum)]
        what: reproduce::Which,
        /// Print one JSON object (keys: the sections run) instead of tables.
        #[arg(long)]
        json: bool,
        /// Write SVG figures into this directory.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Predict the path of a body from observed points (CSV `x,y` per line).
    Predict(predict_cmd::PredictArgs),
    /// Start pursuitd and sim-plant, follow the run to the grasp, stop them, write a run directory.
    ///
    /// The binaries are taken from the directory of this executable (or $PURSUIT_BIN_DIR).
    Run(run::RunArgs),
    /// Show the running daemon's phase, connections, path, counters and latencies.
    Status(status::StatusArgs),
    /// Ask the running daemon to stop, and wait until it has.
    Stop(stop::StopArgs),
    /// Measure tick, wake-up, IPC and planner figures against this machine's floor and the alternatives.
    Bench(bench::BenchArgs),
    /// Check the plant attached to a prefix against docs/interface.md, clause by clause (no daemon may run).
    CheckPlant(check_plant::CheckPlantArgs),
    /// Record every service of a prefix into an MCAP file (Foxglove-readable), until Ctrl-C.
    Record(observe::record::RecordArgs),
    /// Serve the 3D scene and the errors live to the Foxglove app (WebSocket), until Ctrl-C.
    View(observe::view::ViewArgs),
    /// Republish a recording's channels on their services with the recorded timing, restamped.
    Replay(observe::replay::ReplayArgs),
    /// The echo peer of `pursuit bench` (started by it).
    #[command(hide = true)]
    BenchPeer(bench::peer::PeerArgs),
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pursuit: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Reproduce { what, json, out } => {
            let sections = reproduce::run(what, out.as_deref())?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&reproduce::to_json(&sections))?
                );
            } else {
                for s in &sections {
                    println!("{}", s.table);
                    for f in &s.figures {
                        println!("  figure: {}", f.display());
                    }
                    println!();
                }
            }
            Ok(())
        }
        Command::Predict(args) => {
            print!("{}", predict_cmd::execute(&args)?);
            Ok(())
        }
        Command::Run(args) => run::execute(&args),
        Command::Status(args) => status::execute(&args),
        Command::Stop(args) => {
            println!("{}", stop::execute(&args)?);
            Ok(())
        }
        Command::Bench(args) => bench::execute(&args),
        Command::CheckPlant(args) => check_plant::execute(&args),
        Command::BenchPeer(args) => bench::peer::execute(&args),
        Command::Record(args) => observe::record::execute(&args),
        Command::View(args) => observe::view::execute(&args),
        Command::Replay(args) => observe::replay::execute(&args),
    }
}
