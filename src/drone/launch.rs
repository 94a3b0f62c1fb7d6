//! The launch hold: a drone arms and climbs only while no other drone is
//! in the air space its climb goes through, as a crew launching from one
//! site waits for the circuit to clear.
//!
//! A launch from the ground is now the clearance's
//! ([`super::clearance`]: it is cleared only once its column and transit
//! are clear of every other drone's reservation); the companion applies
//! this hold only to a climb asked for again in the air, after an
//! autopilot reset, which the adapter plans from where the vehicle is,
//! outside the climb it was cleared for (`crate::onboard`).
//!
//! The bands ([`super::layers`]) and the transit band ([`super::transit`])
//! keep drones apart once each is in its band, but a climb goes through
//! every band below its own: the fault campaigns found a follower climbing
//! beside another whose home the seed put 13.4 m away, the two of them
//! taking off together (Fig. 3 seed 749: 11.8 m), and a leader whose
//! autopilot rebooted at its launch climbing out a few seconds after
//! another, their takeoff circles crossing at one height (Fig. 4 seed 321:
//! 7.7 m). Every drone reports its position, phase and sector point in its
//! FW_STATUS once a second; a drone about to launch reads them, with no
//! message of its own:
//!
//! - Its climb space: a column over its home for a multicopter, for a
//!   plane the disc its takeoff flies (ArduPlane's TAKEOFF mode climbs
//!   out towards a loiter point `TKOFF_DIST`, 200 m by default, ahead and
//!   circles it: [`PLANE_CLIMB_OUT_M`] plus its loiter radius), from the
//!   ground to its band plus a separation.
//! - It holds while a drone heard in the last [`HEARD_STALE_S`] is
//!   airborne (above [`AIRBORNE_M`]), below the top of that space and
//!   within `separation_m + TRANSIT_MARGIN_M + DRIFT_M` of it, or in
//!   transit on a track to its sector point that comes that close within
//!   [`APPROACH_M`], or returning home within [`RETURN_APPROACH_M`]
//!   beyond that distance; or while a drone of a lower system id is about to
//!   launch (in transit, on the ground) within `separation_m +
//!   TRANSIT_MARGIN_M` of its home: of two launching side by side, the
//!   lower goes first.
//! - Orbiting followers and loitering leaders do not hold a launch: they
//!   stay on their circles, so waiting for them would last the mission
//!   (the transit band keeps a track clear of them, not a climb).
//!
//! The hold is the autopilot adapter's arming step (it waits before it
//! arms), so the takeoff deadline counts it: a launch space busy for the
//! whole deadline makes the drone report FAILED, and its leader recruits
//! another.

use std::collections::BTreeMap;

use super::transit::{to_segment, TRANSIT_MARGIN_M};
use super::{Flight, Phase, Role};
use crate::coalition::protocol::{Addr, Time};
use crate::model::separation::AIRBORNE_M;
use crate::model::Vec2;

/// A status older than this says nothing about where a drone is, seconds
/// (statuses come once a second; a loss burst lets one in several through,
/// and a hold that ended with every lost status would be no hold).
pub const HEARD_STALE_S: f64 = 10.0;

/// How far a heard drone may have moved since its status and while the
/// launch gets under way (arming, the takeoff command), metres: two
/// seconds at a plane's 20 m/s.
pub const DRIFT_M: f64 = 40.0;

/// How far along its track a drone in transit counts as coming, metres: a
/// climb to the top band (100 m at 2.5 m/s) and more at a plane's cruise.
pub const APPROACH_M: f64 = 1000.0;

/// How far beyond the climb space a drone coming home holds a launch,
/// metres: half a minute at a multicopter's return speed. Its home is
/// usually a pad of the same launch site, and its descent and landing
/// beside a climb would pass closer than a separation.
pub const RETURN_APPROACH_M: f64 = 300.0;

/// How far ahead of its start a plane's takeoff climbs out to its loiter
/// point, metres (ArduPlane's `TKOFF_DIST` default).
pub const PLANE_CLIMB_OUT_M: f64 = 200.0;

/// What a drone last heard from another.
#[derive(Debug, Clone, Copy)]
struct Seen {
    pos: Vec2,
    alt_m: f64,
    phase: Phase,
    station: Option<Vec2>,
    at: Time,
}

/// The last status heard from each other drone that reported a position.
#[derive(Debug, Clone, Default)]
pub struct Heard {
    seen: BTreeMap<Addr, Seen>,
}

/// A drone's launch: where, how high, and who.
#[derive(Debug, Clone, Copy)]
pub struct Launch {
    /// The launching drone.
    pub me: Addr,
    /// Its position on the ground, local metres.
    pub home: Vec2,
    /// The band it climbs to, metres above home.
    pub top_m: f64,
    /// The radius of its climb space around its home, metres.
    pub reach_m: f64,
}

impl Launch {
    /// The launch of a drone of `role` from `home` to `top_m` (see the
    /// module for the climb space).
    pub fn new(me: Addr, role: Role, flight: &Flight, home: Vec2, top_m: f64) -> Launch {
        let reach_m = match role {
            Role::Leader(_) => PLANE_CLIMB_OUT_M + flight.leader_loiter_radius_m,
            Role::Follower(_) => 0.0,
        };
        Launch {
            me,
            home,
            top_m,
            reach_m,
        }
    }
}

impl Heard {
    /// `from` reported being at `pos` (local metres), `alt_m` above its
    /// home, in `phase`, bound for `station` if any, at `now`.
    pub fn heard(
        &mut self,
        from: Addr,
        pos: Vec2,
        alt_m: f64,
        phase: Phase,
        station: Option<Vec2>,
        now: Time,
    ) {
        self.seen.insert(
            from,
            Seen {
                pos,
                alt_m,
                phase,
                station,
                at: now,
            },
        );
    }

    /// A drone other than `me` heard at `now` within `within_m` of
    /// `centre` and `half_m` of `alt_m` above home, if any: a member
    /// leaving the circle of a sector whose band a relief would take
    /// ([`super::Drone::band_taken`]).
    pub fn in_band_near(
        &self,
        me: Addr,
        centre: Vec2,
        within_m: f64,
        alt_m: f64,
        half_m: f64,
        now: Time,
    ) -> Option<Addr> {
        self.seen
            .iter()
            .filter(|(&who, s)| who != me && now.secs() - s.at.secs() <= HEARD_STALE_S)
            .find(|(_, s)| {
                s.phase != Phase::Landed
                    && (s.pos - centre).norm() < within_m
                    && (s.alt_m - alt_m).abs() < half_m
            })
            .map(|(&who, _)| who)
    }

    /// The drone that holds `launch` at `now`, if any (the module's rule).
    pub fn holder(&self, launch: &Launch, flight: &Flight, now: Time) -> Option<Addr> {
        let keep = flight.separation_m + TRANSIT_MARGIN_M;
        let near = launch.reach_m + keep + DRIFT_M;
        let top = launch.top_m + flight.separation_m;
        self.seen
            .iter()
            .filter(|(&who, s)| who != launch.me && now.secs() - s.at.secs() <= HEARD_STALE_S)
            .find(|(&who, s)| {
                let d = (s.pos - launch.home).norm();
                if s.alt_m <= AIRBORNE_M {
                    return s.phase == Phase::Transit && who < launch.me && d < keep;
                }
                if s.alt_m >= top || matches!(s.phase, Phase::Orbiting | Phase::Loitering) {
                    return false;
                }
                if d < near || (s.phase == Phase::Returning && d < near + RETURN_APPROACH_M) {
                    return true;
                }
                match (s.phase, s.station) {
                    (Phase::Transit, Some(to)) => {
                        let (across, along) = to_segment(launch.home, s.pos, to);
                        across < near && along < APPROACH_M
                    }
                    _ => false,
                }
            })
            .map(|(&who, _)| who)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flight() -> Flight {
        Flight::defaults()
    }

    fn follower(j: u16, home: Vec2, top_m: f64) -> Launch {
        Launch::new(
            Addr::Follower(j),
            Role::Follower(j as usize),
            &flight(),
            home,
            top_m,
        )
    }

    #[test]
    fn of_two_followers_launching_side_by_side_the_lower_goes_first() {
        let f = flight();
        let t = Time::from_secs(10.0);
        let mut a = Heard::default();
        let mut b = Heard::default();
        // Fig. 3 seed 749: homes 13.4 m apart, both in transit on the ground.
        let home4 = Vec2::new(6002.4, 6338.6);
        let home7 = Vec2::new(6002.4, 6352.0);
        a.heard(Addr::Follower(7), home7, 0.0, Phase::Transit, None, t);
        b.heard(Addr::Follower(4), home4, 0.0, Phase::Transit, None, t);
        assert_eq!(a.holder(&follower(4, home4, 55.0), &f, t), None);
        assert_eq!(
            b.holder(&follower(7, home7, 70.0), &f, t),
            Some(Addr::Follower(4))
        );
        // Follower 4 climbs: 7 waits until it is above 70 + 15 m or away.
        let t = Time::from_secs(30.0);
        b.heard(Addr::Follower(4), home4, 50.0, Phase::Transit, None, t);
        assert_eq!(
            b.holder(&follower(7, home7, 70.0), &f, t),
            Some(Addr::Follower(4))
        );
        let t = Time::from_secs(40.0);
        b.heard(
            Addr::Follower(4),
            home4 + Vec2::new(70.0, 0.0),
            55.0,
            Phase::Transit,
            None,
            t,
        );
        assert_eq!(b.holder(&follower(7, home7, 70.0), &f, t), None);
        // A status older than ten seconds holds nothing.
        b.heard(Addr::Follower(4), home4, 30.0, Phase::Transit, None, t);
        assert!(b.holder(&follower(7, home7, 70.0), &f, t).is_some());
        let later = Time::from_secs(50.5);
        assert_eq!(b.holder(&follower(7, home7, 70.0), &f, later), None);
    }

    #[test]
    fn a_transit_coming_over_holds_a_climb_below_it_but_not_above_it() {
        let f = flight();
        let t = Time::from_secs(100.0);
        let home = Vec2::new(0.0, 0.0);
        let mut h = Heard::default();
        // 500 m west, flying east over the home at 55 m.
        h.heard(
            Addr::Follower(9),
            Vec2::new(-500.0, 10.0),
            55.0,
            Phase::Transit,
            Some(Vec2::new(800.0, 10.0)),
            t,
        );
        assert_eq!(
            h.holder(&follower(2, home, 55.0), &f, t),
            Some(Addr::Follower(9))
        );
        // A climb to 85 m goes through 55 m: held too; one to 40 m stays a
        // separation below it, and one from a home 110 m off the track is
        // clear of it.
        assert!(h.holder(&follower(2, home, 85.0), &f, t).is_some());
        assert_eq!(h.holder(&follower(2, home, 40.0), &f, t), None);
        assert_eq!(
            h.holder(&follower(2, Vec2::new(0.0, 110.0), 55.0), &f, t),
            None
        );
        // Flying away, past the home: no hold.
        h.heard(
            Addr::Follower(9),
            Vec2::new(100.0, 10.0),
            55.0,
            Phase::Transit,
            Some(Vec2::new(800.0, 10.0)),
            t,
        );
        assert_eq!(h.holder(&follower(2, home, 55.0), &f, t), None);
        // Orbiting over the home: no hold (it would last the mission).
        h.heard(
            Addr::Follower(9),
            Vec2::new(0.0, 30.0),
            55.0,
            Phase::Orbiting,
            Some(Vec2::new(0.0, 0.0)),
            t,
        );
        assert_eq!(h.holder(&follower(2, home, 55.0), &f, t), None);
    }

    #[test]
    fn a_leader_holds_while_another_climbs_in_its_takeoff_circle() {
        let f = flight();
        let t = Time::from_secs(50.0);
        let mut h = Heard::default();
        // Fig. 4 seed 321: leader 2 at 40 m, 140 m north of leader 0's home.
        h.heard(
            Addr::Leader(2),
            Vec2::new(44.0, 130.0),
            40.0,
            Phase::Transit,
            None,
            t,
        );
        let l0 = Launch::new(Addr::Leader(0), Role::Leader(0), &f, Vec2::zeros(), 120.0);
        assert_eq!(h.holder(&l0, &f, t), Some(Addr::Leader(2)));
        // Above 120 + 15 m it no longer holds leader 0 back.
        h.heard(
            Addr::Leader(2),
            Vec2::new(44.0, 130.0),
            136.0,
            Phase::Transit,
            None,
            t,
        );
        assert_eq!(h.holder(&l0, &f, t), None);
    }
}
