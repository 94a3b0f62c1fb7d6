//! A generated incident as files come: the mission in the roster format
//! (`[fire] perimeter = FILE`, `[[fleet.drones]]`) and its perimeter as
//! RFC 7946 GeoJSON, one Feature per report.

use std::fmt::Write;

use geo::Polygon;
use serde_json::{json, Value};

use super::defects::Report;
use super::fleet::Fleet;
use crate::model::geometry::GeoOrigin;
use crate::model::mission::Autopilot;

fn autopilot(a: Autopilot) -> &'static str {
    match a {
        Autopilot::Arducopter => "arducopter",
        Autopilot::Arduplane => "arduplane",
        Autopilot::Px4 => "px4",
    }
}

/// The perimeter as GeoJSON text: each feature a MultiPolygon of
/// `[lon, lat]` positions (`[lon, lat, alt]` for a 3D report at `alt_m`),
/// rings closed.
pub fn geojson(report: &Report, origin: &GeoOrigin, seed: u64) -> String {
    let position = |x: f64, y: f64| {
        let (lat, lon) = origin.to_wgs84(crate::model::Vec2::new(x, y));
        if report.three_d {
            json!([lon, lat, origin.alt_m])
        } else {
            json!([lon, lat])
        }
    };
    let polygon = |p: &Polygon<f64>| -> Value {
        Value::Array(
            std::iter::once(p.exterior())
                .chain(p.interiors())
                .map(|r| Value::Array(r.0.iter().map(|c| position(c.x, c.y)).collect()))
                .collect(),
        )
    };
    let features: Vec<Value> = report
        .features
        .iter()
        .enumerate()
        .map(|(i, f)| {
            json!({
                "type": "Feature",
                "properties": {
                    "incident": format!("generated incident {seed}"),
                    "report": i,
                },
                "geometry": {
                    "type": "MultiPolygon",
                    "coordinates": f.iter().map(polygon).collect::<Vec<_>>(),
                },
            })
        })
        .collect();
    let fc = json!({"type": "FeatureCollection", "features": features});
    serde_json::to_string(&fc).unwrap_or_default()
}

/// The mission text; `header` is its opening comment, `perimeter` the
/// perimeter's file name.
pub fn mission(
    seed: u64,
    header: &str,
    perimeter: &str,
    fleet: &Fleet,
    origin: &GeoOrigin,
) -> String {
    let mut s = String::new();
    for line in header.lines() {
        let _ = writeln!(s, "# {line}");
    }
    let _ = writeln!(
        s,
        r#"
[mission]
name = "incident-{seed}"
seed = {seed}
mission_time_s = {t}
runs = 1

[field]
# The field is derived from the perimeter (docs/model.md).
alt_m = {alt}

[fire]
perimeter = "{perimeter}"

[coalitions]
count = {c}
sectors = {sectors}
radius_m = {r}
min_overlap = {o}
orbit_radius_m = {orbit}

[[coalitions.tasks]]
properties = {{ {task} }}

[leaders]
speed_mps = {ls}
loiter_radius_m = {loiter}

[followers]
# With a roster, the count and the property names; the ranges are not
# drawn.
count = {n}
speed_mps = [8, 15]
flight_time_s = [900, 2400]

[[followers.properties]]
name = "camera_class"
range = [1, 3]
integer = true

[[followers.properties]]
name = "max_altitude_m"
range = [100, 400]

[network]
latency_ms = [5, 20]
loss = 0.0
duplicate = 0.0

[fleet]
leader_autopilot = "{la}"
follower_autopilot = "{fa}"
# `firewatch run` flies it at 10x.
speedup = 10

# The fleet as it is. System ids: leaders 1-{c}, then followers in file
# order."#,
        t = fleet.mission_time_s,
        alt = origin.alt_m,
        c = fleet.coalitions,
        sectors = fleet.sectors,
        r = fleet.radius_m,
        o = fleet.min_overlap,
        orbit = fleet.orbit_radius_m,
        task = match fleet.task_camera_class {
            Some(k) => format!(
                "camera_class = {k}, max_altitude_m = {}",
                fleet.task_altitude_m
            ),
            None => format!("max_altitude_m = {}", fleet.task_altitude_m),
        },
        ls = fleet.leader_speed_mps,
        loiter = fleet.loiter_radius_m,
        n = fleet.followers(),
        la = autopilot(fleet.leader_autopilot()),
        fa = autopilot(fleet.follower_autopilot()),
    );
    for (i, e) in fleet.entries.iter().enumerate() {
        let (lat, lon) = origin.to_wgs84(e.at);
        let _ = writeln!(
            s,
            "\n[[fleet.drones]]\n# {}\nsysid = {}\nrole = \"{}\"\nautopilot = \"{}\"\nhome = {{ lat = {lat:.7}, lon = {lon:.7} }}",
            e.note,
            i + 1,
            if e.leader { "leader" } else { "follower" },
            autopilot(e.autopilot),
        );
        if !e.leader {
            let _ = writeln!(s, "speed_mps = {}", e.speed_mps);
        }
        let _ = writeln!(s, "endurance_s = {}", e.endurance_s);
        if !e.leader {
            let _ = writeln!(
                s,
                "properties = {{ camera_class = {}, max_altitude_m = {} }}",
                e.camera_class, e.max_altitude_m
            );
        }
    }
    s
}
