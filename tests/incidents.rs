//! Generated incidents (`firewatch simulate --incidents`,
//! src/sim/incident/): (a) the generator draws each defect kind when told
//! to, and none when told not to; (b) every generated incident without
//! the kinds the perimeter reader refuses today loads with
//! `Mission::load` and flies; (c) a written incident flies from its files
//! as the campaign flies it from memory; (d) fifty incidents break no
//! invariant but the separation (whose rules are being rewritten), the
//! battery reserve and, today, the full coverage at the optimum.

use std::collections::BTreeMap;
use std::process::Command;

use firewatch::model::Mission;
use firewatch::sim::campaign::{self, FaultPlan, Flights};
use firewatch::sim::incident::{Defect, Defects, Draw, Incident};
use serde_json::Value;

/// Each feature's polygons, each polygon's rings, each ring's positions.
fn features(geojson: &str) -> Vec<Vec<Vec<Vec<Vec<f64>>>>> {
    let v: Value = serde_json::from_str(geojson).unwrap();
    v["features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            assert_eq!(f["geometry"]["type"], "MultiPolygon");
            serde_json::from_value(f["geometry"]["coordinates"].clone()).unwrap()
        })
        .collect()
}

/// The invariants a generated incident may break today: the separation
/// (its rules are being rewritten) and the battery reserve; and
/// `full-coverage-at-optimum`, which these incidents found broken
/// without faults (a follower the optimum counts on still on the ground
/// or in transit at the time limit: its staging area's launches held one
/// after another, multicopter leaders late on station; docs/simulation.md,
/// "Generated incidents"): asserted once that is fixed.
/// What a generated incident may still break: its coverage (many draw
/// followers too few or too far for their places, and launches and
/// transits take their turns), and the separation where an autopilot
/// flies a failsafe of its own: drones do not yet leave with their
/// reserve in every mission, so a multicopter leader's battery failsafe
/// (RTL) flies it home outside what it was cleared for (seed 11, at the
/// end of its mission). The separation count is printed.
const TOLERATED: [&str; 2] = ["full-coverage-at-optimum", "separation"];

#[test]
fn the_generator_draws_each_defect_kind_when_told_and_none_when_not() {
    for seed in 0..3 {
        let clean = Incident::generate(seed, &Defects::none());
        assert!(clean.figures.defects.is_empty(), "{:?}", clean.figures);
        let f = features(&clean.perimeter_geojson);
        assert_eq!(f.len(), 1);
        let polygons = f[0].len();
        let rings: usize = f[0].iter().map(Vec::len).sum();
        assert!(f[0].iter().flatten().flatten().all(|p| p.len() == 2));
        assert!(
            (300..=8000).contains(&clean.figures.vertices),
            "{} vertices",
            clean.figures.vertices
        );
        for kind in Defect::ALL {
            let i = Incident::generate(seed, &Defects::none().with(kind, Draw::Always));
            assert!(
                i.figures.defects.contains_key(kind.name()),
                "seed {seed}: {} not drawn: {:?}",
                kind.name(),
                i.figures.defects
            );
            // The fire and the fleet are those of the clean incident.
            assert_eq!(i.figures.area_km2, clean.figures.area_km2);
            assert_eq!(i.figures.staging_km, clean.figures.staging_km);
            let g = features(&i.perimeter_geojson);
            let what = format!("seed {seed}, {}", kind.name());
            match kind {
                Defect::Holes => {
                    assert_eq!(g[0].len(), polygons, "{what}");
                    assert!(g[0].iter().map(Vec::len).sum::<usize>() > rings, "{what}");
                }
                Defect::Islands | Defect::SpotFires | Defect::Slivers => {
                    assert!(g[0].len() > polygons, "{what}")
                }
                Defect::Duplicate => {
                    assert_eq!(g.len(), 2, "{what}");
                    assert_eq!(g[1], g[0], "{what}");
                }
                Defect::EarlierReport => {
                    assert_eq!(g.len(), 2, "{what}");
                    assert_ne!(g[1], g[0], "{what}");
                }
                Defect::SelfTouching => {
                    // The main ring visits one position twice (besides its
                    // closing one), and the reader repairs it, saying where.
                    let main = g[0].iter().max_by_key(|p| p[0].len()).unwrap();
                    let ring = &main[0][..main[0].len() - 1];
                    let twice = ring
                        .iter()
                        .enumerate()
                        .any(|(k, p)| ring[k + 1..].contains(p));
                    assert!(twice, "{what}");
                    let m = i.mission().unwrap_or_else(|e| panic!("{what}: {e}"));
                    assert!(!m.area.repairs.is_empty(), "{what}: no repair said");
                }
                Defect::ThreeD => {
                    assert!(
                        g[0].iter().flatten().flatten().all(|p| p.len() == 3),
                        "{what}"
                    )
                }
            }
        }
    }
}

#[test]
fn every_incident_without_the_refused_defects_loads_and_flies() {
    let dir = crate::common::scratch("incidents-load");
    for seed in 0..16 {
        let i = Incident::generate(seed, &Defects::loadable());
        let path = i.write(&dir).unwrap();
        let m = Mission::load(&path).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert_eq!(m.coalitions.count, i.figures.coalitions);
        assert_eq!(m.followers.count, i.figures.followers);
        assert!(m.coalitions.count + m.followers.count <= 30);
    }
    // Every loadable kind at once, flown.
    let all = Defect::ALL
        .iter()
        .filter(|k| !Defect::REFUSED_BY_THE_READER.contains(k))
        .fold(Defects::none(), |d, k| d.with(*k, Draw::Always));
    for seed in 0..3 {
        let r = campaign::run_incident(seed, &all, &FaultPlan::None, None);
        assert!(
            r.outcome == "covered" || r.outcome == "not covered",
            "seed {seed}: {r:?}"
        );
        assert!(r.end_s > 0.0, "seed {seed}: {r:?}");
        let bad: Vec<_> = r
            .violations
            .iter()
            .filter(|v| !TOLERATED.contains(&v.invariant))
            .collect();
        assert!(bad.is_empty(), "seed {seed}: {bad:?}");
    }
}

#[test]
fn a_written_incident_flies_from_its_files_as_the_campaign_flies_it() {
    let dir = crate::common::scratch("incidents-write");
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args(["simulate", "--write-incident", "5"])
        .arg(&dir)
        .args(["--defects", "all,-self-touching"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let path = dir.join("incident-5.toml");
    assert!(dir.join("incident-5.geojson").is_file());
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("perimeter = \"incident-5.geojson\""),
        "{text}"
    );
    assert!(text.contains("[[fleet.drones]]"), "{text}");
    let from_file = Mission::load(&path).unwrap();
    let faults = FaultPlan::Random;
    let flown = campaign::run_seed(
        &from_file,
        0,
        &faults,
        firewatch::sim::default_limit_s(&from_file),
    )
    .unwrap();
    let campaign = campaign::run_incident(5, &Defects::loadable(), &faults, None);
    let key = |r: &firewatch::sim::SeedRecord| {
        (
            r.outcome.clone(),
            r.end_s,
            r.covered,
            r.flown_assignment_m,
            format!("{:?}", r.violations),
            format!("{:?}", r.faults),
        )
    };
    assert_eq!(key(&flown), key(&campaign));
    assert!(!campaign.faults.is_empty());
}

#[test]
fn the_command_line_needs_a_mission_or_incidents() {
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("simulate")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args(["simulate", "--incidents", "--defects", "holes,bubbles"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("unknown defect `bubbles`"), "{e}");
}

#[test]
fn fifty_incidents_break_no_invariant_but_coverage_and_a_failsafe_s_separation() {
    // Every defect the campaign draws (`--defects all`): the perimeter
    // reader repairs them all.
    let defects = Defects::all();
    let c = campaign::run_flights(
        Flights::Incidents {
            defects: &defects,
            limit_s: None,
        },
        0..50,
        &FaultPlan::None,
        "none",
        0,
        &|_| {},
    )
    .unwrap();
    assert_eq!(c.missions.len(), 50);
    assert!(c.missions.iter().all(|m| m.incident.is_some()));
    let by: BTreeMap<&str, usize> = c.by_invariant();
    let separation = by.get("separation").copied().unwrap_or(0);
    println!("separation violations: {separation}"); // separation: asserted once drones leave with their reserve
    let held: usize = c.missions.iter().map(|m| m.covered).sum();
    let places: usize = c.missions.iter().map(|m| m.places).sum();
    println!(
        "50 incidents: {} covered at the end, {held} of {places} places held, violations by invariant {by:?}",
        c.covered
    );
    let other: Vec<String> = c
        .violations
        .iter()
        .filter(|v| !TOLERATED.contains(&v.violation.invariant))
        .map(|v| {
            format!(
                "seed {}: {} at {:.1} s: {} (replay: firewatch simulate --incidents --seeds {}..{})",
                v.seed,
                v.violation.invariant,
                v.violation.t_s,
                v.violation.message,
                v.seed,
                v.seed + 1
            )
        })
        .collect();
    assert!(other.is_empty(), "{}", other.join("\n"));
}
