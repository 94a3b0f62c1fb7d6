//! Altitude layers: how the fleet keeps its vehicles apart in height, as
//! crewed fire aviation separates aircraft over a fire by altitude band.
//!
//! - Leaders fly above the followers, in bands `fleet.separation_m +
//!   LEADER_HOLD_MARGIN_M` (5 m: a plane's altitude hold) apart from
//!   `fleet.leader_alt_m` up to `leader_alt_m + LEADER_BAND_ROOM_M` (40 m):
//!   `BL = floor(LEADER_BAND_ROOM_M / (separation_m + LEADER_HOLD_MARGIN_M)) + 1`
//!   bands (3 with the defaults: 120, 140, 160 m). The leader of coalition `k` climbs,
//!   transits and loiters in band `k mod BL`. Leaders start from one launch
//!   site and fly to different centres, so their climbs and transits cross;
//!   with one band each (`k < BL`) no two of them level off, transit or
//!   loiter at one height (they climb together through the lower bands, and
//!   the first to level off leaves a separation below the next; a leader
//!   out of step with the others, its autopilot reset in the climb, is held
//!   by [`super::launch`]). Their loiters
//!   are apart anyway: the placement keeps the centres apart (two zones do
//!   not overlap), so no two leader circles meet, and leaders `k` and
//!   `k + BL` that share a band do so over zones that do not overlap. The
//!   fence's ceiling lies above the top of that room
//!   ([`super::fence::mission_fence`]), so it is above every leader band
//!   whatever the separation; a mission of two or more coalitions whose
//!   separation leaves room for a single leader band exits 2 at
//!   `fleet.separation_m`.
//! - Followers fly below the leaders, in bands `fleet.separation_m` apart
//!   from `fleet.follower_alt_m` up to `leader_alt_m - separation_m`:
//!   `B = floor((leader_alt_m - separation_m - follower_alt_m) / separation_m) + 1`
//!   bands (5 with the defaults 40 m, 120 m and 15 m: 40, 55, 70, 85, 100 m).
//! - The follower of sector `s` of coalition `c` (of `S` sectors each)
//!   orbits in band `(c * S + s) mod B`, and climbs and transits in it
//!   unless its track crosses another orbit too close in height
//!   ([`super::transit`] picks the band then). Neighbouring
//!   orbits are the sectors of one coalition, and they are `S` consecutive
//!   bands (distinct when `S <= B`, which the mission's validation asks);
//!   same-band orbits of different coalitions lie in zones that do not
//!   overlap. Transits of two followers share a band only when their
//!   `c * S + s` agree modulo `B`, so most crossing tracks are in different
//!   bands; the run's report measures the closest approach that remains
//!   (`crate::model::separation`).
//! - A successor (a follower that leads an orphaned coalition,
//!   [`super::succession`]) keeps orbiting its own sector in its sector's
//!   band: it does not climb to its coalition's leader band, where the lost
//!   leader's vehicle may still loiter over the centre (a leader whose
//!   companion or link failed, not its airframe), and its climb would cross
//!   the bands of its neighbours' orbits.
//! - A follower that leaves its sector in flight (its leader gave the
//!   sector to another member, [`super::replace`]; or it gave up and
//!   reported FAILED) returns home below every orbit band, in the return
//!   band `fleet.follower_alt_m - fleet.separation_m` (25 m with the
//!   defaults; [`return_alt_m`]): it comes down to that height where it is,
//!   then returns to launch at it ([`Intent::Return`]). Without it, RTL
//!   (which returns at the current altitude when that is above RTL_ALT or
//!   RTL_RETURN_ALT) flies it home in its sector's band, head-on along the
//!   track its replacement flies out on in the same band. Returns and
//!   outbound transits and orbits are then a separation apart vertically;
//!   two returns may share the band (they converge on home, where each
//!   lands). When the return band would lie below [`RETURN_BAND_MIN_M`]
//!   (10 m: trees and buildings under the track), the follower returns
//!   with RTL as before. Leaders (planes) return with RTL in their own band
//!   (ArduPlane's RTL_ALTITUDE -1, `crate::autopilot::arduplane`).
//!
//! Each drone computes its band from its own assignment: no message.

use super::{Flight, Role};
use crate::autopilot::Intent;
use crate::model::mission::{
    follower_bands, leader_band_spacing_m, leader_bands as leader_band_count,
};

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

/// Number of leader bands from `leader_alt_m` up.
pub fn leader_bands(flight: &Flight) -> usize {
    leader_band_count(flight.separation_m)
}

/// Altitude above home, metres, of the leader of `coalition`.
pub fn leader_band_alt_m(flight: &Flight, coalition: usize) -> f64 {
    let band = coalition % leader_bands(flight);
    flight.leader_alt_m + band as f64 * leader_band_spacing_m(flight.separation_m)
}

/// Altitude above home, metres, a drone of `role` flies as a leader: its
/// coalition's leader band ([`leader_band_alt_m`]); the lowest leader band
/// for a follower, which never flies as one (a successor keeps its sector's
/// band, see the module's documentation).
pub fn leader_alt_m(flight: &Flight, role: Role) -> f64 {
    match role {
        Role::Leader(k) => leader_band_alt_m(flight, k),
        Role::Follower(_) => flight.leader_alt_m,
    }
}

/// The highest leader band of a mission of `coalitions` coalitions, metres
/// above home.
pub fn top_leader_alt_m(flight: &Flight, coalitions: usize) -> f64 {
    let used = coalitions.clamp(1, leader_bands(flight));
    leader_band_alt_m(flight, used - 1)
}

/// Altitude above home, metres, of the follower of `sector` of `coalition`
/// in a mission of `sectors` sectors per coalition.
pub fn follower_alt_m(flight: &Flight, coalition: usize, sector: usize, sectors: usize) -> f64 {
    follower_band_alt_m(flight, follower_band(flight, coalition, sector, sectors))
}

/// The follower band of `sector` of `coalition`, 0 the lowest.
fn follower_band(flight: &Flight, coalition: usize, sector: usize, sectors: usize) -> usize {
    (coalition * sectors.max(1) + sector) % bands(flight)
}

/// Altitude above home of follower band `band`, metres.
fn follower_band_alt_m(flight: &Flight, band: usize) -> f64 {
    flight.follower_alt_m + band as f64 * flight.separation_m
}

/// The band a relief waits in over the sector of a member it relieves
/// ([`super::replace::Relief`]), metres above home: two bands above the
/// sector's (two below when there is no room above, one away when there
/// is neither), so that the two circles over one point are two
/// separations apart in height until the member leaves.
pub fn relief_alt_m(flight: &Flight, coalition: usize, sector: usize, sectors: usize) -> f64 {
    let b = bands(flight);
    let band = follower_band(flight, coalition, sector, sectors);
    let away = if band + 2 < b {
        band + 2
    } else if band >= 2 {
        band - 2
    } else if band + 1 < b {
        band + 1
    } else {
        band.saturating_sub(1)
    };
    follower_band_alt_m(flight, away)
}

/// The lowest return band, metres above home: below it a follower returns
/// with RTL.
pub const RETURN_BAND_MIN_M: f64 = 10.0;

/// The return band, metres above home: a separation below the lowest
/// follower band, `None` when that is below [`RETURN_BAND_MIN_M`].
pub fn return_alt_m(flight: &Flight) -> Option<f64> {
    let alt = flight.follower_alt_m - flight.separation_m;
    (alt >= RETURN_BAND_MIN_M).then_some(alt)
}

/// How a drone of `role` that leaves its station in flight goes home: a
/// follower in the return band ([`return_alt_m`]), a leader (or a follower
/// without a return band) with RTL.
pub fn leaving_intent(flight: &Flight, role: Role) -> Intent {
    match (role, return_alt_m(flight)) {
        (Role::Follower(_), Some(alt_m)) => Intent::Return { alt_m },
        _ => Intent::Rtl,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flight() -> Flight {
        Flight::defaults()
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
    fn three_leader_bands_above_the_followers_with_the_defaults() {
        let f = flight();
        assert_eq!(leader_bands(&f), 3);
        let alts: Vec<f64> = (0..5).map(|k| leader_alt_m(&f, Role::Leader(k))).collect();
        assert_eq!(alts, [120.0, 140.0, 160.0, 120.0, 140.0]);
        assert_eq!(top_leader_alt_m(&f, 1), 120.0);
        assert_eq!(top_leader_alt_m(&f, 2), 140.0);
        assert_eq!(top_leader_alt_m(&f, 9), 160.0);
        // Every leader band is a separation above the top follower band.
        let top_follower = follower_alt_m(&f, 0, bands(&f) - 1, bands(&f));
        assert!(alts.iter().all(|a| a - top_follower >= f.separation_m));
    }

    #[test]
    fn leaders_of_a_launch_site_never_share_a_band_up_to_the_band_count() {
        for sep in [5.0, 7.5, 10.0, 15.0, 20.0, 30.0] {
            let f = Flight {
                separation_m: sep,
                ..flight()
            };
            let n = leader_bands(&f);
            assert!(n >= 2, "{sep}");
            let mut alts: Vec<f64> = (0..n).map(|k| leader_band_alt_m(&f, k)).collect();
            alts.sort_by(f64::total_cmp);
            // A separation and the hold margin apart.
            for w in alts.windows(2) {
                assert!(
                    w[1] - w[0] >= sep + crate::model::mission::LEADER_HOLD_MARGIN_M,
                    "separation {sep}: {alts:?}"
                );
            }
            let top = top_leader_alt_m(&f, n);
            assert!(top <= f.leader_alt_m + crate::model::mission::LEADER_BAND_ROOM_M);
        }
    }

    #[test]
    fn followers_return_a_separation_below_the_lowest_band() {
        let f = flight();
        assert_eq!(return_alt_m(&f), Some(25.0));
        assert_eq!(
            leaving_intent(&f, Role::Follower(3)),
            Intent::Return { alt_m: 25.0 }
        );
        assert_eq!(leaving_intent(&f, Role::Leader(0)), Intent::Rtl);
        // Every band a separation above the return band.
        for s in 0..bands(&f) {
            assert!(follower_alt_m(&f, 0, s, bands(&f)) - 25.0 >= f.separation_m);
        }
        // Too low: RTL as before.
        let low = Flight {
            follower_alt_m: 20.0,
            ..flight()
        };
        assert_eq!(return_alt_m(&low), None);
        assert_eq!(leaving_intent(&low, Role::Follower(0)), Intent::Rtl);
        let edge = Flight {
            follower_alt_m: 25.0,
            ..flight()
        };
        assert_eq!(return_alt_m(&edge), Some(RETURN_BAND_MIN_M));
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
