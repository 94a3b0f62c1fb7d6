//! `firewatch simulate`: one deterministic simulated mission per seed, on
//! worker threads (a mission file's, or with `--incidents` a generated
//! incident per seed; `--write-incident` writes one out); `campaign.json`,
//! a summary, and for every failing seed the command that replays it
//! alone; with `--report`, a single seed's
//! report (`report.json`, the summary, the coverage timeline) as
//! `firewatch run` writes it.

use std::io::IsTerminal;
use std::ops::Range;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use super::out::OutDir;
use super::CliError;
use crate::model::Mission;
use crate::sim::campaign::{self, FaultPlan, Flights};
use crate::sim::incident::{Defects, Incident};

/// Arguments of `firewatch simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// The mission file (not with `--incidents` or `--write-incident`).
    #[arg(required_unless_present_any = ["incidents", "write_incident"])]
    mission: Option<PathBuf>,
    /// Fly a generated incident per seed instead of a mission file: its
    /// fire, its perimeter's defects and its fleet drawn from the seed
    /// (docs/simulation.md, "Generated incidents").
    #[arg(long, conflicts_with = "mission")]
    incidents: bool,
    /// Write the generated incident of SEED as DIR/incident-SEED.toml and
    /// its perimeter DIR/incident-SEED.geojson, and fly nothing.
    #[arg(long, num_args = 2, value_names = ["SEED", "DIR"], conflicts_with_all = ["mission", "incidents"])]
    write_incident: Option<Vec<String>>,
    /// The defects a generated incident's perimeter may have: `all`
    /// (default), `none`, or a comma-separated list of holes, islands,
    /// spot-fires, duplicate, earlier-report, slivers, self-touching, 3d
    /// (`all,-self-touching` leaves one out).
    #[arg(long, default_value = "all")]
    defects: String,
    /// Run seeds `A..B` (B excluded) or one seed `S`.
    #[arg(long, default_value = "0..1")]
    seeds: String,
    /// `random` (at least 3 faults drawn per seed), or a comma-separated
    /// list of `T:INSTANCE:KIND[:ARG]` (the kinds of `firewatch emulate
    /// --fault` and companion, burst:S:PCT, flood:N, duplicate:PCT,
    /// reorder:PCT); the mission's `fleet.faults` always apply.
    #[arg(long)]
    faults: Option<String>,
    /// Worker threads (the results do not depend on it); 0 uses every core.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Stop a mission after this many simulated seconds (default the
    /// mission's `mission.mission_time_s`).
    #[arg(long, allow_negative_numbers = true)]
    time_limit: Option<f64>,
    /// Output directory (refused when it holds another run's files).
    #[arg(long, default_value = "out/simulate")]
    out: PathBuf,
    /// Replace the files an earlier run wrote in the output directory
    /// (only those firewatch writes).
    #[arg(long)]
    force: bool,
    /// With a single seed: fly it again for its whole report (the summary,
    /// `report.json`, the coverage timeline), as `firewatch run` writes it.
    #[arg(long)]
    report: bool,
}

/// A campaign that could not fly: a mission the simulation cannot build
/// is bad input (exit 2), anything else a runtime failure.
fn failed(e: campaign::CampaignError) -> CliError {
    match e {
        campaign::CampaignError::Simulate(crate::sim::SimulateError::World(w)) => {
            CliError::Usage(w.to_string())
        }
        e => CliError::Other(e.into()),
    }
}

fn seeds(s: &str) -> Result<Range<u64>, CliError> {
    let bad = || CliError::Usage(format!("--seeds {s}: expected A..B (B > A) or one seed S"));
    let r = match s.split_once("..") {
        Some((a, b)) => {
            a.trim().parse().map_err(|_| bad())?..b.trim().parse().map_err(|_| bad())?
        }
        None => {
            let a: u64 = s.trim().parse().map_err(|_| bad())?;
            a..a.checked_add(1).ok_or_else(bad)?
        }
    };
    if r.end <= r.start {
        return Err(bad());
    }
    Ok(r)
}

/// `--write-incident SEED DIR`.
fn write_incident(w: &[String], defects: &Defects) -> Result<(), CliError> {
    let [seed, dir] = w else {
        return Err(CliError::Usage("--write-incident SEED DIR".into()));
    };
    let seed: u64 = seed.trim().parse().map_err(|_| {
        CliError::Usage(format!(
            "--write-incident {seed}: the seed is a whole number"
        ))
    })?;
    let incident = Incident::generate(seed, defects);
    let path = incident
        .write(std::path::Path::new(dir))
        .context("cannot write the incident")?;
    println!(
        "wrote {} and {}",
        path.display(),
        std::path::Path::new(dir)
            .join(incident.perimeter_name())
            .display()
    );
    Ok(())
}

pub(super) fn run(a: SimulateArgs) -> Result<(), CliError> {
    let defects =
        Defects::parse(&a.defects).map_err(|e| CliError::Usage(format!("--defects {e}")))?;
    if let Some(w) = &a.write_incident {
        return write_incident(w, &defects);
    }
    let mission = match &a.mission {
        Some(path) => Some(Mission::load(path)?),
        None => None,
    };
    let seeds = seeds(&a.seeds)?;
    if a.report && seeds.end - seeds.start != 1 {
        return Err(CliError::Usage(format!(
            "--report needs a single seed (--seeds S..S+1), got {} seeds",
            seeds.end - seeds.start
        )));
    }
    let text = a.faults.clone().unwrap_or_else(|| "none".into());
    let plan = match &a.faults {
        None => FaultPlan::None,
        Some(s) => FaultPlan::parse(s).map_err(|e| CliError::Usage(format!("--faults {e}")))?,
    };
    let limit_s = match (&mission, a.time_limit) {
        (_, Some(t)) => t,
        (Some(m), None) => crate::sim::default_limit_s(m),
        // Each incident's own mission time.
        (None, None) => 1.0,
    };
    if !(limit_s > 0.0 && limit_s.is_finite()) {
        return Err(CliError::Usage(format!(
            "--time-limit must be > 0, got {limit_s}"
        )));
    }
    // Created once there is something to write.
    let mut out = OutDir::claim(&a.out, a.force)?;
    let flights = match &mission {
        Some(mission) => Flights::Mission { mission, limit_s },
        None => Flights::Incidents {
            defects: &defects,
            limit_s: a.time_limit,
        },
    };
    let total = seeds.end - seeds.start;
    let terminal = std::io::stderr().is_terminal();
    let bar = if terminal {
        let b = ProgressBar::new(total);
        b.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} missions, {msg} {elapsed} (left {eta})",
            )
            .expect("static template"),
        );
        b.set_message("0 violations");
        Some(b)
    } else {
        None
    };
    let started = std::time::Instant::now();
    let violations = AtomicU64::new(0);
    let finished = AtomicU64::new(0);
    let done = |r: &crate::sim::SeedRecord| {
        let v = violations.fetch_add(r.violations.len() as u64, Ordering::Relaxed)
            + r.violations.len() as u64;
        let k = finished.fetch_add(1, Ordering::Relaxed) + 1;
        match &bar {
            Some(b) => {
                b.set_message(format!("{v} violations"));
                b.inc(1);
            }
            None => {
                // The missions left at the mean wall time per mission so far.
                let spent = started.elapsed().as_secs_f64();
                let left = spent / k as f64 * (total - k) as f64;
                eprintln!(
                    "seed {}: {}, {} violations, {:.2} s ({k}/{total} missions done, {v} violations so far, {left:.0} s left)",
                    r.seed,
                    r.outcome,
                    r.violations.len(),
                    r.wall_s
                )
            }
        }
    };
    let wall = std::time::Instant::now();
    let c = campaign::run_flights(flights, seeds.clone(), &plan, &text, a.threads, &done)
        .map_err(failed)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let json = serde_json::to_string_pretty(&c).context("campaign to JSON")?;
    let path = out.write("campaign.json", json.as_bytes())?;
    let n = c.missions.len();
    let mean = |f: &dyn Fn(&crate::sim::SeedRecord) -> Option<f64>| {
        let v: Vec<f64> = c.missions.iter().filter_map(f).collect();
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    println!(
        "{}: {n} missions (seeds {}..{}), faults {text}: {} covered at the end, {} violations in {} missions",
        c.mission,
        seeds.start,
        seeds.end,
        c.covered,
        c.violations.len(),
        c.missions.iter().filter(|m| !m.violations.is_empty()).count()
    );
    println!(
        "mean full coverage {:.1} s, formation {:.1} s, {:.1} frames per follower, gap to the optimum {:+.2} % (mean); {:.1} s of wall time",
        mean(&|m| m.full_coverage_s),
        mean(&|m| m.formation_s),
        mean(&|m| Some(m.frames_per_follower)),
        mean(&|m| Some(m.gap_pct)),
        wall.elapsed().as_secs_f64()
    );
    let mut failing: Vec<u64> = c.violations.iter().map(|v| v.seed).collect();
    failing.dedup();
    for v in &c.violations {
        println!(
            "seed {}: {} at {:.1} s: {}",
            v.seed, v.violation.invariant, v.violation.t_s, v.violation.message
        );
    }
    if mission.is_none() {
        let by: Vec<String> = c
            .by_invariant()
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        println!("violations by invariant: {}", by.join(", "));
    }
    let faults = match &a.faults {
        Some(f) => format!(" --faults '{f}'"),
        None => String::new(),
    };
    let limit = a
        .time_limit
        .map_or(String::new(), |t| format!(" --time-limit {t}"));
    for s in &failing {
        match &a.mission {
            Some(path) => println!(
                "replay: firewatch simulate {} --seeds {s}..{}{faults}",
                path.display(),
                s + 1
            ),
            None => {
                let d = match defects.spec().as_str() {
                    "all" => String::new(),
                    spec => format!(" --defects {spec}"),
                };
                let dir = a.out.join("incidents");
                println!(
                    "replay: firewatch simulate --incidents --seeds {s}..{}{d}{faults}{limit}",
                    s + 1
                );
                println!(
                    "incident: firewatch simulate --write-incident {s} {}{d} && firewatch simulate {}{faults}{limit}",
                    dir.display(),
                    dir.join(format!("incident-{s}.toml")).display()
                );
            }
        }
    }
    println!("wrote {}", path.display());
    if a.report {
        // Its whole report, as `firewatch run` writes it (the mission is
        // deterministic: the same run again).
        let (mission, seed, limit_s) = match mission {
            Some(m) => (m, seeds.start, limit_s),
            // The incident of the seed, flown as the campaign flew it.
            None => {
                let m = Incident::generate(seeds.start, &defects).mission()?;
                let t = a
                    .time_limit
                    .unwrap_or_else(|| crate::sim::default_limit_s(&m));
                (m, 0, t)
            }
        };
        let o = crate::sim::simulate(&mission, seed, &plan.faults(&mission, seed), limit_s)
            .map_err(|e| failed(e.into()))?;
        print!("{}", o.report.summary());
        let json = serde_json::to_string_pretty(&o.report).context("report to JSON")?;
        let report = out.write("report.json", json.as_bytes())?;
        out.draw(
            "coverage",
            &["png", "svg"],
            "the coverage timeline",
            |base| crate::report::coverage::draw_timeline(&o.report.coverage, base),
        )?;
        println!("wrote {}, coverage.png, coverage.svg", report.display());
    }
    if c.violations.is_empty() {
        Ok(())
    } else {
        Err(CliError::GoalNotMet(format!(
            "{} invariant violations in {} of {n} missions",
            c.violations.len(),
            failing.len()
        )))
    }
}
