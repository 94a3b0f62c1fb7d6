//! The fence each companion uploads to its autopilot: an inclusion box
//! around the mission's field and the vehicle's own home, with a margin,
//! and a ceiling above the leaders' bands, so that a vehicle that flies off
//! (a bad position, a fly-away, a wrong waypoint) is brought back by its
//! autopilot's own fence action (ArduPilot FENCE_ACTION, PX4 GF_ACTION:
//! see docs/emulator.md and docs/autopilot.md).
//!
//! The box holds the whole field (every coalition zone, sector and leader
//! pad of a seeded mission lies in it) and the home: a box is convex, so
//! the straight transit from home to any station stays inside. The margin
//! leaves room for the leaders' loiters at the field's edge and for an
//! autopilot's overshoot.
//!
//! The ceiling is [`CEILING_ABOVE_TOP_BAND_M`] above the top of the room the
//! leaders' bands may fill (`fleet.leader_alt_m + LEADER_BAND_ROOM_M`,
//! [`super::layers`]): every leader band lies in that room whatever the
//! mission's separation, so the ceiling stays that far above the highest
//! leader, 30 m with the defaults (top band 160 m, ceiling 190 m).

use crate::autopilot::FenceSpec;
use crate::model::mission::LEADER_BAND_ROOM_M;
use crate::model::{GeoOrigin, Vec2};

/// Margin around the field and the home, metres.
pub const FENCE_MARGIN_M: f64 = 500.0;

/// Ceiling above the top of the leaders' bands, metres.
pub const CEILING_ABOVE_TOP_BAND_M: f64 = 30.0;

/// The fence's ceiling, metres above home, for leader bands from
/// `leader_alt_m` (`fleet.leader_alt_m`) up.
pub fn ceiling_m(leader_alt_m: f64) -> f64 {
    leader_alt_m + LEADER_BAND_ROOM_M + CEILING_ABOVE_TOP_BAND_M
}

/// The fence of a vehicle whose home is `home` (local metres) in a field of
/// side `field_m` from `origin`, under leaders' bands from `leader_alt_m` up.
pub fn mission_fence(origin: &GeoOrigin, field_m: f64, home: Vec2, leader_alt_m: f64) -> FenceSpec {
    let lo =
        Vec2::new(home.x.min(0.0), home.y.min(0.0)) - Vec2::new(FENCE_MARGIN_M, FENCE_MARGIN_M);
    let hi = Vec2::new(home.x.max(field_m), home.y.max(field_m))
        + Vec2::new(FENCE_MARGIN_M, FENCE_MARGIN_M);
    let corners = [
        Vec2::new(lo.x, lo.y),
        Vec2::new(lo.x, hi.y),
        Vec2::new(hi.x, hi.y),
        Vec2::new(hi.x, lo.y),
    ];
    FenceSpec {
        inclusion: corners.iter().map(|c| origin.to_wgs84(*c)).collect(),
        exclusions: Vec::new(),
        alt_max_m: ceiling_m(leader_alt_m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fence_holds_the_field_and_a_home_outside_it() {
        let o = GeoOrigin {
            lat: 35.1,
            lon: -111.75,
            alt_m: 2100.0,
        };
        let home = Vec2::new(-1200.0, 300.0);
        let f = mission_fence(&o, 2000.0, home, 120.0);
        let local: Vec<Vec2> = f
            .inclusion
            .iter()
            .map(|(la, lo)| o.to_local(*la, *lo))
            .collect();
        let (min_x, max_x) = (
            local.iter().map(|p| p.x).fold(f64::INFINITY, f64::min),
            local.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max),
        );
        let (min_y, max_y) = (
            local.iter().map(|p| p.y).fold(f64::INFINITY, f64::min),
            local.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max),
        );
        assert!((min_x + 1700.0).abs() < 0.01 && (max_x - 2500.0).abs() < 0.01);
        assert!((min_y + 500.0).abs() < 0.01 && (max_y - 2500.0).abs() < 0.01);
        assert_eq!(f.alt_max_m, 190.0);
        assert_eq!(f.inclusion.len(), 4);
    }

    #[test]
    fn the_ceiling_stays_above_the_top_leader_band_for_any_separation() {
        for sep in [1.0, 5.0, 10.0, 15.0, 20.0, 30.0, 45.0] {
            let flight = crate::drone::Flight {
                follower_alt_m: 40.0,
                orbit_speed_mps: 5.0,
                leader_alt_m: 120.0,
                leader_loiter_radius_m: 80.0,
                takeoff_deadline_s: 60.0,
                separation_m: sep,
            };
            let top = crate::drone::layers::top_leader_alt_m(&flight, 64);
            let ceiling = ceiling_m(flight.leader_alt_m);
            assert!(
                ceiling - top >= CEILING_ABOVE_TOP_BAND_M,
                "{sep}: {top} {ceiling}"
            );
        }
    }
}
