//! The `firewatch` commands as a user runs them, checked on what they write.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn firewatch() -> Command {
    Command::new(env!("CARGO_BIN_EXE_firewatch"))
}

fn mission(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("mission_configs")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn montecarlo(out: &Path, extra: &[&str]) -> Value {
    montecarlo_of("paper_fig4.toml", out, extra)
}

fn montecarlo_of(name: &str, out: &Path, extra: &[&str]) -> Value {
    montecarlo_at(&mission(name), out, extra)
}

fn montecarlo_at(mission: &Path, out: &Path, extra: &[&str]) -> Value {
    let status = firewatch()
        .arg("montecarlo")
        .arg(mission)
        .arg("--out")
        .arg(out)
        .args(extra)
        .status()
        .expect("run firewatch");
    assert!(status.success(), "montecarlo failed: {status}");
    let text =
        std::fs::read_to_string(out.join("montecarlo.json")).expect("montecarlo.json written");
    serde_json::from_str(&text).expect("montecarlo.json parses")
}

fn method<'a>(summary: &'a Value, name: &str) -> &'a Value {
    summary["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["method"] == name)
        .unwrap()
}

/// The Fig. 4 claims of the coalition engine, on the paper's 100 scenarios.
fn check_fig4(v: &Value) {
    let scenarios = v["scenarios"].as_array().unwrap();
    assert_eq!(scenarios.len(), 100);
    for s in scenarios {
        let c = &s["methods"]["centralized"];
        let a = &s["methods"]["auction"];
        assert_eq!(
            s["centralized_verified"], true,
            "seed {}: assignment solver and MILP disagree",
            s["seed"]
        );
        assert_eq!(
            a["filled"], c["filled"],
            "seed {}: auction filled a different number of places",
            s["seed"]
        );
        assert_eq!(a["leader_to_leader_messages"], 0);
        assert_eq!(s["methods"]["paper"]["leader_to_leader_messages"], 0);
        // Nobody beats the optimum.
        for m in ["paper", "auction"] {
            let d = s["methods"][m]["total_distance_m"].as_f64().unwrap();
            let filled = s["methods"][m]["filled"].as_u64().unwrap();
            let best = c["total_distance_m"].as_f64().unwrap();
            assert!(
                filled < c["filled"].as_u64().unwrap() || d >= best - 1e-6,
                "seed {}: {m} beat the optimum",
                s["seed"]
            );
        }
    }
    let auction = method(&v["summary"], "auction");
    assert!(
        auction["mean_gap_pct"].as_f64().unwrap() <= 0.1,
        "{auction}"
    );
    assert!(
        auction["worst_gap_pct"].as_f64().unwrap() <= 1.0,
        "{auction}"
    );
    assert_eq!(auction["same_filled_scenarios"], 100);
    let paper = method(&v["summary"], "paper");
    assert!(paper["gap_of_means_pct"].as_f64().is_some());
}

/// The places (coalition, sector) a method filled in a scenario.
fn places(s: &Value, m: &str) -> Vec<(u64, u64)> {
    let mut v: Vec<(u64, u64)> = s["methods"][m]["assignment"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["coalition"].as_u64().unwrap(),
                a["sector"].as_u64().unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// The bounds of the `global` method (issue 11): in every scenario the
/// places of the optimum, at most `frames` frames per follower and `secs`
/// seconds of formation; over all, mean gap <= 0.1 %, worst <= 1 %.
fn check_global(v: &Value, frames: f64, secs: f64) {
    let scenarios = v["scenarios"].as_array().unwrap();
    assert_eq!(scenarios.len(), 100);
    for s in scenarios {
        let g = &s["methods"]["global"];
        let seed = &s["seed"];
        assert_eq!(
            places(s, "global"),
            places(s, "centralized"),
            "seed {seed}: global filled other places than the optimum"
        );
        assert_eq!(g["leader_to_leader_messages"], 0, "seed {seed}");
        assert_eq!(g["completed"], true, "seed {seed}");
        let per = g["messages"].as_f64().unwrap() / s["drones"].as_array().unwrap().len() as f64;
        assert!(per <= frames, "seed {seed}: {per} frames per follower");
        let t = g["formation_time_s"].as_f64().unwrap();
        assert!(t <= secs, "seed {seed}: formed in {t} s");
    }
    let global = method(&v["summary"], "global");
    assert!(global["mean_gap_pct"].as_f64().unwrap() <= 0.1, "{global}");
    assert!(global["worst_gap_pct"].as_f64().unwrap() <= 1.0, "{global}");
    assert!(global["frames_per_follower"]["worst"].as_f64().unwrap() <= frames);
    assert!(global["formation_time_s"]["worst"].as_f64().unwrap() <= secs);
}

#[test]
fn montecarlo_global_is_exact_and_cheap_on_fig3_and_fig4() {
    for name in ["paper_fig3.toml", "paper_fig4.toml"] {
        let v = montecarlo_of(name, &scratch(&format!("global-{name}")), &[]);
        check_global(&v, 40.0, 10.0);
    }
}

#[test]
fn montecarlo_global_is_exact_and_cheap_with_20_percent_loss() {
    for name in ["paper_fig3.toml", "paper_fig4.toml"] {
        let v = montecarlo_of(
            name,
            &scratch(&format!("global-loss-{name}")),
            &["--loss", "0.2"],
        );
        assert_eq!(v["network_loss"], 0.2);
        check_global(&v, 80.0, 20.0);
    }
}

#[test]
fn montecarlo_fig4_auction_matches_the_optimum() {
    let out = scratch("mc");
    let v = montecarlo(&out, &[]);
    check_fig4(&v);
    for f in ["fig4.png", "fig4.svg"] {
        assert!(
            std::fs::metadata(out.join(f)).unwrap().len() > 1000,
            "{f} is empty"
        );
    }
}

/// The auction's exactness under 20 % loss is the algorithm's on a channel
/// it does not saturate. On the default 64 kbit/s channel its collection
/// (every follower quoting every leader at each proposal, every 0.25 s)
/// needs about three times the channel, leaders bid on partial views, and
/// it fills the optimum's places but not always with the optimum's members
/// (docs/results.md).
#[test]
fn montecarlo_fig4_auction_holds_with_20_percent_loss() {
    let out = scratch("mc-loss");
    std::fs::create_dir_all(&out).unwrap();
    let text = std::fs::read_to_string(mission("paper_fig4.toml")).unwrap();
    let ideal = text.replace("[network]\n", "[network]\nbit_rate_bps = 1e12\n");
    assert_ne!(ideal, text);
    let file = out.join("ideal_channel.toml");
    std::fs::write(&file, ideal).unwrap();
    let v = montecarlo_at(&file, &out, &["--loss", "0.2"]);
    assert_eq!(v["network_loss"], 0.2);
    check_fig4(&v);

    let v = montecarlo(
        &scratch("mc-loss-sik"),
        &["--loss", "0.2", "--method", "centralized,auction"],
    );
    let auction = method(&v["summary"], "auction");
    assert_eq!(auction["same_filled_scenarios"], 100, "{auction}");
    assert_eq!(auction["leader_to_leader_messages"], 0, "{auction}");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let one = montecarlo(
        &scratch("mc-t1"),
        &["--runs", "12", "--threads", "1", "--loss", "0.1"],
    );
    let two = montecarlo(
        &scratch("mc-t2"),
        &["--runs", "12", "--threads", "2", "--loss", "0.1"],
    );
    assert_eq!(one["scenarios"], two["scenarios"]);
}

#[test]
fn plan_writes_picture_json_and_geojson() {
    let out = scratch("plan");
    let o = firewatch()
        .arg("plan")
        .arg(mission("paper_fig3.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("centralized")
            && table.contains("auction")
            && table.contains("paper")
            && table.contains("global")
            && table.contains("cbba"),
        "{table}"
    );
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let s = &plan["scenario"];
    assert_eq!(s["drones"].as_array().unwrap().len(), 24);
    assert_eq!(s["coalitions"].as_array().unwrap().len(), 3);
    assert!(s["coalitions"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["slots"].as_array().unwrap().len() == 3));
    // Some followers fail the property check (red stars in the picture).
    assert!(s["drones"]
        .as_array()
        .unwrap()
        .iter()
        .any(|d| d["eligible"] == false));
    let geo: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.geojson")).unwrap()).unwrap();
    let kinds: Vec<&str> = geo["features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["properties"]["kind"].as_str().unwrap())
        .collect();
    for k in [
        "fire",
        "coalition_zone",
        "leader",
        "sector_point",
        "follower",
        "assignment",
    ] {
        assert!(kinds.contains(&k), "no {k} in the GeoJSON");
    }
    // Coordinates are WGS84 near the mission's origin.
    let lon = geo["features"][0]["geometry"]["coordinates"][0][0][0]
        .as_f64()
        .unwrap();
    assert!((-111.8..-111.6).contains(&lon), "{lon}");
    for f in ["plan.png", "plan.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000);
    }
}

#[test]
fn a_bad_mission_exits_2_naming_file_line_and_field() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(mission("paper_fig4.toml"))
        .unwrap()
        .replace("sectors = 2", "sectors = 0");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    let o = firewatch()
        .arg("plan")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml:") && err.contains("coalitions.sectors"),
        "{err}"
    );
    let line: usize = err
        .split("bad.toml:")
        .nth(1)
        .unwrap()
        .split(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(
        std::fs::read_to_string(&bad)
            .unwrap()
            .lines()
            .nth(line - 1)
            .unwrap()
            .trim(),
        "sectors = 0"
    );
}

#[test]
fn more_sectors_than_altitude_bands_exits_2_naming_the_separation() {
    let dir = scratch("bands");
    std::fs::create_dir_all(&dir).unwrap();
    // Six sectors need six follower bands 15 m apart between 40 m and
    // 105 m: there is room for five.
    let text = std::fs::read_to_string(mission("paper_fig4.toml"))
        .unwrap()
        .replace("sectors = 2", "sectors = 6");
    let bad = dir.join("bands.toml");
    std::fs::write(&bad, &text).unwrap();
    let o = firewatch()
        .arg("plan")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bands.toml:23:")
            && err.contains("coalitions.sectors")
            && err.contains("fleet.separation_m")
            && err.contains("6 sectors per coalition need 6 follower altitude bands")
            && err.contains("room for 5"),
        "{err}"
    );
    // Closer bands make room (the mission then lacks followers for its 18
    // places: another error).
    std::fs::write(&bad, format!("{text}\n[fleet]\nseparation_m = 12\n")).unwrap();
    let o = firewatch()
        .arg("plan")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("separation_m"), "{err}");
}

#[test]
fn a_missing_mission_exits_2() {
    let o = firewatch()
        .args(["montecarlo", "no/such/mission.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/mission.toml"));
}

#[test]
fn an_impossible_mission_writes_results_then_exits_4_listing_empty_places() {
    let dir = scratch("impossible");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(mission("paper_fig3.toml"))
        .unwrap()
        .replace("count = 24", "count = 5");
    let bad = dir.join("few.toml");
    std::fs::write(&bad, text).unwrap();
    let out = dir.join("out");
    let o = firewatch()
        .arg("plan")
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(4));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("places stay empty")
            && err.contains("5 followers for 9 places")
            && err.contains("S"),
        "{err}"
    );
    // What could be computed was written.
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    assert!(
        plan["scenario"]["methods"]["centralized"]["filled"]
            .as_u64()
            .unwrap()
            <= 5
    );
    assert!(out.join("plan.png").exists());
}
