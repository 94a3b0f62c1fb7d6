//! `firewatch plan`: one scenario with every method.

use std::path::PathBuf;

use anyhow::Context;
use serde::Serialize;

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
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let inst = Instance::generate(&mission, seed);
    let note = inst.placement.shortfall();
    if let Some(n) = &note {
        eprintln!("warning: {n}");
    }
    let rec = evaluate(&inst, &EvalOptions::from_mission(&mission)).context("evaluation failed")?;
    let methods = a.common.methods();
    let panels: Vec<(Method, &_)> = methods.iter().map(|m| (*m, rec.methods.get(*m))).collect();

    let json = serde_json::to_string_pretty(&PlanJson {
        mission: &mission.mission.name,
        fire: &inst.scenario.fire,
        fire_area_m2: inst.scenario.fire.area_m2(),
        placement: &inst.placement,
        placement_note: note,
        scenario: &rec,
    })
    .context("cannot encode plan")?;
    let plan_path = out.join("plan.json");
    std::fs::write(&plan_path, json)
        .with_context(|| format!("cannot write {}", plan_path.display()))?;
    let geo_path = out.join("plan.geojson");
    let geo = serde_json::to_string_pretty(&report::geojson::plan(&inst, &panels))
        .context("cannot encode GeoJSON")?;
    std::fs::write(&geo_path, geo)
        .with_context(|| format!("cannot write {}", geo_path.display()))?;
    report::fig3::draw(&inst, &panels, &out.join("plan"))
        .context("cannot draw the Fig. 3 picture")?;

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
    for m in &methods {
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
    println!(
        "wrote {}, {}, {}.png, {}.svg",
        plan_path.display(),
        geo_path.display(),
        out.join("plan").display(),
        out.join("plan").display()
    );
    match uncovered(&inst, &rec) {
        Some(why) => Err(CliError::Impossible(why)),
        None => Ok(()),
    }
}

/// What keeps even the optimum from filling every place, if anything.
fn uncovered(inst: &Instance, rec: &ScenarioRecord) -> Option<String> {
    let best = &rec.methods.centralized;
    let places = inst.places();
    if best.filled == places.len() {
        return None;
    }
    let empty: Vec<String> = places
        .iter()
        .filter(|p| {
            !best
                .assignment
                .iter()
                .any(|a| a.coalition == p.coalition && a.sector == p.sector)
        })
        .map(|p| format!("S{}{}", p.coalition + 1, p.sector + 1))
        .collect();
    let n = inst.followers().len();
    let eligible = rec.drones.iter().filter(|d| d.eligible).count();
    let reason = if n < places.len() {
        format!(
            "the mission has {n} followers for {} places (followers.count)",
            places.len()
        )
    } else if eligible == 0 {
        "no follower is eligible: none meets the tasks' properties and can reach a coalition with the time on station left (coalitions.tasks, followers.flight_time_s, mission.mission_time_s, fleet.min_stint_s)".to_owned()
    } else {
        format!("only {eligible} of {n} followers are eligible and they cannot reach the rest (coalitions.tasks, followers.flight_time_s, mission.mission_time_s, fleet.min_stint_s)")
    };
    Some(format!(
        "{} of {} places stay empty even in the optimum ({}): {reason}",
        empty.len(),
        places.len(),
        empty.join(", ")
    ))
}
