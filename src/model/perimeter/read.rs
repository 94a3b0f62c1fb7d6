//! Reading a perimeter's GeoJSON geometries into polygons: each ring
//! closed, of at least 4 positions, every coordinate in range, longitudes
//! continued across the antimeridian from the file's first position.

use std::path::Path;

use geo::{Coord, LineString, Polygon};
use geojson::{GeometryValue, Position};

use super::repair::Feature;
use super::{PerimeterError, Place, Ring};

/// The features read so far from one file.
pub(super) struct Reader<'a> {
    pub path: &'a Path,
    pub features: Vec<Feature>,
    /// The longitude of the file's first position: every other one is
    /// taken within 180 degrees of it.
    pub first_lon: Option<f64>,
}

impl Reader<'_> {
    /// Read one feature's geometry (None: a feature without one).
    pub fn feature(
        &mut self,
        g: Option<&GeometryValue>,
        feature: Option<usize>,
    ) -> Result<(), PerimeterError> {
        match g {
            // A feature without a geometry (RFC 7946 allows null) holds no area.
            None => Ok(()),
            Some(g) => self.geometry(g, feature),
        }
    }

    /// Read one geometry, feature `feature` of the file.
    pub fn geometry(
        &mut self,
        g: &GeometryValue,
        feature: Option<usize>,
    ) -> Result<(), PerimeterError> {
        let place = Place {
            feature,
            polygon: None,
        };
        match g {
            GeometryValue::Polygon { coordinates } => {
                let p = self.polygon(coordinates, place)?;
                self.features.push(Feature {
                    index: feature,
                    polygons: vec![(None, p)],
                });
            }
            GeometryValue::MultiPolygon { coordinates } => {
                if coordinates.is_empty() {
                    return Err(PerimeterError::EmptyMultiPolygon {
                        path: self.path.to_owned(),
                        where_: place,
                    });
                }
                let mut polygons = Vec::with_capacity(coordinates.len());
                for (k, rings) in coordinates.iter().enumerate() {
                    let at = Place {
                        polygon: Some(k),
                        ..place
                    };
                    polygons.push((Some(k), self.polygon(rings, at)?));
                }
                self.features.push(Feature {
                    index: feature,
                    polygons,
                });
            }
            other => {
                return Err(PerimeterError::NotAnArea {
                    path: self.path.to_owned(),
                    where_: place,
                    kind: other.type_name(),
                })
            }
        }
        Ok(())
    }

    fn polygon(
        &mut self,
        rings: &[Vec<Position>],
        place: Place,
    ) -> Result<Polygon<f64>, PerimeterError> {
        let path = self.path;
        let path = || path.to_owned();
        if rings.is_empty() {
            return Err(PerimeterError::TooShort {
                path: path(),
                where_: place,
                ring: Ring::Exterior,
                positions: 0,
            });
        }
        let mut out = Vec::with_capacity(rings.len());
        for (r, ring) in rings.iter().enumerate() {
            let role = if r == 0 {
                Ring::Exterior
            } else {
                Ring::Hole(r - 1)
            };
            if ring.len() < 4 {
                return Err(PerimeterError::TooShort {
                    path: path(),
                    where_: place,
                    ring: role,
                    positions: ring.len(),
                });
            }
            let mut coords = Vec::with_capacity(ring.len());
            for (index, p) in ring.iter().enumerate() {
                let (lon, lat) = (p[0], p[1]);
                if let Some(why) = out_of_range(lon, lat) {
                    return Err(PerimeterError::OutOfRange {
                        path: path(),
                        where_: place,
                        ring: role,
                        index,
                        lon,
                        lat,
                        why,
                        swapped: out_of_range(lat, lon).is_none(),
                    });
                }
                coords.push(Coord {
                    x: self.unwrap(lon),
                    y: lat,
                });
            }
            if coords.first() != coords.last() {
                return Err(PerimeterError::OpenRing {
                    path: path(),
                    where_: place,
                    ring: role,
                });
            }
            out.push(LineString::new(coords));
        }
        let exterior = out.remove(0);
        Ok(Polygon::new(exterior, out))
    }

    /// `lon` within 180 degrees of the file's first longitude: across the
    /// antimeridian, 179.9 after -179.9 reads -180.1 (unchanged elsewhere).
    fn unwrap(&mut self, lon: f64) -> f64 {
        let first = *self.first_lon.get_or_insert(lon);
        let turns = ((lon - first) / 360.0).round();
        if turns == 0.0 {
            lon
        } else {
            lon - 360.0 * turns
        }
    }
}

/// What is wrong with a longitude/latitude pair, if anything.
fn out_of_range(lon: f64, lat: f64) -> Option<&'static str> {
    if !lon.is_finite() || !lat.is_finite() {
        Some("a coordinate is not a finite number")
    } else if !(-90.0..=90.0).contains(&lat) {
        Some("latitude beyond +-90 degrees")
    } else if !(-180.0..=180.0).contains(&lon) {
        Some("longitude beyond +-180 degrees")
    } else {
        None
    }
}
