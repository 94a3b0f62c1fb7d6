//! The fleet as it is: a mission's roster (`[[fleet.drones]]`) puts every
//! drone where its entry says, with its own speed, endurance and
//! properties, and a bad entry exits 2 naming the file, the line of the
//! entry's field and what is wrong.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const ROSTER: &str = "tests/missions/roster_small.toml";

fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn plan(mission: &Path, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .arg("plan")
        .arg(mission)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// East, north metres of (lat, lon) from the field origin, as
/// GeoOrigin::to_local (WGS84 radii of curvature).
fn local(lat0: f64, lon0: f64, lat: f64, lon: f64) -> (f64, f64) {
    let a = 6378137.0;
    let f = 1.0 / 298.257223563;
    let e2 = f * (2.0 - f);
    let s = lat0.to_radians().sin();
    let w = (1.0 - e2 * s * s).sqrt();
    let m = a * (1.0 - e2) / (w * w * w);
    let n = a / w;
    (
        (lon - lon0).to_radians() * n * lat0.to_radians().cos(),
        (lat - lat0).to_radians() * m,
    )
}

#[test]
fn the_roster_puts_every_follower_at_its_home_with_its_own_identity() {
    let dir = scratch("roster-plan");
    let o = plan(&manifest(ROSTER), &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    let drones = plan["scenario"]["drones"].as_array().unwrap();
    let text = std::fs::read_to_string(manifest(ROSTER)).unwrap();
    let mission: toml::Value = toml::from_str(&text).unwrap();
    let origin = &mission["field"]["origin"];
    let (lat0, lon0) = (
        origin["lat"].as_float().unwrap(),
        origin["lon"].as_float().unwrap(),
    );
    let roster: Vec<&toml::Value> = mission["fleet"]["drones"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["role"].as_str() == Some("follower"))
        .collect();
    assert_eq!(drones.len(), roster.len());
    for (d, r) in drones.iter().zip(&roster) {
        let home = &r["home"];
        let (e, n) = local(
            lat0,
            lon0,
            home["lat"].as_float().unwrap(),
            home["lon"].as_float().unwrap(),
        );
        let (x, y) = (d["x_m"].as_f64().unwrap(), d["y_m"].as_f64().unwrap());
        assert!(
            (x - e).abs() < 0.01 && (y - n).abs() < 0.01,
            "follower {}: at ({x:.2}, {y:.2}), its home is ({e:.2}, {n:.2})",
            d["id"]
        );
        let num = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
        assert_eq!(d["speed_mps"].as_f64(), num(&r["speed_mps"]));
        assert_eq!(d["flight_time_s"].as_f64(), num(&r["endurance_s"]));
        let p = &r["properties"];
        assert_eq!(
            d["properties"].as_array().unwrap()[1].as_f64(),
            num(&p["max_altitude_m"])
        );
    }
    // Two staging areas: four followers near (100, 100), four near (1900, 1000).
    let west = drones
        .iter()
        .filter(|d| d["x_m"].as_f64().unwrap() < 200.0)
        .count();
    assert_eq!(west, 4);
}

/// `firewatch plan` on the roster mission with `from` replaced by `to`:
/// its exit code and stderr.
fn bad(name: &str, from: &str, to: &str) -> (Option<i32>, String, String) {
    let dir = scratch(name);
    let text = std::fs::read_to_string(manifest(ROSTER)).unwrap();
    assert!(text.contains(from), "{from}");
    let text = text.replacen(from, to, 1);
    let file = dir.join("m.toml");
    std::fs::write(&file, &text).unwrap();
    let o = plan(&file, &dir.join("out"));
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        text,
    )
}

/// The line (1-based) of `err`'s `m.toml:LINE:`.
fn line_of(err: &str) -> usize {
    err.split("m.toml:")
        .nth(1)
        .and_then(|r| r.split(':').next())
        .and_then(|l| l.parse().ok())
        .unwrap_or_else(|| panic!("no line in {err}"))
}

#[test]
fn a_bad_roster_entry_exits_2_naming_its_line_and_field() {
    let cases = [
        (
            "sysid = 5\n",
            "sysid = 9\n",
            "fleet.drones[4].sysid",
            "its system id must be 5, got 9",
            "sysid = 9",
        ),
        (
            "home = { lat = 35.100901, lon = -111.748737 }\n",
            "",
            "fleet.drones[3].home",
            "needs its home",
            "[[fleet.drones]]",
        ),
        (
            "home = { lat = 35.100901, lon = -111.748737 }",
            "home = { lat = -111.748737, lon = 35.100901 }",
            "fleet.drones[3].home",
            "look swapped",
            "home = { lat = -111.748737, lon = 35.100901 }",
        ),
        (
            "properties = { camera_class = 2, max_altitude_m = 200 }",
            "properties = { camera_class = 2, ceiling_m = 200 }",
            "fleet.drones[3].properties",
            "missing max_altitude_m",
            "properties = { camera_class = 2, ceiling_m = 200 }",
        ),
        (
            "endurance_s = 1260",
            "endurance_s = 0",
            "fleet.drones[3].endurance_s",
            "must be > 0 seconds",
            "endurance_s = 0",
        ),
        (
            "endurance_s = 1260",
            "endurance_s = 1260\nemulated = { battery_pct = 140 }",
            "fleet.drones[3].emulated.battery_pct",
            "must be in (0, 100] percent, got 140",
            "emulated = { battery_pct = 140 }",
        ),
        (
            "endurance_s = 1260",
            "endurance_s = 1260\nemulated = { at = { lat = -111.7, lon = 35.1 } }",
            "fleet.drones[3].emulated.at",
            "look swapped",
            "emulated = { at = { lat = -111.7, lon = 35.1 } }",
        ),
    ];
    for (i, (from, to, field, says, line)) in cases.into_iter().enumerate() {
        let (code, err, text) = bad(&format!("roster-bad-{i}"), from, to);
        assert_eq!(code, Some(2), "{field}: {err}");
        assert!(
            err.contains(field) && err.contains(says),
            "{field}: {says}: {err}"
        );
        let at = line_of(&err);
        assert_eq!(
            text.lines().nth(at - 1).map(str::trim),
            Some(line),
            "{field}: line {at} of {err}"
        );
    }
}

#[test]
fn a_companion_given_a_system_id_not_in_the_roster_exits_2() {
    let dir = scratch("roster-sysid");
    std::fs::write(dir.join("fleet.key"), "00".repeat(32)).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_firewatch"))
        .args(["companion", "--autopilot", "tcpout:127.0.0.1:9", "--swarm"])
        .arg("udpout:127.0.0.1:9")
        .arg("--mission")
        .arg(manifest(ROSTER))
        .arg("--key")
        .arg(dir.join("fleet.key"))
        .args(["--sysid", "42"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--sysid 42") && err.contains("system ids 1, 2, 3"),
        "{err}"
    );
}
