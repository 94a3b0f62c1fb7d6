//! The `firewatch` subcommands: argument parsing, files, threads and the
//! terminal. Errors from bad input exit with code 2 and name what and where;
//! everything already written stays on disk.

mod companion;
mod emulate;
mod montecarlo;
mod perimeter;
mod plan;
mod radio;
mod run;
mod simulate;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::coalition::Method;
use crate::model::perimeter::PerimeterError;
use crate::model::{Mission, MissionError};

/// Wildfire monitoring with coalitions of autonomous UAVs.
#[derive(Debug, Parser)]
#[command(name = "firewatch", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Form the coalitions of one scenario with every method; write a Fig. 3
    /// style picture, plan.json and GeoJSON.
    Plan(plan::PlanArgs),
    /// Evaluate many random scenarios (the paper's Fig. 4): distributed
    /// methods against the centralized optimum.
    Montecarlo(montecarlo::MonteCarloArgs),
    /// Fly a mission end to end: emulated fleet, radio medium, one companion
    /// per drone; report, pictures, GeoJSON, tlogs.
    Run(run::RunArgs),
    /// Fly missions in one deterministic simulation (no socket, no clock),
    /// one per seed, with injected faults and checked invariants.
    Simulate(simulate::SimulateArgs),
    /// The swarm's radio medium as a process of its own.
    Radio(radio::RadioArgs),
    /// The onboard program of one drone: autopilot link and swarm link.
    Companion(companion::CompanionArgs),
    /// Emulated vehicles that speak MAVLink like ArduPilot and PX4 SITL.
    Emulate(emulate::EmulateArgs),
    /// Push a fire perimeter (GeoJSON) to a running fleet: signed
    /// FW_PERIMETER chunks on its swarm link.
    Perimeter(perimeter::PerimeterArgs),
}

/// Options shared by the algorithm commands.
#[derive(Debug, clap::Args)]
struct Common {
    /// Mission file (TOML).
    mission: PathBuf,
    /// Seed of the (first) scenario; default from the mission file.
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the swarm network's loss probability (0..1).
    #[arg(long)]
    loss: Option<f64>,
    /// Methods to run (repeat or comma-separate); default all.
    #[arg(long, value_delimiter = ',')]
    method: Vec<Method>,
}

impl Common {
    fn load(&self) -> Result<Mission, CliError> {
        let mut m = Mission::load(&self.mission)?;
        if let Some(loss) = self.loss {
            if !(0.0..1.0).contains(&loss) {
                return Err(CliError::Usage(format!(
                    "--loss must be in [0, 1), got {loss}"
                )));
            }
            m.network.loss = loss;
        }
        Ok(m)
    }

    fn methods(&self) -> Vec<Method> {
        if self.method.is_empty() {
            Method::ALL.to_vec()
        } else {
            let mut v = self.method.clone();
            v.sort();
            v.dedup();
            v
        }
    }
}

/// Errors that end a command.
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// Bad mission file.
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// Bad perimeter file.
    #[error(transparent)]
    Perimeter(#[from] PerimeterError),
    /// Bad command-line value.
    #[error("{0}")]
    Usage(String),
    /// The mission cannot be flown as asked (results were still written).
    #[error("{0}")]
    Impossible(String),
    /// Anything else (IO while writing results, solver failure).
    #[error(transparent)]
    Other(#[from] anyhow::Error),
}

/// Tell each repair the mission's perimeter needed (a warning was logged
/// for each as the file was read; this is the command's own account).
fn tell_repairs(mission: &Mission) {
    for r in &mission.area.repairs {
        println!("perimeter repaired: {r}");
    }
}

/// Run the command line; the process exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // A campaign flies thousands of missions whose drones' warnings (refused
    // commands, lost autopilots) are the faults it injects: errors only.
    let default = match cli.command {
        Command::Simulate(_) => "error",
        _ => "warn",
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default)),
        )
        .with_writer(std::io::stderr)
        // Colours on a terminal only: no escape codes in a CI log.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let result = match cli.command {
        Command::Plan(a) => plan::run(a),
        Command::Montecarlo(a) => montecarlo::run(a),
        Command::Emulate(a) => emulate::run(a),
        Command::Run(a) => run::run_cmd(a),
        Command::Companion(a) => companion::run(a),
        Command::Radio(a) => radio::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Perimeter(a) => perimeter::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(
            e @ (CliError::Mission(_)
            | CliError::Perimeter(_)
            | CliError::Usage(_)
            | CliError::Impossible(_)),
        ) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(CliError::Other(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
