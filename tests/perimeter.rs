//! A fire reported as a GeoJSON perimeter (`[fire] perimeter`), as a user
//! gives one to `firewatch plan`: the bundled incident example flies, and
//! each way a perimeter file can be wrong stops with exit code 2 and a
//! message naming the mission line, the perimeter file, the feature and the
//! reason, without touching what an earlier run wrote.

use crate::common;
use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn firewatch() -> Command {
    Command::new(env!("CARGO_BIN_EXE_firewatch"))
}

#[test]
fn the_incident_example_plans_over_its_reported_perimeter() {
    let out = common::scratch("perimeter-example");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("mission_configs");
    let o = firewatch()
        .arg("plan")
        .arg(root.join("incident_example.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let geo: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.geojson")).unwrap()).unwrap();
    let fire = &geo["features"][0];
    assert_eq!(fire["properties"]["kind"], "fire");
    // The main fire (with its unburnt island) and the spot fire, where the
    // file puts them (the local frame's round trip is well under a metre).
    assert_eq!(fire["geometry"]["type"], "MultiPolygon");
    let polygons = fire["geometry"]["coordinates"].as_array().unwrap();
    assert_eq!(polygons.len(), 2);
    assert_eq!(polygons[0].as_array().unwrap().len(), 2, "the hole is kept");
    let file: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("incident_example.geojson")).unwrap(),
    )
    .unwrap();
    let given = &file["features"][0]["geometry"]["coordinates"][1][0][3];
    let flown = &polygons[1][0][3];
    for k in 0..2 {
        let (a, b) = (given[k].as_f64().unwrap(), flown[k].as_f64().unwrap());
        assert!((a - b).abs() < 1e-5, "{given} vs {flown}");
    }
    // Every coalition zone lies over the fire and every place is filled.
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let overlaps = plan["placement"]["overlaps"].as_array().unwrap();
    assert_eq!(overlaps.len(), 3);
    for (k, o) in overlaps.iter().enumerate() {
        let o = o.as_f64().unwrap();
        assert!(o >= 0.6 - 1e-6, "coalition {k} lies {o} over the fire");
    }
    assert!(text.contains("centralized    9/9"), "{text}");
}

#[test]
fn each_bad_perimeter_stops_with_what_and_where() {
    let ring = "[[-111.7,35.1],[-111.6,35.1],[-111.6,35.2],[-111.7,35.2],[-111.7,35.1]]";
    let fc = |geometry: &str| {
        format!(
            r#"{{"type":"FeatureCollection","features":[
              {{"type":"Feature","properties":{{}},"geometry":{{"type":"Polygon","coordinates":[{ring}]}}}},
              {{"type":"Feature","properties":{{}},"geometry":{geometry}}}]}}"#
        )
    };
    let cases: Vec<(&str, Option<String>, &str)> = vec![
        ("missing", None, "fire.geojson: cannot read the fire perimeter"),
        (
            "not json",
            Some("{\"type\": \"FeatureCollection\",\n  \"features\": [,]}".into()),
            "fire.geojson:2:16: the fire perimeter is not JSON",
        ),
        (
            "not geojson",
            Some(r#"{"fire": "big"}"#.into()),
            "the fire perimeter is not GeoJSON",
        ),
        (
            "point",
            Some(fc(r#"{"type":"Point","coordinates":[-111.6,35.1]}"#)),
            "feature 1: a Point is not a fire perimeter",
        ),
        (
            "linestring",
            Some(fc(r#"{"type":"LineString","coordinates":[[-111.6,35.1],[-111.5,35.1]]}"#)),
            "feature 1: a LineString is not a fire perimeter",
        ),
        (
            "open ring",
            Some(fc(
                r#"{"type":"Polygon","coordinates":[[[-111.6,35.1],[-111.5,35.1],[-111.5,35.2],[-111.6,35.2]]]}"#,
            )),
            "feature 1: the exterior ring is not closed",
        ),
        (
            "short ring",
            Some(fc(r#"{"type":"Polygon","coordinates":[[[-111.6,35.1],[-111.5,35.1],[-111.6,35.1]]]}"#)),
            "feature 1: the exterior ring has 3 positions; a ring needs at least 4",
        ),
        (
            "swapped",
            Some(fc(
                r#"{"type":"MultiPolygon","coordinates":[[[[35.1,-111.6],[35.1,-111.5],[35.2,-111.5],[35.1,-111.6]]]]}"#,
            )),
            "feature 1, polygon 0: position 0 of the exterior ring is [35.1, -111.6]: latitude beyond +-90 degrees; it looks like latitude and longitude are swapped",
        ),
        (
            "empty multipolygon",
            Some(fc(r#"{"type":"MultiPolygon","coordinates":[]}"#)),
            "feature 1: the MultiPolygon has no polygon",
        ),
    ];
    for (name, perimeter, want) in cases {
        let dir = common::scratch(&format!("perimeter-{}", name.replace(' ', "-")));
        let mission = common::incident_example_with(&dir, perimeter.as_deref());
        let out = dir.join("out");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("plan.json"), "earlier").unwrap();
        let o = firewatch()
            .arg("plan")
            .arg(&mission)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        let line = std::fs::read_to_string(&mission)
            .unwrap()
            .lines()
            .position(|l| l.starts_with("perimeter"))
            .unwrap()
            + 1;
        let at = format!("incident.toml:{line}: field `fire.perimeter`: ");
        assert!(err.contains(&at), "{name}: {err}");
        assert!(err.contains(want), "{name}:\n  gave: {err}\n  want: {want}");
        assert_eq!(
            std::fs::read_to_string(out.join("plan.json")).unwrap(),
            "earlier",
            "{name}: an earlier result was overwritten"
        );
    }
}
