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
use crate::fleet::report::count;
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
    /// reorder:PCT, push:VERTICES: the operator pushes the fire); the
    /// mission's `fleet.faults` always apply.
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

/// What a replay command repeats of the campaign's command line.
struct ReplayArgs<'a> {
    /// The mission file, as given; none for generated incidents.
    mission: Option<&'a std::path::Path>,
    /// For generated incidents: `--defects` as given (empty for all) and
    /// the folder a failing incident is written to.
    incidents: Option<(String, std::path::PathBuf)>,
    /// `--faults`, as given.
    faults: Option<&'a str>,
    /// `--time-limit`, as given.
    time_limit: Option<f64>,
}

/// `None` as "none", else `f(x)`.
fn or_none<T: Copy>(x: Option<T>, f: impl Fn(T) -> String) -> String {
    x.map_or_else(|| "none".to_owned(), f)
}

/// The campaign's summary: the counts, the means (each over the missions
/// it applies to, "none" when there are none), every violation, each seed
/// that ended uncovered with its faults, and for each seed that failed a
/// check or ended uncovered the command that replays it alone.
fn summary_text(c: &campaign::Campaign, a: &ReplayArgs, wall_s: f64) -> String {
    let faults = &c.faults;
    let s = c.summary();
    let mut out = String::new();
    let n = s.missions;
    out += &format!(
        "{}: {} (seeds {}..{}), faults {faults}: {} covered at the end, {} not; {} in {}\n",
        c.mission,
        count(n, "mission"),
        c.first_seed,
        c.end_seed,
        s.covered,
        s.uncovered.len(),
        count(c.violations.len(), "violation"),
        count(s.failing.len(), "mission")
    );
    let over = |m: campaign::Mean| {
        if m.of == n {
            String::new()
        } else {
            format!(" (over the {} that reached it)", count(m.of, "mission"))
        }
    };
    let gap = match s.gap_pct {
        Some(g) => format!(
            "{:+.2} % (mean over the {} that held every place)",
            g.value,
            count(g.of, "mission")
        ),
        None => "none (no mission held every place)".to_owned(),
    };
    out += &format!(
        "mean full coverage {}, formation {}, {} frames per follower; gap to the optimum {gap}; {wall_s:.1} s of wall time\n",
        or_none(s.full_coverage_s, |m| format!("{:.1} s{}", m.value, over(m))),
        or_none(s.formation_s, |m| format!("{:.1} s{}", m.value, over(m))),
        or_none(s.frames_per_follower, |m| format!("{:.1}", m.value)),
    );
    for v in &c.violations {
        out += &format!(
            "seed {}: {} at {:.1} s: {}\n",
            v.seed, v.violation.invariant, v.violation.t_s, v.violation.message
        );
    }
    if a.incidents.is_some() && !c.violations.is_empty() {
        let by: Vec<String> = c
            .by_invariant()
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        out += &format!("violations by invariant: {}\n", by.join(", "));
    }
    for r in s.uncovered.iter().filter_map(|&seed| c.record(seed)) {
        let drawn: Vec<String> = r.faults.iter().map(|f| f.to_string()).collect();
        out += &format!(
            "seed {}: {}, {} of {} places held at the end; faults: {}\n",
            r.seed,
            r.outcome,
            r.covered,
            r.places,
            if drawn.is_empty() {
                "none".to_owned()
            } else {
                drawn.join(",")
            }
        );
    }
    let mut flags = String::new();
    if let Some(f) = a.faults {
        flags += &format!(" --faults '{f}'");
    }
    if let Some(t) = a.time_limit {
        flags += &format!(" --time-limit {t}");
    }
    for seed in &s.replay {
        match (a.mission, &a.incidents) {
            (Some(m), _) => {
                out += &format!(
                    "replay: firewatch simulate {} --seeds {seed}{flags}\n",
                    m.display()
                );
            }
            (None, Some((defects, dir))) => {
                out += &format!(
                    "replay: firewatch simulate --incidents --seeds {seed}{defects}{flags}\n"
                );
                out += &format!(
                    "incident: firewatch simulate --write-incident {seed} {}{defects} && firewatch simulate {}{flags}\n",
                    dir.display(),
                    dir.join(format!("incident-{seed}.toml")).display()
                );
            }
            (None, None) => {}
        }
    }
    out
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
                b.set_message(count(v as usize, "violation"));
                b.inc(1);
            }
            None => {
                // The missions left at the mean wall time per mission so far.
                let spent = started.elapsed().as_secs_f64();
                let left = spent / k as f64 * (total - k) as f64;
                eprintln!(
                    "seed {}: {}, {}, {:.2} s ({k}/{total} missions done, {} so far, {left:.0} s left)",
                    r.seed,
                    r.outcome,
                    count(r.violations.len(), "violation"),
                    r.wall_s,
                    count(v as usize, "violation")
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
    let summary = c.summary();
    print!(
        "{}",
        summary_text(
            &c,
            &ReplayArgs {
                mission: a.mission.as_deref(),
                incidents: a.mission.is_none().then(|| {
                    let d = match defects.spec().as_str() {
                        "all" => String::new(),
                        spec => format!(" --defects {spec}"),
                    };
                    (d, a.out.join("incidents"))
                }),
                faults: a.faults.as_deref(),
                time_limit: a.time_limit,
            },
            wall.elapsed().as_secs_f64()
        )
    );
    let failing = summary.failing;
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
            "{} in {} of {n}",
            count(c.violations.len(), "invariant violation"),
            count(failing.len(), "mission")
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::invariants::Violation;
    use crate::sim::SeedRecord;

    fn record(seed: u64, covered: usize, violation: bool) -> SeedRecord {
        SeedRecord {
            seed,
            outcome: if covered == 4 {
                "covered"
            } else {
                "not covered"
            }
            .into(),
            end_s: 600.0,
            full_coverage_s: (covered == 4).then_some(100.0),
            formation_s: Some(50.0),
            frames_per_follower: 10.0,
            covered,
            places: 4,
            flown_assignment_m: 100.0 * covered as f64,
            centralized_m: 400.0,
            gap_pct: (covered as f64 / 4.0 - 1.0) * 100.0,
            faults: vec![crate::sim::faults::SimFault::parse("30:3:die").unwrap()],
            violations: if violation {
                vec![Violation {
                    invariant: "separation",
                    message: "systems 3 and 4 2.0 m apart".into(),
                    t_s: 12.0,
                }]
            } else {
                vec![]
            },
            closest: None,
            wall_s: 0.1,
            incident: None,
        }
    }

    #[test]
    fn every_uncovered_or_failing_seed_gets_its_faults_and_one_replay_command() {
        let missions = vec![record(4, 4, false), record(5, 2, false), record(6, 4, true)];
        let violations = missions
            .iter()
            .flat_map(|m| {
                m.violations.iter().map(|v| campaign::SeedViolation {
                    seed: m.seed,
                    violation: v.clone(),
                })
            })
            .collect();
        let c = campaign::Campaign {
            mission: "m".into(),
            first_seed: 4,
            end_seed: 7,
            faults: "30:3:die".into(),
            defects: None,
            covered: 2,
            missions,
            violations,
        };
        let text = summary_text(
            &c,
            &ReplayArgs {
                mission: Some(std::path::Path::new("m.toml")),
                incidents: None,
                faults: Some("30:3:die"),
                time_limit: None,
            },
            1.0,
        );
        assert!(text.contains("3 missions (seeds 4..7)"), "{text}");
        assert!(text.contains("1 violation in 1 mission\n"), "{text}");
        assert!(
            text.contains("seed 5: not covered, 2 of 4 places held at the end; faults: 30:3:die"),
            "{text}"
        );
        assert!(text.contains("seed 6: separation at 12.0 s"), "{text}");
        let replays: Vec<&str> = text.lines().filter(|l| l.starts_with("replay:")).collect();
        assert_eq!(
            replays,
            [
                "replay: firewatch simulate m.toml --seeds 5 --faults '30:3:die'",
                "replay: firewatch simulate m.toml --seeds 6 --faults '30:3:die'",
            ]
        );
        // Seed 5 held half the places on half the optimum's distance: it
        // is not in the gap, which is that of seeds 4 and 6 (0 %).
        assert!(
            text.contains(
                "gap to the optimum +0.00 % (mean over the 2 missions that held every place)"
            ),
            "{text}"
        );
        assert!(
            text.contains("mean full coverage 100.0 s (over the 2 missions that reached it)"),
            "{text}"
        );
    }
}
