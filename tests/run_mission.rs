//! Whole missions flown by `firewatch run` over real sockets on loopback:
//! emulated vehicles, the radio medium and one companion per drone. The
//! tests fly the paper's Fig. 3 mission (3 ArduPlane leaders, 24 observers)
//! with one change each, or the small mission of tests/missions, and check
//! the report the runner wrote. ArduPilot
//! vehicles are on TCP (SITL's SERIAL0) unless a test puts them on UDP.
//! The Fig. 3 run with ArduCopter followers also replays its tlogs with
//! pymavlink (tests/py/tlog_separation.py: needs the venv tests/run
//! installs; fails, never skips, without it).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde_json::Value;

fn mission_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mission_configs/paper_fig3.toml"
    ))
    .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("firewatch-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Simulated time per wall time of the test runs: half the mission's 20x,
/// so that a run keeps in step on a loaded 2-core machine (the tests share it
/// with the interop tests' clients).
const SPEEDUP: &str = "10";

/// Fly `text` as a mission; the exit code, the report and the output dir.
fn fly(name: &str, text: &str) -> (Option<i32>, Value, PathBuf) {
    fly_with(name, text, &["--speedup", SPEEDUP])
}

fn fly_with(name: &str, text: &str, args: &[&str]) -> (Option<i32>, Value, PathBuf) {
    let dir = scratch(name);
    let mission = dir.join("mission.toml");
    std::fs::write(&mission, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("run")
        .arg(&mission)
        .arg("--out")
        .arg(&out)
        .args(["--wall-limit", "200"])
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    println!("{stdout}");
    let report: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("report.json")).unwrap_or_else(|e| {
            panic!(
                "no report ({e}):\n{stdout}\n{}",
                String::from_utf8_lossy(&o.stderr)
            )
        }),
    )
    .unwrap();
    (o.status.code(), report, out)
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"))
}

fn check_full_coverage(code: Option<i32>, r: &Value, max_gap: f64) {
    assert_eq!(code, Some(0), "the run exits 0 only with full coverage");
    assert_eq!(r["goal_met"], true);
    assert_eq!(r["flown"].as_array().unwrap().len(), 9, "9 sectors covered");
    assert_eq!(r["members"], serde_json::json!([3, 3, 3]));
    assert_eq!(r["leader_to_leader"], 0);
    let gap = f(r, "flown_assignment_m") / f(r, "centralized_m") - 1.0;
    assert!(gap <= max_gap, "distance gap {gap}");
    // Formation a telemetry radio can carry (issue: at most 40 a follower).
    let per_follower = f(r, "frames_per_follower");
    assert!(per_follower <= 40.0, "{per_follower} frames per follower");
}

#[test]
fn fig3_with_arducopter_followers_reaches_full_coverage_at_the_optimum() {
    let (code, r, out) = fly("ardu", &mission_text());
    check_full_coverage(code, &r, 0.001);
    assert_eq!(r["swarm_rejected"], 0);
    // Every drone was heard; the leaders loiter, the 9 members orbit.
    let drones = r["drones"].as_array().unwrap();
    assert_eq!(drones.len(), 27);
    let loitering = drones.iter().filter(|d| d["phase"] == "Loitering").count();
    assert_eq!(loitering, 3);
    // A tlog per vehicle, in the format mavlogdump reads: 8-byte big-endian
    // microseconds, then a MAVLink frame.
    let tlog = std::fs::read(out.join("tlog/4.tlog")).unwrap();
    assert!(tlog.len() > 10_000);
    assert_eq!(tlog[8], 0xFD, "a MAVLink 2 frame after the timestamp");
    for f in [
        "mission.png",
        "mission.svg",
        "coverage.png",
        "coverage.svg",
        "mission.geojson",
    ] {
        assert!(Path::new(&out.join(f)).exists(), "{f}");
    }
    // Kept apart (issue 12): the tlogs' closest approach between airborne
    // vehicles is at least fleet.separation_m and is the report's.
    let separation = common::run_script(
        "tlog_separation.py",
        &[
            out.join("tlog").display().to_string(),
            out.join("report.json").display().to_string(),
            "--require-min".to_owned(),
        ],
        Duration::from_secs(300),
    );
    println!("{separation}");
    assert!(
        separation.contains("\nOK"),
        "tlog_separation.py said:\n{separation}"
    );
}

/// The mission with its ArduPilot vehicles on UDP (as SITL with `--serial0
/// udpclient:`) instead of TCP.
fn over_udp(text: &str) -> String {
    let t = text.replace("speedup = 20\n", "speedup = 20\nardupilot_link = \"udp\"\n");
    assert!(t.contains("ardupilot_link = \"udp\""));
    t
}

#[test]
fn fig3_with_px4_followers_over_udp_reaches_full_coverage() {
    // PX4 followers on SITL's UDP ports, ArduPlane leaders on UDP too.
    let text = over_udp(&mission_text().replace(
        "follower_autopilot = \"arducopter\"",
        "follower_autopilot = \"px4\"",
    ));
    assert!(text.contains("\"px4\""));
    let (code, r, _) = fly("px4", &text);
    check_full_coverage(code, &r, 0.001);
}

#[test]
fn thirty_percent_loss_on_the_swarm_still_completes_formation() {
    let text = mission_text().replace("loss = 0.0", "loss = 0.3");
    assert!(text.contains("loss = 0.3"));
    let (code, r, _) = fly("loss", &text);
    // Lossy negotiation is within a few percent of the optimum, not exact.
    check_full_coverage(code, &r, 0.15);
    assert!(
        r["radio"]["lost"].as_u64().unwrap() > 1000,
        "{}",
        r["radio"]
    );
}

#[test]
fn a_leader_killed_is_succeeded_and_lost_members_are_replaced() {
    // One run for both failures (tests/simulate.rs flies each on its own,
    // in seconds): instance 0 leads coalition 0 and dies at 400 s, after
    // full coverage; so does instance 12 (follower 9, coalition 1's sector
    // 0 in the optimum), whose leader recruits its replacement. At 440 s
    // instance 16 (follower 13, coalition 0's sector 1) dies too: the
    // successor must recruit its replacement.
    // ArduPlane leaders and ArduCopter followers on UDP.
    let text = over_udp(&mission_text()).replace(
        "speedup = 20\n",
        "speedup = 20\nfaults = [\"400:0:die\", \"400:12:die\", \"440:16:die\"]\n",
    );
    assert!(text.contains("440:16:die"));
    let (code, r, _) = fly("leader", &text);
    assert_eq!(code, Some(0), "covered again at the end");
    assert_eq!(r["leader_to_leader"], 0);
    let successions = r["successions"].as_array().unwrap();
    assert_eq!(successions.len(), 1, "{successions:?}");
    let x = &successions[0];
    assert_eq!(x["coalition"], 0);
    let at = f(x, "at_s");
    assert!(at > 400.0 && at < 430.0, "succeeded at {at} s");
    let successor = x["follower"].as_u64().unwrap();
    // The successor still orbits its own sector of coalition 0; the sector
    // of the member killed after it took over has a new holder.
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
    // Of the original members, the successor has the longest battery left.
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
    // Coalition 1's original leader replaced its lost member.
    let holder_1_0 = flown
        .iter()
        .find(|a| a["coalition"] == 1 && a["sector"] == 0)
        .expect("coalition 1 sector 0 covered");
    assert_ne!(holder_1_0["drone"], 9, "follower 9 died");
    // Coverage was lost at 400 s at the earliest (one gap, or two when the
    // first replacement arrived before the second loss) and is back.
    let restorations = r["restorations"].as_array().unwrap();
    assert!((1..=2).contains(&restorations.len()), "{restorations:?}");
    let first_lost = restorations[0][0].as_f64().unwrap();
    assert!(first_lost >= 400.0, "{restorations:?}");
    let last_back = restorations[restorations.len() - 1][1]
        .as_f64()
        .expect("restored");
    assert!(last_back > 440.0, "{restorations:?}");
}

#[test]
fn companions_as_processes_of_their_own_fly_the_mission() {
    // `--processes`: one `firewatch companion` process per drone (2 leaders,
    // 8 followers), heard by the runner only through their FW_STATUS.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/missions/gcs_small.toml"
    ))
    .unwrap();
    let (code, r, out) = fly_with("processes", &text, &["--speedup", SPEEDUP, "--processes"]);
    assert_eq!(code, Some(0), "full coverage");
    assert_eq!(r["companion_processes"], 10);
    assert_eq!(r["flown"].as_array().unwrap().len(), 4);
    assert_eq!(r["leader_to_leader"], 0);
    let gap = f(&r, "flown_assignment_m") / f(&r, "centralized_m") - 1.0;
    assert!(gap <= 0.001, "distance gap {gap}");
    // The children read the fleet key from the run's directory.
    assert_eq!(
        std::fs::read_to_string(out.join("fleet.key"))
            .unwrap()
            .len(),
        64
    );
    // Every drone was heard on the medium, with its flight time left.
    let drones = r["drones"].as_array().unwrap();
    assert_eq!(drones.len(), 10);
    assert!(drones
        .iter()
        .filter(|d| d["role"]["Follower"].is_u64())
        .all(|d| d["battery_s"].as_f64().unwrap() > 0.0));
}

#[test]
fn a_drone_on_a_real_endpoint_is_flown_by_its_companion() {
    // Follower 6 (instance 9, system id 10) holds a sector in the optimum.
    // A separate vehicle process stands in for its real autopilot: the 10th
    // vehicle of `firewatch emulate` has system id 10, on the follower's pad.
    let text = mission_text();
    let mission = firewatch::model::Mission::parse(&text, Path::new("fig3.toml")).unwrap();
    let scenario = firewatch::model::Scenario::generate(&mission, mission.mission.seed);
    let (lat, lon) = scenario.origin.to_wgs84(scenario.followers[6].pos);
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
        .min(65_000 - 100);
    let home = format!("{lat},{lon},{}", scenario.origin.alt_m);
    let mut real = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args([
            "emulate",
            "--vehicles",
            "10",
            "--spacing",
            "0",
            "--speedup",
            SPEEDUP,
        ])
        .args(["--home", &home, "--base-port", &port.to_string()])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let text = text.replace(
        "speedup = 20\n",
        &format!(
            "speedup = 20\nendpoints = {{ \"9\" = \"tcpout:127.0.0.1:{}\" }}\n",
            port + 90
        ),
    );
    let (code, r, _) = fly("endpoint", &text);
    let _ = real.kill();
    let _ = real.wait();
    check_full_coverage(code, &r, 0.01);
    let d10 = r["drones"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["system_id"] == 10)
        .expect("system 10 reported");
    assert_eq!(d10["phase"], "Orbiting", "{d10}");
    assert_eq!(
        (d10["coalition"].clone(), d10["sector"].clone()),
        (0.into(), 0.into())
    );
}

/// The MAVLink 2 messages of a tlog (8 bytes of big-endian microseconds,
/// then one frame, over and over), with their times in seconds.
fn tlog_messages(path: &Path) -> Vec<(f64, mavlink::dialects::ardupilotmega::MavMessage)> {
    use mavlink::Message;
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out = Vec::new();
    let mut i = 0;
    while i + 8 + 12 <= b.len() {
        let t = u64::from_be_bytes(b[i..i + 8].try_into().unwrap()) as f64 / 1e6;
        let f = &b[i + 8..];
        assert_eq!(f[0], 0xFD, "a MAVLink 2 frame at byte {}", i + 8);
        let len = f[1] as usize;
        let signed = f[2] & 1 == 1;
        let id = u32::from_le_bytes([f[7], f[8], f[9], 0]);
        if let Ok(m) = mavlink::dialects::ardupilotmega::MavMessage::parse(
            mavlink::MavlinkVersion::V2,
            id,
            &f[10..10 + len],
        ) {
            out.push((t, m));
        }
        i += 8 + 10 + len + 2 + if signed { 13 } else { 0 };
    }
    out
}

#[test]
fn a_follower_that_never_becomes_armable_reports_failed_and_a_spare_takes_its_place() {
    use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavModeFlag, MavResult};
    // Follower 0 (instance 2, system id 3) holds coalition 1's sector 1 in
    // the optimum. Its vehicle loses GPS 10 s in, after its companion told
    // the leaders where it is (a drone whose vehicle has no position never
    // negotiates), and before the vehicle could arm, so it never arms; with
    // a takeoff deadline of 60 s its companion reports FAILED 60 s after it
    // was assigned, and its leader recruits one of the two spares.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/missions/gcs_small.toml"
    ))
    .unwrap()
    .replace(
        "speedup = 10",
        "speedup = 10\ntakeoff_deadline_s = 60\nfaults = [\"10:2:gps\"]",
    );
    assert!(text.contains("10:2:gps"));
    let (code, r, out) = fly("unarmable", &text);
    assert_eq!(code, Some(0), "full coverage at the end");
    let flown = r["flown"].as_array().unwrap();
    assert_eq!(flown.len(), 4, "{flown:?}");
    let holder = flown
        .iter()
        .find(|a| a["coalition"] == 1 && a["sector"] == 1)
        .expect("coalition 1 sector 1 covered");
    assert_ne!(holder["drone"], 0, "another follower holds it");
    // Follower 0 was assigned that place (its last FW_STATUS still names
    // it) and reports FAILED.
    let d3 = r["drones"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["system_id"] == 3)
        .expect("system 3 reported");
    assert_eq!(d3["phase"], "Failed", "{d3}");
    assert_eq!(
        (d3["coalition"].clone(), d3["sector"].clone()),
        (1.into(), 1.into())
    );
    // Its vehicle's own frames: the companion's tries (GUIDED, arming) were
    // refused over and over, never accepted to arm, and they stopped at the
    // deadline.
    let frames = tlog_messages(&out.join("tlog/3.tlog"));
    let refusals: Vec<f64> = frames
        .iter()
        .filter_map(|(t, m)| match m {
            MavMessage::COMMAND_ACK(a)
                if matches!(
                    a.command,
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM | MavCmd::MAV_CMD_DO_SET_MODE
                ) && a.result != MavResult::MAV_RESULT_ACCEPTED =>
            {
                Some(*t)
            }
            _ => None,
        })
        .collect();
    assert!(refusals.len() >= 5, "{refusals:?}");
    let span = refusals.last().unwrap() - refusals[0];
    assert!((40.0..=60.0).contains(&span), "refused for {span} s");
    assert!(
        !frames.iter().any(|(_, m)| matches!(m,
        MavMessage::HEARTBEAT(h) if h.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)))
    );
    println!(
        "system 3: {} refusals over {span:.1} s, then FAILED; coalition 1 sector 1 flown by follower {}",
        refusals.len(),
        holder["drone"]
    );
}
