//! `firewatch montecarlo`: many random scenarios in parallel.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ParallelProgressIterator, ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use super::out::OutDir;
use super::{CliError, Common};
use crate::coalition::evaluate::{evaluate, EvalOptions, ScenarioRecord};
use crate::coalition::summary::Summary;
use crate::coalition::{Instance, Method};
use crate::report;

/// Arguments of `firewatch montecarlo`.
#[derive(Debug, clap::Args)]
pub struct MonteCarloArgs {
    #[command(flatten)]
    common: Common,
    /// Scenarios; default from the mission file.
    #[arg(long)]
    runs: Option<usize>,
    /// Worker threads (results do not depend on it); default every core.
    #[arg(long)]
    threads: Option<usize>,
    /// Skip the MILP cross-check of the centralized optimum.
    #[arg(long)]
    no_verify: bool,
}

#[derive(Serialize)]
struct Output<'a> {
    mission: &'a str,
    runs: usize,
    first_seed: u64,
    network_loss: f64,
    scenarios: &'a [ScenarioRecord],
    summary: &'a Summary,
}

pub(super) fn run(a: MonteCarloArgs) -> Result<(), CliError> {
    let mission = a.common.load()?;
    let runs = a.runs.unwrap_or(mission.mission.runs);
    if runs == 0 {
        return Err(CliError::Usage("--runs must be at least 1".into()));
    }
    let first = a.common.seed.unwrap_or(mission.mission.seed);
    let out = a
        .common
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/montecarlo"));
    let mut dir = OutDir::claim(&out, a.common.force)?;
    let mut opts = EvalOptions::from_mission(&mission);
    opts.verify = !a.no_verify;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let bar = ProgressBar::new(runs as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} scenarios {elapsed}")
            .expect("static template"),
    );
    let records: Result<Vec<ScenarioRecord>, _> = pool.install(|| {
        (0..runs as u64)
            .into_par_iter()
            .progress_with(bar.clone())
            .map(|i| evaluate(&Instance::generate(&mission, first + i), &opts))
            .collect()
    });
    bar.finish_and_clear();
    let records = records.context("evaluation failed")?;
    let summary = Summary::of(&records);
    let json = serde_json::to_string_pretty(&Output {
        mission: &mission.mission.name,
        runs,
        first_seed: first,
        network_loss: mission.network.loss,
        scenarios: &records,
        summary: &summary,
    })
    .context("cannot encode results")?;
    let path = dir.write("montecarlo.json", json.as_bytes())?;
    let methods = a.common.methods();
    dir.draw("fig4", &["png", "svg"], "the Fig. 4 picture", |base| {
        report::fig4::draw(&records, &methods, base)
    })?;
    print_table(
        &summary,
        &methods,
        &mission.mission.name,
        runs,
        mission.network.loss,
    );
    println!(
        "wrote {}, {}.png, {}.svg",
        path.display(),
        out.join("fig4").display(),
        out.join("fig4").display()
    );
    let places = mission.coalitions.count * mission.coalitions.sectors;
    if mission.followers.count < places {
        return Err(CliError::Infeasible(format!(
            "infeasible mission: the mission has {} followers for {places} places (followers.count): {} places stayed empty over the runs",
            mission.followers.count,
            summary.get(Method::Centralized).empty_places
        )));
    }
    Ok(())
}

fn print_table(s: &Summary, methods: &[Method], name: &str, runs: usize, loss: f64) {
    println!("{name}: {runs} scenarios, swarm loss {:.0} %", loss * 100.0);
    println!(
        "centralized optimum cross-checked by MILP in {}/{} scenarios; placement reached the overlap target in {}/{}",
        s.centralized_verified, s.runs, s.placement_reached, s.runs
    );
    println!(
        "{:<12} {:>11} {:>9} {:>9} {:>10} {:>8} {:>7} {:>9} {:>7} {:>8} {:>9}",
        "method",
        "mean dist m",
        "gap mean",
        "mean gap",
        "worst gap",
        "same",
        "empty",
        "msg/foll",
        "rounds",
        "L->L",
        "formed s"
    );
    for m in methods {
        let r = s.get(*m);
        println!(
            "{:<12} {:>11.0} {:>8.3}% {:>8.3}% {:>9.3}% {:>4}/{:<3} {:>7} {:>9.1} {:>7.1} {:>8} {:>9.2}",
            r.method,
            r.mean_total_distance_m,
            r.gap_of_means_pct,
            r.mean_gap_pct,
            r.worst_gap_pct,
            r.same_filled_scenarios,
            s.runs,
            r.empty_places,
            r.messages_per_follower,
            r.mean_rounds,
            r.leader_to_leader_messages,
            r.mean_formation_time_s
        );
    }
    println!(
        "{:<12} {:>27} {:>27} {:>27}",
        "per scenario", "frames per follower", "bid rounds", "formation time s"
    );
    println!(
        "{:<12} {:>9}{:>9}{:>9} {:>9}{:>9}{:>9} {:>9}{:>9}{:>9}",
        "method", "median", "p90", "worst", "median", "p90", "worst", "median", "p90", "worst"
    );
    for m in methods.iter().filter(|m| **m != Method::Centralized) {
        let r = s.get(*m);
        let (f, b, t) = (r.frames_per_follower, r.rounds, r.formation_time_s);
        println!(
            "{:<12} {:>9.1}{:>9.1}{:>9.1} {:>9.1}{:>9.1}{:>9.0} {:>9.2}{:>9.2}{:>9.2}",
            r.method, f.median, f.p90, f.worst, b.median, b.p90, b.worst, t.median, t.p90, t.worst
        );
    }
}
