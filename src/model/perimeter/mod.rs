//! A fire perimeter as an incident reports it: RFC 7946 GeoJSON in WGS84
//! (a FeatureCollection, a Feature, a Polygon or a MultiPolygon; holes are
//! unburnt islands, extra polygons spot fires), read with the georust
//! `geojson` crate into a `geo` MultiPolygon of longitude/latitude degrees.
//!
//! Agency feeds are taken as they come: a UTF-8 byte-order mark is
//! skipped; longitudes continue past 180 degrees from the file's first
//! position, so that a perimeter across the antimeridian keeps its shape in
//! the plane; and the polygons are repaired and merged into the one area
//! they mean ([`repair`]: OGC `make_valid`, then a union of the features),
//! each repair reported with where it was made.
//!
//! Every way a perimeter can still be wrong gets its own [`PerimeterError`]
//! that names the file, the feature and the reason, so that a mapping
//! crew's file can be mended from the message alone.

mod diagnose;
mod read;
pub mod repair;

use std::path::{Path, PathBuf};

use geo::MultiPolygon;

use geojson::GeoJson;
pub use repair::{Repair, RepairKind};

/// Why a perimeter file cannot be flown.
#[derive(Debug, thiserror::Error)]
pub enum PerimeterError {
    /// The file cannot be read.
    #[error("{}: cannot read the fire perimeter: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// Not JSON at all.
    #[error("{}:{line}:{column}: the fire perimeter is not JSON: {message}", path.display())]
    NotJson {
        /// The file.
        path: PathBuf,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// JSON, but not GeoJSON.
    #[error("{}: the fire perimeter is not GeoJSON (RFC 7946): {message}", path.display())]
    NotGeoJson {
        /// The file.
        path: PathBuf,
        /// The reader's message.
        message: String,
    },
    /// A geometry that is not an area.
    #[error("{}: {where_}: a {kind} is not a fire perimeter: give a Polygon or MultiPolygon", path.display())]
    NotAnArea {
        /// The file.
        path: PathBuf,
        /// Which feature (and polygon).
        where_: Place,
        /// The geometry's type.
        kind: &'static str,
    },
    /// A ring whose last position is not its first.
    #[error("{}: {where_}: the {ring} is not closed: its last position must repeat its first (RFC 7946, 3.1.6)", path.display())]
    OpenRing {
        /// The file.
        path: PathBuf,
        /// Where.
        where_: Place,
        /// Which ring.
        ring: Ring,
    },
    /// A ring of fewer than four positions.
    #[error("{}: {where_}: the {ring} has {positions} positions; a ring needs at least 4 (3 corners and the first again)", path.display())]
    TooShort {
        /// The file.
        path: PathBuf,
        /// Where.
        where_: Place,
        /// Which ring.
        ring: Ring,
        /// How many it has.
        positions: usize,
    },
    /// A position with a coordinate out of range (or not a number).
    #[error("{}: {where_}: position {index} of the {ring} is [{lon}, {lat}]: {why}{}", path.display(), if *swapped { "; it looks like latitude and longitude are swapped: GeoJSON gives [longitude, latitude]" } else { "" })]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// Where.
        where_: Place,
        /// Which ring.
        ring: Ring,
        /// Index of the position in the ring.
        index: usize,
        /// Its first coordinate (longitude).
        lon: f64,
        /// Its second (latitude).
        lat: f64,
        /// What is wrong.
        why: &'static str,
        /// Whether swapping the two would make it valid.
        swapped: bool,
    },
    /// Polygons that have no area once repaired (every ring collapses to
    /// a line or a point).
    #[error("{}: {where_}: not a valid polygon: {reason}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Where (the first polygon).
        where_: Place,
        /// What the repair found.
        reason: String,
    },
    /// Nothing to fly over.
    #[error("{}: {where_}: the MultiPolygon has no polygon", path.display())]
    EmptyMultiPolygon {
        /// The file.
        path: PathBuf,
        /// Where.
        where_: Place,
    },
    /// No feature has an area.
    #[error("{}: the file has no Polygon or MultiPolygon feature", path.display())]
    NoArea {
        /// The file.
        path: PathBuf,
    },
}

/// Where in the file a problem is: the feature (in a FeatureCollection) and
/// the polygon (in a MultiPolygon), both from 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Place {
    /// Index of the feature in its collection (None: the file is one feature
    /// or one geometry).
    pub feature: Option<usize>,
    /// Index of the polygon in its MultiPolygon.
    pub polygon: Option<usize>,
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.feature {
            Some(i) => write!(f, "feature {i}")?,
            None => write!(f, "the geometry")?,
        }
        if let Some(p) = self.polygon {
            write!(f, ", polygon {p}")?;
        }
        Ok(())
    }
}

/// A ring of a polygon: the exterior, or hole `k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ring {
    /// The outer boundary.
    Exterior,
    /// Hole `k` (an unburnt island), from 0.
    Hole(usize),
}

impl std::fmt::Display for Ring {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Ring::Exterior => write!(f, "exterior ring"),
            Ring::Hole(k) => write!(f, "hole {k}"),
        }
    }
}

/// A perimeter as flown: the area its polygons mean, and how it was
/// repaired to get there.
#[derive(Debug, Clone, PartialEq)]
pub struct Perimeter {
    /// The union of the repaired polygons: x longitude, y latitude,
    /// degrees; longitudes continue past 180 across the antimeridian.
    pub area: MultiPolygon<f64>,
    /// Each repair made, in file order (empty for a valid perimeter).
    pub repairs: Vec<Repair>,
}

/// Read a perimeter file: longitude/latitude degrees (x = longitude), the
/// repaired union of its polygons.
pub fn load(path: &Path) -> Result<MultiPolygon<f64>, PerimeterError> {
    load_with_repairs(path).map(|p| p.area)
}

/// Read a perimeter file with the repairs it needed, each also logged as a
/// warning.
pub fn load_with_repairs(path: &Path) -> Result<Perimeter, PerimeterError> {
    let text = std::fs::read_to_string(path).map_err(|source| PerimeterError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_with_repairs(&text, path)
}

/// Parse perimeter text; `path` only names the source in errors.
pub fn parse(text: &str, path: &Path) -> Result<MultiPolygon<f64>, PerimeterError> {
    parse_with_repairs(text, path).map(|p| p.area)
}

/// Parse perimeter text with the repairs it needed, each also logged as a
/// warning; `path` only names the source.
pub fn parse_with_repairs(text: &str, path: &Path) -> Result<Perimeter, PerimeterError> {
    // A byte-order mark is no part of JSON (RFC 8259, 8.1), but editors on
    // some systems write one: skip it.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| PerimeterError::NotJson {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
    let gj: GeoJson = serde_json::from_value(value).map_err(|e| PerimeterError::NotGeoJson {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    let mut reader = read::Reader {
        path,
        features: Vec::new(),
        first_lon: None,
    };
    match gj {
        GeoJson::Geometry(g) => reader.geometry(&g.value, None)?,
        GeoJson::Feature(f) => reader.feature(f.geometry.as_ref().map(|g| &g.value), None)?,
        GeoJson::FeatureCollection(fc) => {
            for (i, f) in fc.features.iter().enumerate() {
                reader.feature(f.geometry.as_ref().map(|g| &g.value), Some(i))?;
            }
        }
    }
    let Some(first) = reader.features.first() else {
        return Err(PerimeterError::NoArea {
            path: path.to_owned(),
        });
    };
    let first = Place {
        feature: first.index,
        polygon: first.polygons[0].0,
    };
    let (area, repairs) = repair::repair(&reader.features);
    for r in &repairs {
        tracing::warn!("{}: {r}", path.display());
    }
    if area.0.is_empty() {
        return Err(PerimeterError::Invalid {
            path: path.to_owned(),
            where_: first,
            reason: "no polygon of the file has an area once repaired: every ring collapses to a line or a point".into(),
        });
    }
    Ok(Perimeter { area, repairs })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<MultiPolygon<f64>, PerimeterError> {
        parse(text, Path::new("fire.geojson"))
    }

    const SQUARE: &str = "[[-111.7,35.1],[-111.6,35.1],[-111.6,35.2],[-111.7,35.2],[-111.7,35.1]]";

    #[test]
    fn a_polygon_a_feature_and_a_collection_read_alike() {
        let poly = format!(r#"{{"type":"Polygon","coordinates":[{SQUARE}]}}"#);
        let feature = format!(r#"{{"type":"Feature","properties":{{}},"geometry":{poly}}}"#);
        let fc = format!(r#"{{"type":"FeatureCollection","features":[{feature}]}}"#);
        for t in [&poly, &feature, &fc] {
            let m = read(t).unwrap();
            assert_eq!(m.0.len(), 1);
            assert_eq!(m.0[0].exterior().0.len(), 5);
        }
    }

    #[test]
    fn a_multipolygon_keeps_its_spot_fire_and_its_holes() {
        let hole =
            "[[-111.68,35.12],[-111.68,35.14],[-111.66,35.14],[-111.66,35.12],[-111.68,35.12]]";
        let spot = "[[-111.5,35.1],[-111.49,35.1],[-111.49,35.11],[-111.5,35.1]]";
        let t = format!(r#"{{"type":"MultiPolygon","coordinates":[[{SQUARE},{hole}],[{spot}]]}}"#);
        let m = read(&t).unwrap();
        assert_eq!(m.0.len(), 2);
        assert_eq!(m.0[0].interiors().len(), 1);
    }

    #[test]
    fn each_bad_perimeter_says_what_and_where() {
        let cases: [(String, &str); 8] = [
            ("{ not json".into(), "fire.geojson:1:3: the fire perimeter is not JSON"),
            (r#"{"type":"Circle","radius":3}"#.into(), "is not GeoJSON"),
            (
                r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":null,"geometry":{"type":"Point","coordinates":[1,2]}}]}"#.into(),
                "feature 0: a Point is not a fire perimeter",
            ),
            (
                r#"{"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1],[0,1]]]}"#.into(),
                "the geometry: the exterior ring is not closed",
            ),
            (
                r#"{"type":"Polygon","coordinates":[[[0,0],[1,0],[0,0]]]}"#.into(),
                "the exterior ring has 3 positions",
            ),
            (
                r#"{"type":"Polygon","coordinates":[[[0,0],[1,1],[2,2],[0,0]]]}"#.into(),
                "the geometry: not a valid polygon: no polygon of the file has an area once repaired",
            ),
            (
                r#"{"type":"MultiPolygon","coordinates":[[[[35.1,-111.7],[35.2,-111.7],[35.2,-111.6],[35.1,-111.7]]]]}"#.into(),
                "the geometry, polygon 0: position 0 of the exterior ring is [35.1, -111.7]: latitude beyond +-90 degrees; it looks like latitude and longitude are swapped",
            ),
            (
                r#"{"type":"MultiPolygon","coordinates":[]}"#.into(),
                "the geometry: the MultiPolygon has no polygon",
            ),
        ];
        for (text, want) in cases {
            let e = read(&text).unwrap_err().to_string();
            assert!(e.starts_with("fire.geojson"), "{e}");
            assert!(e.contains(want), "{text}\n  gave: {e}\n  want: {want}");
        }
    }

    #[test]
    fn a_bow_tie_is_repaired_into_its_two_lobes_with_where_it_crossed() {
        let p = parse_with_repairs(
            "\u{feff}{\"type\":\"Polygon\",\"coordinates\":[[[0,0],[1,1],[1,0],[0,1],[0,0]]]}",
            Path::new("fire.geojson"),
        )
        .unwrap();
        assert_eq!(p.area.0.len(), 2);
        assert!((geo::Area::unsigned_area(&p.area) - 0.5).abs() < 1e-12);
        assert_eq!(p.repairs.len(), 1, "{:?}", p.repairs);
        let r = &p.repairs[0];
        assert_eq!((r.lon, r.lat), (0.5, 0.5));
        assert_eq!(
            r.to_string(),
            "the geometry: the exterior ring crosses itself at [0.500000, 0.500000]: each lobe kept"
        );
    }

    #[test]
    fn longitudes_continue_across_the_antimeridian() {
        let m = read(
            r#"{"type":"Polygon","coordinates":[[[179.99,10],[-179.99,10],[-179.99,10.01],[179.99,10.01],[179.99,10]]]}"#,
        )
        .unwrap();
        let xs: Vec<f64> = m.0[0].exterior().0.iter().map(|c| c.x).collect();
        assert!(xs.iter().all(|x| (x - 180.0).abs() < 0.0101), "{xs:?}");
        assert_eq!(xs[0], 179.99);
    }

    #[test]
    fn a_missing_file_names_it() {
        let e = load(Path::new("no/such/fire.geojson"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("no/such/fire.geojson: cannot read"), "{e}");
    }
}
