//! The sectors of a coalition zone and the point each observer orbits.
//!
//! A zone of radius `R` is cut into `S` equal arcs of `2*pi/S`; sector `s`
//! spans compass bearings `[s, s + 1) * 2*pi/S` clockwise from north. Its
//! observer orbits clockwise around the sector point: the centroid of the
//! circular sector, on the bisecting bearing at `2 R sin(a) / (3 a)` from the
//! centre with `a = pi/S` (at the centre when `S = 1`). See docs/geometry.md.

use serde::{Deserialize, Serialize};

use crate::model::geometry::{from_bearing, Vec2};

/// One place of a coalition: a sector and its orbit centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SectorPoint {
    /// Sector index, 0-based, clockwise from north.
    pub sector: usize,
    /// Orbit centre in the local frame.
    pub pos: Vec2,
    /// Bearing of the sector's bisector, radians clockwise from north.
    pub bearing_rad: f64,
}

/// Distance of the sector point from the coalition centre.
pub fn sector_point_distance(radius: f64, sectors: usize) -> f64 {
    if sectors <= 1 {
        return 0.0;
    }
    let a = std::f64::consts::PI / sectors as f64;
    2.0 * radius * a.sin() / (3.0 * a)
}

/// The `sectors` sector points of a zone.
pub fn sector_points(centre: Vec2, radius: f64, sectors: usize) -> Vec<SectorPoint> {
    let d = sector_point_distance(radius, sectors);
    (0..sectors)
        .map(|s| {
            let bearing_rad = (s as f64 + 0.5) * std::f64::consts::TAU / sectors as f64;
            SectorPoint {
                sector: s,
                pos: centre + from_bearing(bearing_rad) * d,
                bearing_rad,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_sectors_sit_east_and_west_of_a_half_disc_centroid() {
        let pts = sector_points(Vec2::new(0.0, 0.0), 300.0, 2);
        let d = 4.0 * 300.0 / (3.0 * std::f64::consts::PI);
        assert!(
            (pts[0].pos - Vec2::new(d, 0.0)).norm() < 1e-9,
            "{:?}",
            pts[0]
        );
        assert!((pts[1].pos - Vec2::new(-d, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn sector_points_are_evenly_spread_clockwise() {
        let pts = sector_points(Vec2::new(10.0, 20.0), 500.0, 5);
        for w in pts.windows(2) {
            let step = w[1].bearing_rad - w[0].bearing_rad;
            assert!((step - std::f64::consts::TAU / 5.0).abs() < 1e-12);
        }
        let r0 = (pts[0].pos - Vec2::new(10.0, 20.0)).norm();
        assert!(pts
            .iter()
            .all(|p| ((p.pos - Vec2::new(10.0, 20.0)).norm() - r0).abs() < 1e-9));
    }
}
