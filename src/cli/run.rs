//! `firewatch run`: fly a mission end to end with the emulated fleet, the
//! radio medium and one companion per drone; print the report, write the
//! JSON report, GeoJSON, pictures and tlogs; exit 0 only when every place
//! was covered.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use tokio::sync::watch;

use super::CliError;
use crate::coalition::evaluate::MethodRecord;
use crate::coalition::Method;
use crate::drone::Flight;
use crate::fleet::progress::RunProgress;
use crate::fleet::{run, RunOptions};
use crate::model::Mission;

/// Arguments of `firewatch run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The mission file.
    mission: PathBuf,
    /// Simulated time per wall time (default: the mission's `fleet.speedup`).
    #[arg(long)]
    speedup: Option<f64>,
    /// Relay every vehicle's and companion's frames to this ground station,
    /// `udpout:HOST:PORT` (e.g. for sitl/monitor.py).
    #[arg(long, value_name = "ENDPOINT")]
    gcs: Option<String>,
    /// Output directory.
    #[arg(long, default_value = "out/run")]
    out: PathBuf,
    /// Give up after this many seconds of wall time.
    #[arg(long, default_value_t = 300.0)]
    wall_limit: f64,
    /// Run each drone's companion as its own `firewatch companion` process
    /// (as on a real fleet) instead of a task of the runner.
    #[arg(long)]
    processes: bool,
}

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
    let (progress_tx, progress_rx) = tokio::sync::watch::channel(RunProgress::default());
    let opts = RunOptions {
        speedup,
        gcs: a.gcs.clone(),
        out: a.out.clone(),
        wall_limit_s: a.wall_limit,
        flight: Flight::from_mission(&mission),
        processes: match a.processes {
            true => Some(crate::fleet::processes::Processes {
                exe: std::env::current_exe().context("cannot find the firewatch executable")?,
                mission: a.mission.clone(),
            }),
            false => None,
        },
        progress: Some(progress_tx),
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    let display = rt.spawn(show_progress(progress_rx.clone()));
    let flown = rt.block_on(run(&mission, &opts));
    display.abort();
    finish_progress(&progress_rx.borrow());
    let (report, inst) = flown.map_err(|e| CliError::Usage(e.to_string()))?;
    print!("{}", report.summary());
    let json = serde_json::to_string_pretty(&report).context("report to JSON")?;
    let path = a.out.join("report.json");
    std::fs::write(&path, json).with_context(|| format!("cannot write {}", path.display()))?;
    // The flown coalitions beside the centralized optimum.
    let centralized =
        crate::coalition::centralized::solve_lsap(&inst).context("centralized optimum")?;
    let record = |assignment: Vec<crate::coalition::assignment::Assigned>, messages: u64| {
        let a = crate::coalition::assignment::Assignment::new(assignment);
        MethodRecord {
            total_distance_m: a.total_distance(&inst),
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
    crate::report::fig3::draw_flown(
        &inst,
        &central,
        &flown,
        &report.tracks,
        &a.out.join("mission"),
    )
    .context("cannot draw the mission")?;
    crate::report::coverage::draw_timeline(&report.coverage, &a.out.join("coverage"))
        .context("cannot draw the coverage timeline")?;
    let mut geo = crate::report::geojson::plan(&inst, &[(Method::Auction, &flown)]);
    crate::report::geojson::add_tracks(&mut geo, &inst, &report);
    let path = a.out.join("mission.geojson");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&geo).context("GeoJSON")?,
    )
    .with_context(|| format!("cannot write {}", path.display()))?;
    println!(
        "wrote {}/report.json, mission.png, mission.svg, coverage.png, coverage.svg, mission.geojson, tlog/*.tlog",
        a.out.display()
    );
    if report.goal_met {
        Ok(())
    } else {
        Err(CliError::Impossible(format!(
            "coverage goal not met: {} of {} places covered within {} s of wall time",
            report.flown.len(),
            inst.places().len(),
            a.wall_limit
        )))
    }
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
