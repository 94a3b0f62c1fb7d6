//! Perimeters as agency feeds give them are repaired, not refused: the
//! same perimeter twice, consecutive daily perimeters that overlap,
//! unburnt islands given as polygons inside the main one, rings that touch
//! or cross themselves, slivers, a UTF-8 byte-order mark, a perimeter
//! across the antimeridian. Each repaired area is held to shapely's
//! `unary_union` of `make_valid(..., method="linework")` over the features
//! (tests/py/perimeter_area.py), within 0.5 %, both in degrees squared of
//! the longitude/latitude geometry and in square metres of the local frame
//! (an affine image of longitude/latitude, so that both comparisons are
//! exact up to rounding). Needs shapely in the venv that tests/run
//! installs; fails, never skips, without it.

use crate::common;

use std::path::Path;
use std::time::Duration;

use firewatch::model::geometry::GeoOrigin;
use firewatch::model::perimeter::{self, Perimeter, RepairKind};
use firewatch::model::FireZone;
use geo::Area;

const ORIGIN: GeoOrigin = GeoOrigin {
    lat: 35.05,
    lon: -111.75,
    alt_m: 2100.0,
};

/// The main perimeter's exterior ring, and a hole (an unburnt island).
const MAIN: &str =
    "[[-111.70,35.10],[-111.60,35.09],[-111.56,35.15],[-111.63,35.20],[-111.71,35.16],[-111.70,35.10]]";
const HOLE: &str = "[[-111.66,35.13],[-111.65,35.15],[-111.63,35.14],[-111.66,35.13]]";

fn polygon(rings: &[&str]) -> String {
    format!(
        r#"{{"type":"Polygon","coordinates":[{}]}}"#,
        rings.join(",")
    )
}

fn multi(polygons: &[&[&str]]) -> String {
    let p: Vec<String> = polygons
        .iter()
        .map(|rings| format!("[{}]", rings.join(",")))
        .collect();
    format!(
        r#"{{"type":"MultiPolygon","coordinates":[{}]}}"#,
        p.join(",")
    )
}

fn collection(geometries: &[String]) -> String {
    let f: Vec<String> = geometries
        .iter()
        .map(|g| format!(r#"{{"type":"Feature","properties":{{}},"geometry":{g}}}"#))
        .collect();
    format!(
        r#"{{"type":"FeatureCollection","features":[{}]}}"#,
        f.join(",")
    )
}

/// Shapely's area of `file`: (degrees squared, square metres about `origin`).
fn shapely(file: &Path, origin: &GeoOrigin) -> (f64, f64) {
    let out = common::run_script(
        "perimeter_area.py",
        &[
            file.display().to_string(),
            origin.lat.to_string(),
            origin.lon.to_string(),
        ],
        Duration::from_secs(120),
    );
    let value = |key: &str| -> f64 {
        out.lines()
            .find_map(|l| l.strip_prefix(key))
            .unwrap_or_else(|| panic!("no `{key}` in:\n{out}"))
            .trim()
            .parse()
            .unwrap()
    };
    (value("area_deg2 "), value("area_m2 "))
}

fn near(ours: f64, theirs: f64) -> bool {
    (ours - theirs).abs() <= 0.005 * theirs.abs()
}

/// Write `text` as `name`.geojson, read it, and hold its repaired area to
/// shapely's; the perimeter as read.
fn repaired(name: &str, text: &str, origin: &GeoOrigin) -> (Perimeter, f64) {
    common::python();
    let file = common::scratch(&format!("perimeter-repair-{name}")).join(format!("{name}.geojson"));
    std::fs::write(&file, text).unwrap();
    let p = perimeter::load_with_repairs(&file).unwrap();
    let deg2 = p.area.unsigned_area();
    let m2 = FireZone::from_perimeter(&p.area, origin).area_m2();
    let (s_deg2, s_m2) = shapely(&file, origin);
    println!("{name}: ours {deg2:e} deg2, {m2:.3} m2; shapely {s_deg2:e} deg2, {s_m2:.3} m2");
    assert!(
        near(deg2, s_deg2) && near(m2, s_m2),
        "{name}: ours {deg2:e} deg2, {m2:.1} m2; shapely {s_deg2:e} deg2, {s_m2:.1} m2\n{:?}",
        p.repairs
    );
    (p, m2)
}

/// The area in square metres of a perimeter's polygons added up, as the
/// fire's area was before repairs.
fn sum_m2(text: &str) -> f64 {
    let p = perimeter::parse(text, Path::new("one.geojson")).unwrap();
    FireZone::from_perimeter(&p, &ORIGIN).area_m2()
}

#[test]
fn the_same_perimeter_twice_counts_once() {
    let one = polygon(&[MAIN, HOLE]);
    let single = sum_m2(&one);
    let (p, m2) = repaired("duplicate", &collection(&[one.clone(), one]), &ORIGIN);
    assert!((m2 / single - 1.0).abs() < 1e-6, "{m2} vs {single}");
    assert!(
        p.repairs
            .iter()
            .any(|r| r.kind == RepairKind::FeaturesOverlap { other: Some(0) }
                && r.place.feature == Some(1)),
        "{:?}",
        p.repairs
    );
}

#[test]
fn overlapping_daily_perimeters_merge_by_union() {
    let day1 = polygon(&[MAIN]);
    let day2 = polygon(&[
        "[[-111.67,35.12],[-111.55,35.11],[-111.52,35.18],[-111.60,35.23],[-111.68,35.19],[-111.67,35.12]]",
    ]);
    let (a, b) = (sum_m2(&day1), sum_m2(&day2));
    let (p, m2) = repaired("overlapping", &collection(&[day1, day2]), &ORIGIN);
    assert!(m2 > a.max(b) && m2 < 0.9 * (a + b), "{m2} of {a} + {b}");
    assert_eq!(p.repairs.len(), 1, "{:?}", p.repairs);
}

#[test]
fn islands_given_as_polygons_inside_the_main_one_are_holes() {
    let isl1 = "[[-111.66,35.13],[-111.64,35.13],[-111.65,35.15],[-111.66,35.13]]";
    let isl2 = "[[-111.69,35.15],[-111.68,35.15],[-111.68,35.16],[-111.69,35.16],[-111.69,35.15]]";
    let spot = "[[-111.50,35.10],[-111.49,35.10],[-111.49,35.11],[-111.50,35.10]]";
    let text = collection(&[multi(&[&[MAIN], &[isl1], &[isl2], &[spot]])]);
    let (p, m2) = repaired("islands", &text, &ORIGIN);
    let (main, i1, i2, s) = (
        sum_m2(&polygon(&[MAIN])),
        sum_m2(&polygon(&[isl1])),
        sum_m2(&polygon(&[isl2])),
        sum_m2(&polygon(&[spot])),
    );
    let want = main - i1 - i2 + s;
    assert!((m2 / want - 1.0).abs() < 1e-6, "{m2} vs {want}");
    for k in [1, 2] {
        assert!(
            p.repairs
                .iter()
                .any(|r| r.kind == RepairKind::Island { outer: 0 } && r.place.polygon == Some(k)),
            "polygon {k}: {:?}",
            p.repairs
        );
    }
}

#[test]
fn rings_that_touch_or_cross_themselves_keep_their_lobes() {
    // Two lobes meeting at a vertex (a bow-tie at a vertex), a loop turned
    // inwards at a vertex (a hole), and a bow-tie crossing between vertices.
    let figure_eight = "[[-111.70,35.10],[-111.66,35.10],[-111.68,35.12],[-111.66,35.14],[-111.70,35.14],[-111.68,35.12],[-111.70,35.10]]";
    let inward = "[[-111.60,35.10],[-111.56,35.10],[-111.56,35.14],[-111.58,35.14],[-111.585,35.12],[-111.575,35.12],[-111.58,35.14],[-111.60,35.14],[-111.60,35.10]]";
    let bow_tie =
        "[[-111.50,35.10],[-111.46,35.14],[-111.46,35.10],[-111.50,35.14],[-111.50,35.10]]";
    let text = collection(&[
        polygon(&[figure_eight]),
        polygon(&[inward]),
        polygon(&[bow_tie]),
    ]);
    let (p, _) = repaired("self-touching", &text, &ORIGIN);
    let at = |feature: usize, lon: f64, lat: f64| {
        p.repairs.iter().find(|r| {
            r.place.feature == Some(feature)
                && (r.lon - lon).abs() < 1e-9
                && (r.lat - lat).abs() < 1e-9
        })
    };
    let touch = at(0, -111.68, 35.12).unwrap_or_else(|| panic!("{:?}", p.repairs));
    assert!(matches!(touch.kind, RepairKind::Touches(_)), "{touch:?}");
    let inward = at(1, -111.58, 35.14).unwrap_or_else(|| panic!("{:?}", p.repairs));
    assert!(matches!(inward.kind, RepairKind::Touches(_)), "{inward:?}");
    let cross = at(2, -111.48, 35.12).unwrap_or_else(|| panic!("{:?}", p.repairs));
    assert!(matches!(cross.kind, RepairKind::Crosses(_)), "{cross:?}");
    // The message names the file's feature and the place.
    assert_eq!(
        cross.to_string(),
        "feature 2: the exterior ring crosses itself at [-111.480000, 35.120000]: each lobe kept"
    );
}

#[test]
fn slivers_and_spikes_add_no_ground() {
    // A square with a spike out and back along one line, a sliver 5 cm wide
    // along its north edge, and a "polygon" whose corners are in a line.
    let spiked = "[[-111.70,35.10],[-111.66,35.10],[-111.66,35.12],[-111.64,35.12],[-111.66,35.12],[-111.66,35.14],[-111.70,35.14],[-111.70,35.10]]";
    let sliver = "[[-111.70,35.1399999],[-111.66,35.1399999],[-111.66,35.1400005],[-111.70,35.1400005],[-111.70,35.1399999]]";
    let flat = "[[-111.60,35.10],[-111.59,35.10],[-111.58,35.10],[-111.60,35.10]]";
    let text = collection(&[polygon(&[spiked]), polygon(&[sliver]), polygon(&[flat])]);
    let (p, m2) = repaired("sliver", &text, &ORIGIN);
    let square = sum_m2(&polygon(&[
        "[[-111.70,35.10],[-111.66,35.10],[-111.66,35.14],[-111.70,35.14],[-111.70,35.10]]",
    ]));
    assert!((m2 / square - 1.0).abs() < 1e-4, "{m2} vs {square}");
    assert!(
        p.repairs.iter().any(|r| r.place.feature == Some(0)
            && matches!(r.kind, RepairKind::Touches(_))
            && (r.lat - 35.12).abs() < 1e-9),
        "the spike: {:?}",
        p.repairs
    );
    assert!(
        p.repairs.iter().any(|r| r.place.feature == Some(2)),
        "the flat polygon: {:?}",
        p.repairs
    );
}

#[test]
fn a_byte_order_mark_is_skipped() {
    let text = format!("\u{feff}{}", collection(&[polygon(&[MAIN, HOLE])]));
    let (p, m2) = repaired("bom", &text, &ORIGIN);
    assert!(p.repairs.is_empty(), "{:?}", p.repairs);
    assert!((m2 / sum_m2(&polygon(&[MAIN, HOLE])) - 1.0).abs() < 1e-12);
}

#[test]
fn a_perimeter_across_the_antimeridian_keeps_its_shape() {
    // About 2.1 km by 2.2 km over 180 degrees, in Fiji, with a hole.
    let square =
        "[[179.99,-17.00],[-179.99,-17.00],[-179.99,-16.98],[179.99,-16.98],[179.99,-17.00]]";
    let hole = "[[179.995,-16.995],[-179.995,-16.995],[-179.995,-16.985],[179.995,-16.985],[179.995,-16.995]]";
    let text = collection(&[polygon(&[square, hole])]);
    let origin = GeoOrigin {
        lat: -17.01,
        lon: -179.98,
        alt_m: 0.0,
    };
    let (p, m2) = repaired("antimeridian", &text, &origin);
    assert!(p.repairs.is_empty(), "{:?}", p.repairs);
    assert!(m2 > 3.0e6 && m2 < 4.0e6, "{m2}");

    // A mission over it: the field is derived about it, its origin a
    // longitude within 180 degrees, and the fire the same area.
    let dir = common::scratch("perimeter-repair-antimeridian-mission");
    let file = common::incident_example_with(&dir, Some(&text));
    let m = firewatch::model::Mission::load(&file).unwrap();
    let o = m.area.origin;
    assert!(o.lon.abs() <= 180.0 && (o.lat + 17.0).abs() < 0.1, "{o:?}");
    let fire = FireZone::from_perimeter(m.area.perimeter.as_ref().unwrap(), &o);
    let (_, s_m2) = shapely(&dir.join("fire.geojson"), &o);
    assert!(near(fire.area_m2(), s_m2), "{} vs {s_m2}", fire.area_m2());
    let (lo, hi) = fire.bounds();
    assert!(
        lo.x > 0.0 && lo.y > 0.0 && hi.x < m.area.size_m && hi.y < m.area.size_m,
        "{lo:?} {hi:?} in a field of {} m",
        m.area.size_m
    );
}
