//! Altitude layers: how the fleet keeps its vehicles apart in height, as
//! crewed fire aviation separates aircraft over a fire by altitude band.
//!
//! - Leaders loiter at `fleet.leader_alt_m` over their coalition centres;
//!   the placement keeps those centres apart (two zones do not overlap), so
//!   no two leader circles meet.
//! - Followers fly below the leaders, in bands `fleet.separation_m` apart
//!   from `fleet.follower_alt_m` up to `leader_alt_m - separation_m`:
//!   `B = floor((leader_alt_m - separation_m - follower_alt_m) / separation_m) + 1`
//!   bands (5 with the defaults 40 m, 120 m and 15 m: 40, 55, 70, 85, 100 m).
//! - The follower of sector `s` of coalition `c` (of `S` sectors each)
//!   climbs, transits and orbits in band `(c * S + s) mod B`. Neighbouring
//!   orbits are the sectors of one coalition, and they are `S` consecutive
//!   bands (distinct when `S <= B`, which the mission's validation asks);
//!   same-band orbits of different coalitions lie in zones that do not
//!   overlap. Transits of two followers share a band only when their
//!   `c * S + s` agree modulo `B`, so most crossing tracks are in different
//!   bands; the run's report measures the closest approach that remains
//!   (`crate::model::separation`).
//!
//! Each drone computes its band from its own assignment: no message.

use super::Flight;
use crate::model::mission::follower_bands;

/// Number of follower bands below the leaders.
/// (At least 1: a mission's validation asks for one band per sector.)
pub fn bands(flight: &Flight) -> usize {
    follower_bands(
        flight.follower_alt_m,
        flight.leader_alt_m,
        flight.separation_m,
    )
    .max(1)
}

/// Altitude above home, metres, of the follower of `sector` of `coalition`
/// in a mission of `sectors` sectors per coalition.
pub fn follower_alt_m(flight: &Flight, coalition: usize, sector: usize, sectors: usize) -> f64 {
    let band = (coalition * sectors.max(1) + sector) % bands(flight);
    flight.follower_alt_m + band as f64 * flight.separation_m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flight() -> Flight {
        Flight {
            follower_alt_m: 40.0,
            orbit_speed_mps: 5.0,
            leader_alt_m: 120.0,
            leader_loiter_radius_m: 80.0,
            takeoff_deadline_s: 60.0,
            separation_m: 15.0,
        }
    }

    #[test]
    fn five_bands_below_the_leaders_with_the_defaults() {
        let f = flight();
        assert_eq!(bands(&f), 5);
        let alts: Vec<f64> = (0..5).map(|s| follower_alt_m(&f, 0, s, 5)).collect();
        assert_eq!(alts, [40.0, 55.0, 70.0, 85.0, 100.0]);
        assert!(alts.iter().all(|a| a + f.separation_m <= f.leader_alt_m));
    }

    #[test]
    fn the_sectors_of_a_coalition_never_share_a_band() {
        let f = flight();
        for sectors in 1..=bands(&f) {
            for c in 0..7 {
                let mut alts: Vec<f64> = (0..sectors)
                    .map(|s| follower_alt_m(&f, c, s, sectors))
                    .collect();
                alts.sort_by(f64::total_cmp);
                for w in alts.windows(2) {
                    assert!(w[1] - w[0] >= f.separation_m, "S={sectors} c={c}: {alts:?}");
                }
            }
        }
    }
}
