//! Paced, confirmed perimeter delivery in the deterministic simulation
//! (src/link/perimeter/delivery.rs, src/sim/operator.rs): a 1,000-vertex
//! perimeter of 16 polygons pushed into the paper's Fig. 3 mission at 30 s
//! on its 64 kbit/s channel is held by every one of its 27 drones within
//! 60 simulated seconds, and at 20 % loss within 120, while the mission's
//! own figures stay those of the mission without the push; and over real
//! sockets, pushed with `firewatch perimeter` into `firewatch run`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::common::Kill;
use firewatch::model::{Mission, Vec2};
use firewatch::sim::operator::PushRecord;
use firewatch::sim::World;
use geo::{Intersects, LineString, MultiPolygon, Polygon};

fn fig3() -> Mission {
    Mission::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/mission_configs/paper_fig3.toml"
    )))
    .unwrap()
}

/// The mission's own fire with its exterior cut into 850 vertices (the
/// same shape), and 15 spot fires of 10 vertices each outside it: 1,000
/// vertices in 16 polygons, a fire no zone's overlap shrinks on.
fn push_perimeter(w: &World) -> MultiPolygon<f64> {
    let inst = w.instance();
    let origin = inst.scenario.origin;
    let fire = inst.scenario.fire.to_perimeter(&origin);
    let ring = &fire.0[0].exterior().0;
    let edges = ring.len() - 1;
    let mut dense = Vec::new();
    for e in 0..edges {
        // 850 vertices over the edges, as evenly as they divide.
        let n = 850 / edges + usize::from(e < 850 % edges);
        let (a, b) = (ring[e], ring[e + 1]);
        for k in 0..n {
            let f = k as f64 / n as f64;
            dense.push((a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f));
        }
    }
    assert_eq!(dense.len(), 850);
    let main = Polygon::new(LineString::from(dense), vec![]);
    let mut polygons = vec![main.clone()];
    for i in 0..15 {
        let c = Vec2::new(400.0 + 600.0 * i as f64, 400.0);
        let spot: Vec<(f64, f64)> = (0..10)
            .map(|k| {
                let a = k as f64 / 10.0 * std::f64::consts::TAU;
                let (lat, lon) = origin.to_wgs84(c + Vec2::new(40.0 * a.cos(), 40.0 * a.sin()));
                (lon, lat)
            })
            .collect();
        let spot = Polygon::new(LineString::from(spot), vec![]);
        assert!(!spot.intersects(&main), "spot fire {i} on the fire");
        polygons.push(spot);
    }
    MultiPolygon::new(polygons)
}

/// Fly `mission` to its end, with the push at 30 s when `push`: the push's
/// record and the mission's formation and full-coverage times.
fn fly(mission: &Mission, push: bool) -> (Option<PushRecord>, Option<f64>, Option<f64>) {
    let mut w = World::new(mission, 0, &[]).unwrap();
    if push {
        let p = push_perimeter(&w);
        w.operator.push(30.0, p);
    }
    let limit = mission.mission.mission_time_s;
    while w.step(limit) {}
    assert!(!w.operator.busy(), "the push ended by {} s", w.now());
    let t = w.tracker();
    (w.operator.records.first().cloned(), t.formed_at, t.full_at)
}

#[test]
fn a_1000_vertex_push_into_fig3_is_held_by_all_27_within_60_s_and_the_mission_flies_as_without() {
    let mission = fig3();
    let (record, formed, full) = fly(&mission, true);
    let r = record.expect("the push ended");
    eprintln!("{r:?}");
    assert_eq!((r.vertices, r.polygons), (1000, 16));
    assert_eq!(r.held_by.len(), 27, "{r:?}");
    assert!(r.not_held_by.is_empty(), "{r:?}");
    let after = r.all_held_after_s.expect("every live drone held it");
    assert!(after <= 60.0, "held by all after {after} s");
    let (_, formed0, full0) = fly(&mission, false);
    assert_eq!(formed, formed0);
    assert_eq!(full, full0);
}

#[test]
fn at_20_percent_loss_the_push_is_held_by_all_27_within_120_s() {
    let mut mission = fig3();
    mission.network.loss = 0.2;
    let (record, ..) = fly(&mission, true);
    let r = record.expect("the push ended");
    eprintln!("{r:?}");
    assert_eq!(r.held_by.len(), 27, "{r:?}");
    let after = r.all_held_after_s.expect("every live drone held it");
    assert!(after <= 120.0, "held by all after {after} s");
    assert!(r.rounds > 1, "loss made it resend: {r:?}");
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A smoke test over sockets: the same push into `firewatch run` at 10x,
/// some 30 simulated seconds in; the command exits 0 once all 27 drones
/// say they hold it, and the run is stopped there. A whole mission: it
/// runs with the others, one at a time (.config/nextest.toml).
#[test]
fn over_sockets_the_push_into_a_running_fig3_is_held_by_all_27() {
    let dir = scratch("perimeter-delivery-run");
    let mission_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs/paper_fig3.toml");
    let mission = fig3();
    let w = World::new(&mission, 0, &[]).unwrap();
    let file = dir.join("push.geojson");
    let geometry = geojson::Geometry::from(&push_perimeter(&w));
    std::fs::write(&file, geometry.to_string()).unwrap();
    let out = dir.join("out");
    let _run = Kill(
        Command::new(env!("CARGO_BIN_EXE_firewatch"))
            .arg("run")
            .arg(&mission_path)
            .arg("--out")
            .arg(&out)
            .args(["--speedup", "10", "--wall-limit", "120"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let endpoint = crate::common::wait_for_swarm_endpoint(&out);
    // About 30 simulated seconds in.
    std::thread::sleep(Duration::from_secs(3));
    let swarm = std::fs::read_to_string(&endpoint).unwrap();
    let push = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("perimeter")
        .arg(&file)
        .args(["--swarm", swarm.trim()])
        .arg("--key")
        .arg(out.join("fleet.key"))
        .arg("--mission")
        .arg(&mission_path)
        .args(["--speedup", "10", "--deadline", "60"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&push.stdout);
    eprintln!("{stdout}{}", String::from_utf8_lossy(&push.stderr));
    assert_eq!(push.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("44 chunks, 1000 vertices in 16 polygons"),
        "{stdout}"
    );
    assert!(
        stdout.contains("held by all 27 live drones after"),
        "{stdout}"
    );
    let held: Vec<&str> = stdout
        .lines()
        .find_map(|l| l.strip_prefix("  held by: "))
        .unwrap()
        .split(' ')
        .collect();
    assert_eq!(held.len(), 27, "{stdout}");
}

#[test]
fn a_push_fault_is_recorded_in_the_report_with_every_drone_holding_it() {
    let mission = fig3();
    let push = firewatch::sim::SimFault::parse("30:0:push:1000").unwrap();
    let limit = mission.mission.mission_time_s;
    let o = firewatch::sim::simulate(&mission, 0, &[push], limit).unwrap();
    let r = serde_json::to_value(&o.report).unwrap();
    let p = r["perimeters"].as_array().unwrap();
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0]["source"], "pushed");
    assert_eq!(p[0]["vertices"], 1000);
    assert_eq!(p[0]["held_by"].as_array().unwrap().len(), 27, "{}", p[0]);
    assert_eq!(p[0]["overlaps"].as_array().unwrap().len(), 3);
    assert!(p[0]["area_m2"].as_f64().unwrap() > 1e6);
    assert!(o.record.violations.is_empty(), "{:?}", o.record.violations);
}
