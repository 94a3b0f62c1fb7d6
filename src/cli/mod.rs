//! The `firewatch` subcommands: argument parsing, files, threads and the
//! terminal. Every command exits with one of [`EXIT_CODES`]: errors from
//! bad input exit with code 2 and name what and where; results already
//! written stay on disk, each file whole (written under a temporary name,
//! then renamed).

mod companion;
mod cot;
mod emulate;
mod endpoint;
mod montecarlo;
mod out;
mod perimeter;
mod plan;
mod preflight;
mod radio;
mod run;
mod simulate;
mod tools;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

use crate::coalition::Method;
use crate::model::perimeter::PerimeterError;
use crate::model::{Mission, MissionError};

/// The exit codes of every command, as `--help` and README.md state them.
pub const EXIT_CODES: &str = "\
Exit codes:
  0    done
  1    runtime failure (I/O, sockets, a child process)
  2    bad input (mission, perimeter, key, endpoint, arguments)
  3    ran, goal not met (coverage missed, a limit cut the mission short,
       invariants violated)
  4    refused: the mission is infeasible, nothing started (plan's reason;
       `run --partial` flies the places that can be filled)
  5    not confirmed: a perimeter push reached not every live drone by its
       deadline (who holds it is printed; nobody, with a wrong key)
  130  interrupted by SIGINT or SIGTERM (what was done so far is written)";

/// The exit code of a delivery the fleet did not confirm by its deadline
/// (`firewatch perimeter`).
pub const NOT_CONFIRMED: u8 = 5;

/// Wildfire monitoring with coalitions of autonomous UAVs.
#[derive(Debug, Parser)]
#[command(name = "firewatch", version, about, after_help = EXIT_CODES)]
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
    /// The operating picture of a fleet flying elsewhere, from its ground
    /// station stream: Cursor on Target to TAK, and the live page.
    Cot(cot::CotArgs),
    /// Push a fire perimeter (GeoJSON) to a running fleet: signed
    /// FW_PERIMETER chunks on its swarm link.
    Perimeter(perimeter::PerimeterArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish,
    /// powershell) on standard output.
    Completions(tools::CompletionsArgs),
    /// Write the firewatch(1) man page (roff) to standard output or a file.
    Manpage(tools::ManpageArgs),
}

/// Options shared by the algorithm commands.
#[derive(Debug, clap::Args)]
struct Common {
    /// Mission file (TOML).
    mission: PathBuf,
    /// Seed of the (first) scenario; default from the mission file.
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory (refused when it holds another run's files).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the files an earlier run wrote in the output directory
    /// (only those firewatch writes).
    #[arg(long)]
    force: bool,
    /// Override the swarm network's loss probability (0..1).
    #[arg(long, allow_negative_numbers = true)]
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

/// Errors that end a command, each with its exit code ([`CliError::code`]).
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// Bad mission file (exit 2).
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// Bad perimeter file (exit 2).
    #[error(transparent)]
    Perimeter(#[from] PerimeterError),
    /// Bad command-line value, key or endpoint (exit 2).
    #[error("{0}")]
    Usage(String),
    /// It ran, and its goal was not met (exit 3): coverage missed, a limit
    /// cut the mission short, invariants violated. Results were written.
    #[error("{0}")]
    GoalNotMet(String),
    /// The mission is infeasible: refused before anything started, or
    /// (`plan`, `montecarlo`) reported after the analysis was written
    /// (exit 4).
    #[error("{0}")]
    Infeasible(String),
    /// A delivery the fleet did not confirm by its deadline (exit
    /// [`NOT_CONFIRMED`]): who holds it was printed.
    #[error("{0}")]
    NotConfirmed(String),
    /// SIGINT or SIGTERM ended it after `wall_s` seconds (exit 130); what
    /// was done so far was written.
    #[error("interrupted after {wall_s:.1} s of wall time{}", if written.is_empty() { String::new() } else { format!(" ({written})") })]
    Interrupted {
        /// Wall seconds it ran.
        wall_s: f64,
        /// What was written, if anything.
        written: String,
    },
    /// A runtime failure: I/O, sockets, a child process, a solver (exit 1).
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

impl CliError {
    /// The process exit code.
    fn code(&self) -> u8 {
        match self {
            CliError::Mission(_) | CliError::Perimeter(_) | CliError::Usage(_) => 2,
            CliError::GoalNotMet(_) => 3,
            CliError::Infeasible(_) => 4,
            CliError::NotConfirmed(_) => NOT_CONFIRMED,
            CliError::Interrupted { .. } => 130,
            CliError::Other(_) => 1,
        }
    }
}

/// The command line as clap describes it, every subcommand's help ending
/// with [`EXIT_CODES`].
fn command() -> clap::Command {
    <Cli as CommandFactory>::command().mut_subcommands(|c| c.after_help(EXIT_CODES))
}

/// Run the command line; the process exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::from_arg_matches(&command().get_matches()) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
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
        Command::Cot(a) => cot::run(a),
        Command::Completions(a) => tools::completions(a),
        Command::Manpage(a) => tools::manpage(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            match &e {
                CliError::Other(inner) => eprintln!("error: {inner:#}"),
                CliError::Interrupted { .. } => eprintln!("{e}"),
                _ => eprintln!("error: {e}"),
            }
            ExitCode::from(e.code())
        }
    }
}
