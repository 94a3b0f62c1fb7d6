//! A fire that moves: a perimeter pushed with `firewatch perimeter` to a
//! fleet flown by `firewatch run` over real sockets on loopback moves the
//! coalitions it left (src/drone/replan.rs), and their members orbit the
//! moved sector points.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use firewatch::coalition::sectors::sector_points;
use firewatch::coalition::Instance;
use firewatch::model::{FireZone, Mission, Vec2};
use serde_json::Value;

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// tests/missions/gcs_small.toml as a 5-minute watch (it flies to its end
/// whatever the coverage, so that the leaders have time to move).
fn mission_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/missions/gcs_small.toml"
    ))
    .unwrap()
    .replace("mission_time_s = 900", "mission_time_s = 300")
    .replace("[fleet]\n", "[fleet]\nmin_stint_s = 600\n")
}

/// The mission's fire moved so that zone 0 lies below the overlap.
fn moved_fire(inst: &Instance) -> FireZone {
    let c = &inst.coalitions[0];
    for d in [200.0, 300.0, 400.0, 500.0] {
        for dir in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let fire = inst
                .scenario
                .fire
                .translated(Vec2::new(dir.0 * d, dir.1 * d));
            let (lo, hi) = fire.bounds();
            let inside = lo.x >= 0.0 && lo.y >= 0.0 && hi.x <= 2_000.0 && hi.y <= 2_000.0;
            if inside && fire.overlap(c.centre, c.radius_m) < inst.placement.target - 0.1 {
                return fire;
            }
        }
    }
    panic!("no move of the fire leaves zone 0");
}

fn geojson(fire: &FireZone, inst: &Instance) -> String {
    let p = fire.to_perimeter(&inst.scenario.origin);
    let ring: Vec<Value> = p.0[0]
        .exterior()
        .coords()
        .map(|c| serde_json::json!([c.x, c.y]))
        .collect();
    serde_json::json!({"type": "Polygon", "coordinates": [ring]}).to_string()
}

fn station(d: &Value) -> Option<Vec2> {
    let s = d["station"].as_array()?;
    Some(Vec2::new(s[0].as_f64()?, s[1].as_f64()?))
}

#[test]
fn a_pushed_perimeter_moves_the_coalitions_it_left_and_their_members_follow() {
    let dir = scratch("replan-push");
    let text = mission_text();
    let path = dir.join("mission.toml");
    std::fs::write(&path, &text).unwrap();
    let mission = Mission::parse(&text, &path).unwrap();
    let inst = Instance::generate(&mission, mission.mission.seed);
    let fire = moved_fire(&inst);
    let perimeter = dir.join("moved.geojson");
    std::fs::write(&perimeter, geojson(&fire, &inst)).unwrap();

    let out = dir.join("out");
    let mut run = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .args(["--speedup", "10", "--wall-limit", "200"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The runner writes where its swarm medium listens and the fleet key.
    let endpoint = crate::common::wait_for_swarm_endpoint(&out);
    // Some 60 simulated seconds in: the coalitions are forming or formed.
    std::thread::sleep(Duration::from_secs(6));
    let swarm = std::fs::read_to_string(&endpoint).unwrap();
    let push = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("perimeter")
        .arg(&perimeter)
        .args(["--swarm", swarm.trim()])
        .arg("--key")
        .arg(out.join("fleet.key"))
        .args(["--speedup", "10"])
        .output()
        .unwrap();
    assert!(
        push.status.success(),
        "{}",
        String::from_utf8_lossy(&push.stderr)
    );
    let status = run.wait().unwrap();
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(status.code(), Some(0), "{}", report["coverage"]);
    let drones = report["drones"].as_array().unwrap();
    let c = inst.coalitions.len();
    let target = inst.placement.target;
    // Each leader on station over the moved fire: zone 0 moved, every
    // zone at least min_overlap over the pushed fire.
    let mut centres = Vec::new();
    for k in 0..c {
        let leader = drones
            .iter()
            .find(|d| d["role"]["Leader"].as_u64() == Some(k as u64))
            .unwrap();
        let at = station(leader).unwrap_or_else(|| panic!("leader {k}: {leader}"));
        let overlap = fire.overlap(at, inst.coalitions[k].radius_m);
        assert!(overlap >= target - 1e-6, "zone {k} at {at:?}: {overlap}");
        centres.push(at);
    }
    let moved = (centres[0] - inst.coalitions[0].centre).norm();
    assert!(moved > 20.0, "zone 0 moved {moved} m");
    // Every member orbits its sector point of the moved zone.
    let mut orbiting = 0;
    for d in drones.iter().filter(|d| d["phase"] == "Orbiting") {
        let (Some(k), Some(s), Some(at)) =
            (d["coalition"].as_u64(), d["sector"].as_u64(), station(d))
        else {
            continue;
        };
        let k = k as usize;
        let point = sector_points(
            centres[k],
            inst.coalitions[k].radius_m,
            inst.coalitions[k].sectors.len(),
        )[s as usize]
            .pos;
        assert!((at - point).norm() < 2.0, "{d} against {point:?}");
        orbiting += 1;
    }
    assert_eq!(orbiting, inst.places().len(), "{drones:?}");
    assert_eq!(report["leader_to_leader"], 0);
}
