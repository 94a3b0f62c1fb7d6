//! Local east/north frame in metres anchored at a WGS84 origin.
//!
//! The field of a mission is at most a few tens of kilometres across, so a local
//! tangent plane with the WGS84 radii of curvature at the origin places points on
//! a map to well under a metre of error over the field.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A point or displacement in the local frame: `x` east, `y` north, metres.
pub type Vec2 = Vector2<f64>;

const WGS84_A: f64 = 6_378_137.0;
const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// The WGS84 position of the local frame's origin (its south-west corner).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeoOrigin {
    /// Latitude in degrees.
    pub lat: f64,
    /// Longitude in degrees.
    pub lon: f64,
    /// Altitude above mean sea level in metres.
    #[serde(default)]
    pub alt_m: f64,
}

/// A longitude brought back within +-180 degrees (a perimeter across the
/// antimeridian is read with its longitudes continued past 180).
pub fn wrap_lon(lon: f64) -> f64 {
    if lon > 180.0 {
        lon - 360.0
    } else if lon < -180.0 {
        lon + 360.0
    } else {
        lon
    }
}

impl GeoOrigin {
    /// Meridian and prime-vertical radii of curvature at the origin, metres.
    fn radii(&self) -> (f64, f64) {
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let s = self.lat.to_radians().sin();
        let w = (1.0 - e2 * s * s).sqrt();
        let meridian = WGS84_A * (1.0 - e2) / (w * w * w);
        let prime_vertical = WGS84_A / w;
        (meridian, prime_vertical)
    }

    /// Latitude and longitude (degrees) of a local point.
    pub fn to_wgs84(&self, p: Vec2) -> (f64, f64) {
        let (m, n) = self.radii();
        let lat = self.lat + (p.y / m).to_degrees();
        let lon = self.lon + (p.x / (n * self.lat.to_radians().cos())).to_degrees();
        (lat, lon)
    }

    /// Local point of a latitude and longitude (degrees).
    pub fn to_local(&self, lat: f64, lon: f64) -> Vec2 {
        let (m, n) = self.radii();
        let y = (lat - self.lat).to_radians() * m;
        let x = (lon - self.lon).to_radians() * n * self.lat.to_radians().cos();
        Vec2::new(x, y)
    }
}

/// Compass bearing of `v` in radians, clockwise from north, in `[0, 2*pi)`.
pub fn bearing(v: Vec2) -> f64 {
    let b = v.x.atan2(v.y);
    if b < 0.0 {
        b + std::f64::consts::TAU
    } else {
        b
    }
}

/// Unit vector pointing along a compass bearing (radians clockwise from north).
pub fn from_bearing(b: f64) -> Vec2 {
    Vec2::new(b.sin(), b.cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_sub_millimetre_over_a_field() {
        let o = GeoOrigin {
            lat: 35.2,
            lon: -111.65,
            alt_m: 2100.0,
        };
        for p in [
            Vec2::new(0.0, 0.0),
            Vec2::new(10_000.0, 10_000.0),
            Vec2::new(-3_000.0, 7_500.0),
        ] {
            let (lat, lon) = o.to_wgs84(p);
            let q = o.to_local(lat, lon);
            assert!((p - q).norm() < 1e-3, "{p:?} -> {q:?}");
        }
    }

    #[test]
    fn one_degree_of_latitude_is_about_111_km() {
        let o = GeoOrigin {
            lat: 45.0,
            lon: 0.0,
            alt_m: 0.0,
        };
        let p = o.to_local(46.0, 0.0);
        assert!((p.y - 111_132.0).abs() < 200.0, "{}", p.y);
    }

    #[test]
    fn bearings_are_clockwise_from_north() {
        assert!((bearing(Vec2::new(0.0, 1.0)) - 0.0).abs() < 1e-12);
        assert!((bearing(Vec2::new(1.0, 0.0)) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let v = from_bearing(1.0);
        assert!((bearing(v) - 1.0).abs() < 1e-12);
    }
}
