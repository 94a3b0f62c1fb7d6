//! The transit band: the height a follower flies from where it took off to
//! its sector point.
//!
//! A follower orbits in its sector's band ([`super::layers`]), and the
//! bands repeat every `B` places, so the orbit of another coalition may lie
//! in the same band right on a follower's track out: fig3 536 (a member
//! 2.1 m from another's orbit, both at 40 m) and 231 (a replacement's
//! transit, 3.0 m). Every drone knows every sector point and its band from
//! the fire report, so the follower picks its transit band from them, with
//! no message:
//!
//! - the clearance of a band is the closest 3-D approach of the track at
//!   that height to any orbit circle but its own (the track's horizontal
//!   distance to the circle, and the height between the bands);
//! - it flies its sector's band when that band's clearance is at least
//!   `fleet.separation_m + TRANSIT_MARGIN_M`; otherwise the band nearest
//!   its sector's band that has that clearance (the lower one of two as
//!   near), and when no band has it, the band of the largest clearance;
//! - it takes off to the transit band, flies to its sector point in it,
//!   and changes height to its sector's band over its own point, where no
//!   other orbit is.
//!
//! Every orbit counts, flown or not yet: a drone does not know which are
//! held, and the result must not depend on who has arrived.

use super::{layers, Flight};
use crate::coalition::instance::Coalition;
use crate::model::Vec2;

/// Clearance beyond the separation a transit keeps from an orbit, metres:
/// the same hold margin as the leaders' bands, so that a transit one band
/// above or below an orbit it crosses (exactly a separation) looks for a
/// band farther away.
pub const TRANSIT_MARGIN_M: f64 = crate::model::mission::LEADER_HOLD_MARGIN_M;

/// A follower's transit to its sector point.
#[derive(Debug, Clone, Copy)]
pub struct Track {
    /// Its coalition and sector.
    pub coalition: usize,
    /// Sector within the coalition.
    pub sector: usize,
    /// Where it takes off, local metres.
    pub from: Vec2,
    /// Its sector point, local metres.
    pub to: Vec2,
}

/// Horizontal distance from `p` to the segment `a`-`b`, and how far along
/// it from `a` the closest point lies, metres.
pub(super) fn to_segment(p: Vec2, a: Vec2, b: Vec2) -> (f64, f64) {
    let ab = b - a;
    let len = ab.norm();
    if len == 0.0 {
        return ((p - a).norm(), 0.0);
    }
    let along = ((p - a).dot(&ab) / len).clamp(0.0, len);
    ((p - (a + ab * (along / len))).norm(), along)
}

/// The closest approach, metres, of `track` flown at `alt_m` to the orbits
/// (radius `orbit_radius_m`) of every other place of `coalitions` (and of
/// its own place when `own_counts`: a relief's, where the member it
/// relieves still orbits).
fn clearance_m(
    flight: &Flight,
    coalitions: &[Coalition],
    orbit_radius_m: f64,
    track: &Track,
    alt_m: f64,
    own_counts: bool,
) -> f64 {
    let mut closest = f64::INFINITY;
    for co in coalitions {
        let sectors = co.sectors.len();
        for sp in &co.sectors {
            if !own_counts && (co.id, sp.sector) == (track.coalition, track.sector) {
                continue;
            }
            let across = (to_segment(sp.pos, track.from, track.to).0 - orbit_radius_m).max(0.0);
            let up = alt_m - layers::follower_alt_m(flight, co.id, sp.sector, sectors);
            closest = closest.min(across.hypot(up));
        }
    }
    closest
}

/// The transit band's altitude above home, metres (see the module).
pub fn transit_alt_m(
    flight: &Flight,
    coalitions: &[Coalition],
    orbit_radius_m: f64,
    track: &Track,
) -> f64 {
    let own = layers::follower_alt_m(
        flight,
        track.coalition,
        track.sector,
        sectors(coalitions, track.coalition),
    );
    band_near(flight, coalitions, orbit_radius_m, track, own, false)
}

/// Sectors of coalition `k` of `coalitions` (1 for a coalition unknown).
pub fn sectors(coalitions: &[Coalition], k: usize) -> usize {
    coalitions.get(k).map_or(1, |co| co.sectors.len())
}

/// A relief's transit band ([`super::replace::Relief`]): as a transit's,
/// from the relief band ([`layers::relief_alt_m`]) instead of the sector's,
/// and with the orbit of its own sector counted (the member it relieves
/// flies it).
pub fn relief_transit_alt_m(
    flight: &Flight,
    coalitions: &[Coalition],
    orbit_radius_m: f64,
    track: &Track,
) -> f64 {
    let own = layers::relief_alt_m(
        flight,
        track.coalition,
        track.sector,
        sectors(coalitions, track.coalition),
    );
    band_near(flight, coalitions, orbit_radius_m, track, own, true)
}

/// The band nearest `own` whose clearance is wanted (see the module).
fn band_near(
    flight: &Flight,
    coalitions: &[Coalition],
    orbit_radius_m: f64,
    track: &Track,
    own: f64,
    own_counts: bool,
) -> f64 {
    let wanted = flight.separation_m + TRANSIT_MARGIN_M;
    let band_alt = |b: usize| flight.follower_alt_m + b as f64 * flight.separation_m;
    let mut bands: Vec<(f64, f64)> = (0..layers::bands(flight))
        .map(|b| {
            let alt = band_alt(b);
            (
                alt,
                clearance_m(flight, coalitions, orbit_radius_m, track, alt, own_counts),
            )
        })
        .collect();
    if bands
        .iter()
        .any(|&(alt, c)| (alt - own).abs() < 1e-9 && c >= wanted)
    {
        return own;
    }
    // Nearest to the sector's band first, the lower of two as near.
    bands.sort_by(|a, b| {
        (a.0 - own)
            .abs()
            .total_cmp(&(b.0 - own).abs())
            .then(a.0.total_cmp(&b.0))
    });
    if let Some(&(alt, _)) = bands.iter().find(|&&(_, c)| c >= wanted) {
        return alt;
    }
    bands
        .iter()
        .fold((own, f64::NEG_INFINITY), |best, &(alt, c)| {
            if c > best.1 {
                (alt, c)
            } else {
                best
            }
        })
        .0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coalition::sectors::SectorPoint;
    use crate::coalition::value::Requirement;

    fn flight() -> Flight {
        Flight::defaults()
    }

    /// Coalitions of three sectors on a line: coalition `k`'s sector `s`
    /// at east `1000 k + 200 s`, north 0.
    fn coalitions(n: usize) -> Vec<Coalition> {
        (0..n)
            .map(|k| {
                let mut co = Coalition {
                    id: k,
                    centre: Vec2::new(1000.0 * k as f64 + 200.0, 0.0),
                    radius_m: 300.0,
                    overlap: 1.0,
                    priority: 100,
                    requirement: Requirement {
                        properties: vec![0.0],
                        resources: vec![0.0],
                        mission_time_s: 0.0,
                        min_stint_s: None,
                        return_speed_mps: None,
                    },
                    sectors: Vec::new(),
                };
                co.sectors = (0..3)
                    .map(|s| SectorPoint {
                        sector: s,
                        pos: Vec2::new(1000.0 * k as f64 + 200.0 * s as f64, 0.0),
                        bearing_rad: 0.0,
                    })
                    .collect();
                co
            })
            .collect()
    }

    #[test]
    fn a_track_clear_of_other_orbits_flies_its_sector_band() {
        let f = flight();
        let cos = coalitions(2);
        // From 500 m south of coalition 1's sector 2, straight north to it.
        let track = Track {
            coalition: 1,
            sector: 2,
            from: Vec2::new(1400.0, -500.0),
            to: Vec2::new(1400.0, 0.0),
        };
        // Coalition 1's sector 2 is band (3 + 2) mod 5 = 0: 40 m.
        assert_eq!(transit_alt_m(&f, &cos, 30.0, &track), 40.0);
    }

    #[test]
    fn a_track_over_an_orbit_of_its_band_flies_two_bands_away() {
        let f = flight();
        let cos = coalitions(2);
        // Coalition 1's sector 2 (band 0, 40 m), from west of coalition 0:
        // the track crosses coalition 0's sector 0 (band 0), 1 (band 1)
        // and 2 (band 2), and coalition 1's sectors 0 (band 3) and 1
        // (band 4): every band has an orbit on it.
        let track = Track {
            coalition: 1,
            sector: 2,
            from: Vec2::new(-500.0, 0.0),
            to: Vec2::new(1400.0, 0.0),
        };
        // No band clears them all, none better than another: its own.
        assert_eq!(transit_alt_m(&f, &cos, 30.0, &track), 40.0);
        assert_eq!(clearance_m(&f, &cos, 30.0, &track, 70.0, false), 0.0);
        // Only coalition 0's sector 0 on the track, 20 m to its side.
        let track = Track {
            coalition: 1,
            sector: 2,
            from: Vec2::new(-500.0, 50.0),
            to: Vec2::new(1400.0, 50.0),
        };
        let mut one = coalitions(2);
        one[0].sectors.truncate(1);
        one[1].sectors[0].pos.y = 500.0;
        one[1].sectors[1].pos.y = 500.0;
        // Sector band 40 m: 20 m beside coalition 0's sector 0 (orbit 30 m
        // from its point 50 m off the track) at the same height: clear.
        assert_eq!(transit_alt_m(&f, &one, 30.0, &track), 40.0);
        // With a 45 m orbit the track passes 5 m from it: 55 m is one
        // separation above (15.8 m, short of 20 m), 70 m two (30.4 m).
        assert_eq!(transit_alt_m(&f, &one, 45.0, &track), 70.0);
        assert!(clearance_m(&f, &one, 45.0, &track, 70.0, false) >= 20.0);
    }

    #[test]
    fn a_relief_flies_clear_of_the_orbit_of_its_own_sector() {
        let f = flight();
        let mut cos = coalitions(1);
        cos[0].sectors.truncate(1);
        // To coalition 0's sector 0 (band 0, 40 m), straight into its orbit.
        let track = Track {
            coalition: 0,
            sector: 0,
            from: Vec2::new(-2000.0, 0.0),
            to: Vec2::new(0.0, 0.0),
        };
        // A member's transit ignores its own orbit: nobody flies it yet.
        assert_eq!(transit_alt_m(&f, &cos, 30.0, &track), 40.0);
        // A relief's counts it (the member flies it) and starts from the
        // relief band, two above: 70 m, 30 m over the member's circle.
        assert_eq!(layers::relief_alt_m(&f, 0, 0, 1), 70.0);
        assert_eq!(relief_transit_alt_m(&f, &cos, 30.0, &track), 70.0);
        assert_eq!(clearance_m(&f, &cos, 30.0, &track, 40.0, true), 0.0);
        // The top band's relief waits two below.
        assert_eq!(layers::relief_alt_m(&f, 0, 4, 5), 70.0);
    }
}
