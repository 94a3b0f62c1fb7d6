//! `firewatch run`: fly a mission end to end with the emulated fleet, the
//! radio medium and one companion per drone; print the report, write the
//! JSON report, GeoJSON, pictures and tlogs; exit 0 only when the mission
//! ended with its goal met (3 when not, or when the wall-time limit cut it
//! short; 4 when it is infeasible and was not started; 130 on SIGINT or
//! SIGTERM, with the report of what was flown).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use tokio::sync::watch;

use super::out::OutDir;
use super::{preflight, CliError};
use crate::coalition::evaluate::MethodRecord;
use crate::coalition::{Instance, Method};
use crate::drone::Flight;
use crate::fleet::progress::RunProgress;
use crate::fleet::report::{End, Goal, GoalPlace, RunReport};
use crate::fleet::run::RunError;
use crate::fleet::{run, RunOptions};
use crate::model::Mission;

/// Arguments of `firewatch run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The mission file.
    mission: PathBuf,
    /// Simulated time per wall time (default: the mission's `fleet.speedup`).
    #[arg(long, allow_negative_numbers = true)]
    speedup: Option<f64>,
    /// Relay every vehicle's and companion's frames to this ground station,
    /// `udpout:HOST:PORT` (e.g. for sitl/monitor.py).
    #[arg(long, value_name = "ENDPOINT")]
    gcs: Option<String>,
    /// Output directory (refused when it holds another run's files).
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
    /// Replace the files an earlier run wrote in the output directory
    /// (only those firewatch writes).
    #[arg(long)]
    force: bool,
    /// Stop after this many seconds of wall time; a mission not over by
    /// then is cut short (exit 3). Default: the mission's own length at
    /// the speedup with a margin, `mission.mission_time_s` / speedup x 1.5
    /// + 60 s.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    wall_limit: Option<f64>,
    /// Fly a mission even the optimum cannot fill whole: the goal becomes
    /// the places that can be filled (report.json's `goal`). Without it,
    /// such a mission is refused before anything starts (exit 4).
    #[arg(long)]
    partial: bool,
    /// Run each drone's companion as its own `firewatch companion` process
    /// (as on a real fleet) instead of a task of the runner.
    #[arg(long)]
    processes: bool,
    #[command(flatten)]
    picture: super::cot::PictureArgs,
}

/// The wall-time limit that fits `mission` at `speedup`: its length in
/// wall time, half as long again, and a minute for the boot and the end.
pub(super) fn default_wall_limit_s(mission: &Mission, speedup: f64) -> f64 {
    mission.mission.mission_time_s / speedup * WALL_MARGIN + WALL_EXTRA_S
}

/// The default wall-time limit's factor on the mission's own length.
const WALL_MARGIN: f64 = 1.5;
/// And the seconds it adds.
const WALL_EXTRA_S: f64 = 60.0;

pub(super) fn run_cmd(a: RunArgs) -> Result<(), CliError> {
    let mission = Mission::load(&a.mission)?;
    super::tell_repairs(&mission);
    let f = &mission.fleet;
    let speedup = a.speedup.unwrap_or(f.speedup);
    if !(speedup > 0.0 && speedup.is_finite()) {
        return Err(CliError::Usage(format!(
            "--speedup must be > 0, got {speedup}"
        )));
    }
    let wall_limit_s = a
        .wall_limit
        .unwrap_or_else(|| default_wall_limit_s(&mission, speedup));
    if !(wall_limit_s > 0.0 && wall_limit_s.is_finite()) {
        return Err(CliError::Usage(format!(
            "--wall-limit must be > 0 seconds, got {wall_limit_s}"
        )));
    }
    if let Some(g) = &a.gcs {
        if g.strip_prefix("udpout:")
            .and_then(|x| x.parse::<std::net::SocketAddr>().ok())
            .is_none()
        {
            return Err(CliError::Usage(format!(
                "--gcs {g}: the runner relays to udpout:IP:PORT"
            )));
        }
    }
    let endpoints = a.picture.endpoints()?;
    let mut out = OutDir::claim(&a.out, a.force)?;
    // Preflight: an infeasible mission starts nothing.
    let inst = Instance::generate(&mission, mission.mission.seed);
    let places = preflight::goal(&inst, a.partial)?;
    let goal = Goal {
        partial: places.len() < inst.places().len(),
        places: places
            .iter()
            .map(|&(coalition, sector)| GoalPlace { coalition, sector })
            .collect(),
    };
    drop(inst);
    let (progress_tx, progress_rx) = tokio::sync::watch::channel(RunProgress::default());
    let (picture_tx, picture_rx) = tokio::sync::watch::channel(crate::cot::Picture::default());
    let opts = RunOptions {
        speedup,
        gcs: a.gcs.clone(),
        out: a.out.clone(),
        wall_limit_s,
        goal: Some(goal),
        flight: Flight::from_mission(&mission),
        processes: match a.processes {
            true => Some(crate::fleet::processes::Processes {
                exe: std::env::current_exe().context("cannot find the firewatch executable")?,
                mission: a.mission.clone(),
                partial: a.partial,
            }),
            false => None,
        },
        progress: Some(progress_tx),
        picture: a.picture.wanted().then_some(picture_tx),
    };
    out.create()?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    let outputs = match a.picture.wanted() {
        true => match rt.block_on(super::cot::start(&a.picture, endpoints, picture_rx)) {
            Ok(o) => Some(o),
            Err(e) => {
                out.abandon();
                return Err(e);
            }
        },
        false => None,
    };
    let display = rt.spawn(show_progress(progress_rx.clone()));
    let flown = rt.block_on(run(&mission, &opts));
    display.abort();
    if let Some(o) = outputs {
        rt.block_on(o.finish());
    }
    finish_progress(&progress_rx.borrow());
    let sim_s = progress_rx.borrow().sim_s;
    let (report, inst) = match flown {
        Ok(r) => r,
        Err(e) => {
            // Nothing flown: nothing left behind (fleet.key, tlog/).
            out.abandon();
            return Err(match e {
                RunError::Gcs(_) => CliError::Usage(e.to_string()),
                e => CliError::Other(e.into()),
            });
        }
    };
    print!("{}", report.summary());
    write_results(&mut out, &report, &inst)?;
    println!(
        "wrote {}/report.json, mission.png, mission.svg, coverage.png, coverage.svg, mission.geojson, tlog/*.tlog",
        a.out.display()
    );
    let goal_places = report.goal.places.len();
    let covered = report
        .goal
        .places
        .iter()
        .filter(|g| {
            report
                .flown
                .iter()
                .any(|a| a.coalition == g.coalition && a.sector == g.sector)
        })
        .count();
    let of = if report.goal.partial {
        format!(
            "{goal_places} places of the goal (--partial; the mission has {})",
            report.places
        )
    } else {
        format!("{goal_places} places")
    };
    match report.end {
        Some(End::Interrupted) => Err(CliError::Interrupted {
            wall_s: report.wall_s,
            written: format!("partial report in {}", a.out.join("report.json").display()),
        }),
        Some(End::WallLimit) => {
            let length = mission.mission.mission_time_s;
            let at = if sim_s < length {
                format!("{sim_s:.0} s into its {length:.0} s (simulated)")
            } else {
                format!("{sim_s:.0} s (simulated)")
            };
            Err(CliError::GoalNotMet(format!(
                "the wall-time limit of {wall_limit_s:.1} s cut the mission short at {at}: {covered} of {of} covered, goal not met (--wall-limit)"
            )))
        }
        _ if report.goal_met => Ok(()),
        _ => Err(CliError::GoalNotMet(format!(
            "coverage goal not met: {covered} of {of} covered after {:.1} s of wall time",
            report.wall_s
        ))),
    }
}

/// report.json, the pictures and the GeoJSON of a flown mission, each whole.
fn write_results(out: &mut OutDir, report: &RunReport, inst: &Instance) -> Result<(), CliError> {
    let json = serde_json::to_string_pretty(report).context("report to JSON")?;
    out.write("report.json", json.as_bytes())?;
    // The flown coalitions beside the centralized optimum.
    let centralized =
        crate::coalition::centralized::solve_lsap(inst).context("centralized optimum")?;
    let record = |assignment: Vec<crate::coalition::assignment::Assigned>, messages: u64| {
        let a = crate::coalition::assignment::Assignment::new(assignment);
        MethodRecord {
            total_distance_m: a.total_distance(inst),
            filled: a.filled(),
            assignment: a.0,
            resource_value: 0.0,
            messages,
            leader_to_leader_messages: 0,
            rounds: 0,
            formation_time_s: 0.0,
            completed: true,
            epsilon_m: 0.0,
        }
    };
    let central = record(centralized.0.clone(), 0);
    let flown = record(report.flown.clone(), report.radio.frames);
    out.draw("mission", &["png", "svg"], "the mission", |base| {
        crate::report::fig3::draw_flown(inst, &central, &flown, &report.tracks, base)
    })?;
    out.draw(
        "coverage",
        &["png", "svg"],
        "the coverage timeline",
        |base| crate::report::coverage::draw_timeline(&report.coverage, base),
    )?;
    let mut geo = crate::report::geojson::plan(inst, &[(Method::Auction, &flown)]);
    crate::report::geojson::add_tracks(&mut geo, inst, report);
    out.write(
        "mission.geojson",
        serde_json::to_string_pretty(&geo)
            .context("GeoJSON")?
            .as_bytes(),
    )?;
    Ok(())
}

/// Wall seconds between two plain progress lines.
const PLAIN_EVERY_S: u64 = 10;

/// The runner's progress on stderr until aborted: a spinner line redrawn on
/// every snapshot on a terminal, else a plain line every
/// [`PLAIN_EVERY_S`] seconds of wall time.
async fn show_progress(mut rx: watch::Receiver<RunProgress>) {
    if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new_spinner();
        bar.set_style(ProgressStyle::with_template("{spinner} {msg}").expect("static template"));
        bar.enable_steady_tick(Duration::from_millis(200));
        // Cleared when the task is aborted (the bar is dropped).
        let _clear = ClearOnDrop(bar.clone());
        while rx.changed().await.is_ok() {
            bar.set_message(rx.borrow_and_update().to_string());
        }
    } else {
        let every = Duration::from_secs(PLAIN_EVERY_S);
        let mut tick = tokio::time::interval_at(tokio::time::Instant::now() + every, every);
        loop {
            tick.tick().await;
            eprintln!("run: {}", *rx.borrow());
        }
    }
}

/// The last snapshot, as a plain line, when stderr is not a terminal.
fn finish_progress(p: &RunProgress) {
    if !std::io::stderr().is_terminal() {
        eprintln!("run done: {p}");
    }
}

struct ClearOnDrop(ProgressBar);

impl Drop for ClearOnDrop {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_wall_limit_follows_from_the_missions_length() {
        let path = std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/mission_configs/long_watch.toml"
        ));
        let m = Mission::load(path).unwrap();
        // 7,200 s at 10x: 720 s, x 1.5, + 60 s.
        assert_eq!(default_wall_limit_s(&m, 10.0), 1140.0);
        assert_eq!(default_wall_limit_s(&m, 20.0), 600.0);
    }
}
