//! `pursuit`: the command users type. See `pursuit --help`.

use anyhow::Result;
use clap::{Parser, Subcommand};
use pursuit_client::measurement;
use pursuit_client::observe;
use pursuit_client::operations::{check_plant, run, status, stop};
use pursuit_client::reproduction::{self, predict};
use pursuit_client::score::{simulate, suite};
use pursuit_rt::errors::chain_text;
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
        what: reproduction::Which,
        /// Print one JSON object (keys: the sections run) instead of tables.
        #[arg(long)]
        json: bool,
        /// Write SVG figures into this directory.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Predict the path of a body from observed points (CSV `x,y` per line).
    Predict(predict::PredictArgs),
    /// Start pursuitd and sim-plant, follow the run to the grasp, stop them, write a run directory.
    ///
    /// The binaries are taken from the directory of this executable (or $PURSUIT_BIN_DIR).
    Run(run::RunArgs),
    /// Run one scene through the offline closed loop at full speed; print its summary, write a run directory.
    Simulate(simulate::SimulateArgs),
    /// Score the algorithm on N seeded random scenes, in parallel; print a scoreboard.
    Suite(suite::SuiteArgs),
    /// Show the running daemon's phase, connections, path, counters and latencies.
    Status(status::StatusArgs),
    /// Ask the running daemon to stop, and wait until it has.
    Stop(stop::StopArgs),
    /// Measure tick, wake-up, IPC and planner figures against this machine's floor and the alternatives.
    Bench(measurement::BenchArgs),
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
    BenchPeer(measurement::peer::PeerArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if prints_and_exits(&cli.command) {
        // Like any Unix filter: `pursuit simulate ... | head` ends quietly when the
        // reader goes, instead of panicking in `println!` on a broken pipe. Not for
        // the commands that run processes or hold sockets (run, record, view,
        // replay, bench, check-plant), where a peer going away is an error to
        // handle, not a reason to die.
        // SAFETY: called before any thread is started; SIG_DFL is a valid handler.
        #[allow(unsafe_code)]
        let _ = unsafe {
            nix::sys::signal::signal(
                nix::sys::signal::Signal::SIGPIPE,
                nix::sys::signal::SigHandler::SigDfl,
            )
        };
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pursuit: error: {}", chain_text(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}

/// The commands that compute, print and exit.
fn prints_and_exits(c: &Command) -> bool {
    matches!(
        c,
        Command::Reproduce { .. }
            | Command::Predict(_)
            | Command::Simulate(_)
            | Command::Suite(_)
            | Command::Status(_)
    )
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Reproduce { what, json, out } => {
            let sections = reproduction::run(what, out.as_deref())?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&reproduction::to_json(&sections))?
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
            print!("{}", predict::execute(&args)?);
            Ok(())
        }
        Command::Run(args) => run::execute(&args),
        Command::Simulate(args) => simulate::execute(&args),
        Command::Suite(args) => suite::execute(&args),
        Command::Status(args) => status::execute(&args),
        Command::Stop(args) => {
            println!("{}", stop::execute(&args)?);
            Ok(())
        }
        Command::Bench(args) => measurement::execute(&args),
        Command::CheckPlant(args) => check_plant::execute(&args),
        Command::BenchPeer(args) => measurement::peer::execute(&args),
        Command::Record(args) => observe::record::execute(&args),
        Command::View(args) => observe::view::execute(&args),
        Command::Replay(args) => observe::replay::execute(&args),
    }
}
