//! `firewatch simulate`: whole missions in one deterministic simulation.
//! (a) a seed without faults flies the assignment `firewatch run` flies on
//! the same mission; (b) the replacement and succession scenarios of
//! tests/run_mission.rs, with their assertions, in simulated time; (c) a
//! campaign's result does not depend on the number of threads; (d)
//! campaigns on the paper's Fig. 3 and Fig. 4 missions: without faults no
//! invariant breaks; with random faults the safety invariants hold (the
//! liveness and separation violations random faults still find are the
//! open work listed in docs/simulation.md).

use std::path::{Path, PathBuf};
use std::process::Command;

use firewatch::model::Mission;
use firewatch::sim::campaign::{self, FaultPlan};
use firewatch::sim::{default_limit_s, simulate, SimFault};
use serde_json::Value;

fn path(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn mission(p: &str) -> Mission {
    Mission::load(&path(p)).expect("the mission file")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("firewatch-sim-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn faults(specs: &[&str]) -> Vec<SimFault> {
    specs.iter().map(|s| SimFault::parse(s).unwrap()).collect()
}

/// (coalition, sector, follower) of every place flown.
fn places(flown: &Value) -> Vec<(u64, u64, u64)> {
    let mut v: Vec<_> = flown
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["coalition"].as_u64().unwrap(),
                a["sector"].as_u64().unwrap(),
                a["drone"].as_u64().unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_seed_without_faults_flies_what_firewatch_run_flies() {
    let m = mission("tests/missions/gcs_small.toml");
    let sim = simulate(&m, 0, &[], default_limit_s(&m)).unwrap();
    let r = &sim.record;
    assert_eq!(r.outcome, "covered", "{r:?}");
    assert!(r.violations.is_empty(), "{:?}", r.violations);
    assert!(r.gap_pct.abs() < 0.005, "{} %", r.gap_pct);
    let simulated = places(&serde_json::to_value(&sim.report.flown).unwrap());
    assert_eq!(simulated.len(), 4, "{simulated:?}");

    // The same mission over real sockets at its speedup (10x).
    let out = scratch("run").join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("run")
        .arg(path("tests/missions/gcs_small.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--wall-limit", "200"])
        .output()
        .unwrap();
    let report: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("report.json"))
            .unwrap_or_else(|e| panic!("no report ({e}): {}", String::from_utf8_lossy(&o.stderr))),
    )
    .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(
        places(&report["flown"]),
        simulated,
        "flown by firewatch run vs simulated"
    );
    println!(
        "simulated: {simulated:?}, full coverage at {:?} s (run: {} s), {:.2} s of wall time",
        r.full_coverage_s, report["full_coverage_s"], r.wall_s
    );
}

fn fig3(specs: &[&str]) -> Value {
    let m = mission("mission_configs/paper_fig3.toml");
    let o = simulate(&m, 0, &faults(specs), default_limit_s(&m)).unwrap();
    println!(
        "{specs:?}: {} at {:.0} s, {:.2} s of wall time, violations {:?}",
        o.record.outcome, o.record.end_s, o.record.wall_s, o.record.violations
    );
    assert!(o.record.violations.is_empty(), "{:?}", o.record.violations);
    serde_json::to_value(&o.report).unwrap()
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"))
}

#[test]
fn a_follower_killed_mid_mission_is_replaced_and_coverage_restored() {
    // As tests/run_mission.rs: instance 9 (follower 6) holds coalition 0's
    // sector 0 in the optimum; it dies at 400 s, after full coverage.
    let r = fig3(&["400:9:die"]);
    assert_eq!(r["goal_met"], true, "covered again at the end");
    let restorations = r["restorations"].as_array().unwrap();
    assert_eq!(restorations.len(), 1, "{restorations:?}");
    let (lost, back) = (
        restorations[0][0].as_f64().unwrap(),
        restorations[0][1].as_f64().expect("restored"),
    );
    assert!(lost >= 400.0 && back > lost, "{lost} -> {back}");
    let flown = r["flown"].as_array().unwrap();
    let holder = flown
        .iter()
        .find(|a| a["coalition"] == 0 && a["sector"] == 0)
        .expect("coalition 0 sector 0 covered");
    assert_ne!(holder["drone"], 6);
    assert_eq!(flown.len(), 9);
    // The place's gap is the report's one gap, as long as the restoration
    // took, and the time-weighted coverage shows it.
    let c = &r["coverage"];
    let gaps = c["gaps"].as_array().unwrap();
    assert_eq!(gaps.len(), 1, "{gaps:?}");
    let g = &gaps[0];
    assert_eq!(
        (g["coalition"].as_u64(), g["sector"].as_u64()),
        (Some(0), Some(0))
    );
    assert_eq!(g["closed"], true);
    assert_eq!((f(g, "from_s"), f(g, "to_s")), (lost, back));
    assert_eq!(f(c, "longest_gap_s"), back - lost);
    let (from, to) = (f(c, "from_s"), f(c, "to_s"));
    let expected = 1.0 - (back - lost) / (to - from) / 9.0;
    let tw = f(c, "time_weighted");
    assert!((tw - expected).abs() < 1e-9, "{tw} against {expected}");
}

#[test]
fn a_leader_killed_is_succeeded_by_its_member_with_the_longest_battery() {
    // As tests/run_mission.rs: instance 0 leads coalition 0 and dies at
    // 400 s; at 440 s instance 16 (follower 13, coalition 0's sector 1)
    // dies too and the successor recruits its replacement.
    let r = fig3(&["400:0:die", "440:16:die"]);
    assert_eq!(r["goal_met"], true, "covered again at the end");
    assert_eq!(r["leader_to_leader"], 0);
    let successions = r["successions"].as_array().unwrap();
    assert_eq!(successions.len(), 1, "{successions:?}");
    let x = &successions[0];
    assert_eq!(x["coalition"], 0);
    let at = f(x, "at_s");
    assert!(at > 400.0 && at < 430.0, "succeeded at {at} s");
    let successor = x["follower"].as_u64().unwrap();
    let flown = r["flown"].as_array().unwrap();
    assert_eq!(flown.len(), 9);
    let holders: Vec<(u64, u64)> = flown
        .iter()
        .filter(|a| a["coalition"] == 0)
        .map(|a| (a["sector"].as_u64().unwrap(), a["drone"].as_u64().unwrap()))
        .collect();
    assert_eq!(holders.len(), 3, "{holders:?}");
    let replacement = holders.iter().find(|(s, _)| *s == 1).unwrap().1;
    assert_ne!(replacement, 13, "follower 13 died");
    assert_ne!(replacement, successor);
    let originals: Vec<u64> = holders
        .iter()
        .map(|h| h.1)
        .filter(|&d| d != replacement)
        .collect();
    assert!(
        originals.contains(&successor),
        "{successor} not in {holders:?}"
    );
    let battery = |follower: u64| {
        r["drones"]
            .as_array()
            .unwrap()
            .iter()
            .find(|d| d["role"]["Follower"] == follower)
            .and_then(|d| d["battery_s"].as_f64())
            .unwrap_or_else(|| panic!("battery of follower {follower}"))
    };
    for &o in &originals {
        assert!(
            battery(successor) >= battery(o),
            "follower {o} has more battery"
        );
    }
    let restorations = r["restorations"].as_array().unwrap();
    assert_eq!(restorations.len(), 1, "{restorations:?}");
    let (lost, back) = (
        restorations[0][0].as_f64().unwrap(),
        restorations[0][1].as_f64().expect("restored"),
    );
    assert!(lost >= 440.0 && back > lost, "{lost} -> {back}");
}

/// `campaign.json` of `firewatch simulate ARGS`, without its wall times.
fn campaign_json(name: &str, args: &[&str]) -> Value {
    let out = scratch(name);
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("simulate")
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    println!("{}", String::from_utf8_lossy(&o.stdout));
    let mut v: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("campaign.json")).unwrap_or_else(|e| {
            panic!(
                "no campaign.json ({e}): {}",
                String::from_utf8_lossy(&o.stderr)
            )
        }),
    )
    .unwrap();
    for m in v["missions"].as_array_mut().unwrap() {
        m.as_object_mut().unwrap().remove("wall_s").expect("wall_s");
    }
    v
}

#[test]
fn a_campaign_does_not_depend_on_the_number_of_threads() {
    let m = path("tests/missions/gcs_small.toml");
    let m = m.to_str().unwrap();
    let args = |t| [m, "--seeds", "0..8", "--faults", "random", "--threads", t];
    let one = campaign_json("t1", &args("1"));
    let two = campaign_json("t2", &args("2"));
    assert_eq!(one["missions"].as_array().unwrap().len(), 8);
    for mission in one["missions"].as_array().unwrap() {
        assert!(
            mission["faults"].as_array().unwrap().len() >= 3,
            "{mission}"
        );
    }
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
}

/// A campaign of `seeds` on `path_` with `plan`; prints every violation
/// with its replay line.
fn campaign_of(
    path_: &str,
    seeds: std::ops::Range<u64>,
    plan: &FaultPlan,
    spec: &str,
) -> campaign::Campaign {
    let m = mission(path_);
    let wall = std::time::Instant::now();
    let c = campaign::run(
        &m,
        seeds.clone(),
        plan,
        spec,
        0,
        default_limit_s(&m),
        &|_| {},
    )
    .unwrap();
    let faults: usize = c.missions.iter().map(|m| m.faults.len()).sum();
    println!(
        "{path_}: {} missions, {faults} faults, {} covered at the end, {} violations, {:.1} s of wall time",
        c.missions.len(),
        c.covered,
        c.violations.len(),
        wall.elapsed().as_secs_f64()
    );
    for v in &c.violations {
        println!(
            "seed {}: {} at {:.1} s: {} (replay: firewatch simulate {path_} --seeds {}..{} --faults {spec})",
            v.seed,
            v.violation.invariant,
            v.violation.t_s,
            v.violation.message,
            v.seed,
            v.seed + 1
        );
    }
    c
}

/// Without faults every invariant holds: full coverage at the centralized
/// optimum wherever the scenario can be covered, one holder per sector,
/// separation, no leader-to-leader frame.
/// (Fig. 4's setup has more places than followers can fill: the
/// fillable-places invariant checks what can be covered.)
fn clean(path_: &str, covered_at_least: usize) {
    let c = campaign_of(path_, 0..8, &FaultPlan::None, "none");
    assert!(c.covered >= covered_at_least, "{} of 8 covered", c.covered);
    assert!(c.violations.is_empty(), "{} violations", c.violations.len());
}

#[test]
fn eight_seeds_of_fig3_without_faults_break_no_invariant() {
    clean("mission_configs/paper_fig3.toml", 6);
}

#[test]
fn eight_seeds_of_fig4_without_faults_break_no_invariant() {
    clean("mission_configs/paper_fig4.toml", 0);
}

/// 50 seeds of random faults (3 to 5 per mission: vehicles and leaders
/// dying, silent autopilots, battery failsafes, GPS loss, loss bursts,
/// duplicated and reordered frames, floods of forged frames), every
/// invariant of src/sim/invariants.rs checked at every step: none breaks.
/// A failure prints each violation with its replay line.
fn fifty_random_seeds(path_: &str) {
    let c = campaign_of(path_, 0..50, &FaultPlan::Random, "random");
    assert_eq!(c.missions.len(), 50);
    assert!(c.missions.iter().all(|m| m.faults.len() >= 3));
    assert!(c.violations.is_empty(), "{} violations", c.violations.len());
}

#[test]
fn fifty_seeds_of_fig3_with_random_faults_break_no_invariant() {
    fifty_random_seeds("mission_configs/paper_fig3.toml");
}

#[test]
fn fifty_seeds_of_fig4_with_random_faults_break_no_invariant() {
    fifty_random_seeds("mission_configs/paper_fig4.toml");
}

#[test]
fn a_drones_own_frames_replayed_by_a_flood_never_reach_its_negotiation() {
    // Found by the campaign (fig4, seed 17 of `--faults random`): a flood
    // replayed system 15's own frame to it, and its verifier, which keeps
    // no stream of the drone's own frames, took it as new.
    let m = mission("mission_configs/paper_fig4.toml");
    let faults = FaultPlan::Random.faults(&m, 17);
    assert!(
        faults.iter().any(|f| f.to_string().contains(":flood:")),
        "{faults:?}"
    );
    let o = simulate(&m, 17, &faults, default_limit_s(&m)).unwrap();
    let forged: Vec<_> = o
        .record
        .violations
        .iter()
        .filter(|v| v.invariant == "forged-never-negotiates")
        .collect();
    assert!(forged.is_empty(), "{forged:?}");
}

#[test]
fn bad_seeds_and_faults_exit_2_naming_the_option() {
    let m = path("tests/missions/gcs_small.toml");
    for (args, says) in [
        (vec!["--seeds", "5..3"], "--seeds 5..3"),
        (vec!["--seeds", "x"], "--seeds x"),
        (vec!["--faults", "10:1:explode"], "--faults 10:1:explode"),
        (vec!["--faults", "10:99:die"], "fault 10:99:die"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .arg("simulate")
            .arg(&m)
            .args(&args)
            .arg("--out")
            .arg(scratch("bad"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn report_writes_a_single_seeds_report_and_refuses_several_seeds() {
    let m = path("tests/missions/gcs_small.toml");
    let out = scratch("report");
    let run = |seeds: &str| {
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .args([
                "simulate",
                m.to_str().unwrap(),
                "--seeds",
                seeds,
                "--report",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap()
    };
    let o = run("0..2");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--report needs a single seed"), "{err}");
    assert!(!out.join("campaign.json").exists(), "refused before flying");
    let o = run("0..1");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("watch: time-weighted coverage"), "{text}");
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let tw = f(&r["coverage"], "time_weighted");
    assert!((0.0..=1.0).contains(&tw), "{tw}");
    assert!(out.join("coverage.svg").exists() && out.join("coverage.png").exists());
}
