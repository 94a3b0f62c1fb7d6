//! `firewatch plan`: one scenario with every method.

use std::path::PathBuf;

use anyhow::Context;
use serde::Serialize;

use super::out::OutDir;
use super::preflight::shortfall;
use super::{CliError, Common};
use crate::coalition::evaluate::{evaluate, EvalOptions, ScenarioRecord};
use crate::coalition::placement::Placement;
use crate::coalition::{Instance, Method};
use crate::model::FireZone;
use crate::report;

/// Arguments of `firewatch plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    #[command(flatten)]
    common: Common,
}

#[derive(Serialize)]
struct PlanJson<'a> {
    mission: &'a str,
    fire: &'a FireZone,
    fire_area_m2: f64,
    placement: &'a Placement,
    placement_note: Option<String>,
    scenario: &'a ScenarioRecord,
}

pub(super) fn run(a: PlanArgs) -> Result<(), CliError> {
    let mission = a.common.load()?;
    super::tell_repairs(&mission);
    let seed = a.common.seed.unwrap_or(mission.mission.seed);
    let out = a
        .common
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/plan"));
    let mut dir = OutDir::claim(&out, a.common.force)?;
    let inst = Instance::generate(&mission, seed);
    let note = inst.placement.shortfall();
    if let Some(n) = &note {
        eprintln!("warning: {n}");
    }
    let rec = evaluate(&inst, &EvalOptions::from_mission(&mission)).context("evaluation failed")?;
    let written = write(&mut dir, &mission, &inst, &rec, note, &a.common.methods());
    if written.is_err() {
        dir.abandon();
    }
    let (plan_path, geo_path) = written?;
    print_table(&mission, &inst, &rec, seed, &a.common.methods());
    println!(
        "wrote {}, {}, {}.png, {}.svg",
        plan_path.display(),
        geo_path.display(),
        out.join("plan").display(),
        out.join("plan").display()
    );
    match shortfall(&inst, &rec.methods.centralized.assignment) {
        Some(why) => Err(CliError::Infeasible(format!(
            "infeasible mission: {why} (`firewatch run --partial` flies the places that can be filled)"
        ))),
        None => Ok(()),
    }
}

/// plan.json, plan.geojson and the picture, each whole; the paths of the
/// first two.
fn write(
    dir: &mut OutDir,
    mission: &crate::model::Mission,
    inst: &Instance,
    rec: &ScenarioRecord,
    note: Option<String>,
    methods: &[Method],
) -> Result<(PathBuf, PathBuf), CliError> {
    let panels: Vec<(Method, &_)> = methods.iter().map(|m| (*m, rec.methods.get(*m))).collect();

    let json = serde_json::to_string_pretty(&PlanJson {
        mission: &mission.mission.name,
        fire: &inst.scenario.fire,
        fire_area_m2: inst.scenario.fire.area_m2(),
        placement: &inst.placement,
        placement_note: note,
        scenario: rec,
    })
    .context("cannot encode plan")?;
    let plan_path = dir.write("plan.json", json.as_bytes())?;
    let geo = serde_json::to_string_pretty(&report::geojson::plan(inst, &panels))
        .context("cannot encode GeoJSON")?;
    let geo_path = dir.write("plan.geojson", geo.as_bytes())?;
    dir.draw("plan", &["png", "svg"], "the Fig. 3 picture", |base| {
        report::fig3::draw(inst, &panels, base)
    })?;
    Ok((plan_path, geo_path))
}

/// The scenario and a table of the methods on standard output.
fn print_table(
    mission: &crate::model::Mission,
    inst: &Instance,
    rec: &ScenarioRecord,
    seed: u64,
    methods: &[Method],
) {
    println!(
        "{}: seed {seed}, {} followers ({} eligible), {} coalitions x {} sectors, fire {:.1} km2",
        mission.mission.name,
        inst.followers().len(),
        rec.drones.iter().filter(|d| d.eligible).count(),
        inst.coalitions.len(),
        mission.coalitions.sectors,
        inst.scenario.fire.area_m2() / 1e6
    );
    for c in &inst.coalitions {
        println!(
            "  coalition {}: centre ({:.0}, {:.0}) m, {:.1} % over the fire",
            c.id + 1,
            c.centre.x,
            c.centre.y,
            c.overlap * 100.0
        );
    }
    let best = rec.methods.centralized.total_distance_m;
    println!(
        "{:<12} {:>7} {:>12} {:>9} {:>9} {:>7} {:>6} {:>9}",
        "method", "filled", "distance m", "gap", "messages", "rounds", "L->L", "formed s"
    );
    for m in methods {
        let r = rec.methods.get(*m);
        let gap = if best > 0.0 {
            (r.total_distance_m - best) / best * 100.0
        } else {
            0.0
        };
        println!(
            "{:<12} {:>3}/{:<3} {:>12.0} {:>8.2}% {:>9} {:>7} {:>6} {:>9.2}",
            m.name(),
            r.filled,
            inst.places().len(),
            r.total_distance_m,
            gap,
            r.messages,
            r.rounds,
            r.leader_to_leader_messages,
            r.formation_time_s
        );
        let members: Vec<String> = r
            .assignment
            .iter()
            .map(|a| format!("S{}{}<-U{}", a.coalition + 1, a.sector + 1, a.drone + 1))
            .collect();
        println!("             {}", members.join(" "));
    }
}
