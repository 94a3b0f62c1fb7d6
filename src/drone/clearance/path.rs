//! The reservation an intent needs: where the vehicle flies from where it
//! rests until it rests again, as each family flies the intent
//! (`crate::autopilot`'s plans and the emulator that mirrors ArduPilot and
//! PX4).
//!
//! - Multicopters (ArduCopter, PX4): a takeoff climbs straight up; a
//!   go-to flies over the segment to its target while its height goes
//!   from the start's to the target's; an orbit is the disc of its
//!   circle; a return comes down (or climbs) to its height where it is,
//!   flies home at it and lands; RTL returns at the higher of the current
//!   height and the family's RTL altitude (ArduCopter's `RTL_ALT` 15 m,
//!   PX4's `RTL_RETURN_ALT` 60 m, both defaults) and lands; a landing
//!   comes straight down.
//! - Planes (ArduPlane): a takeoff is the disc of its climb-out
//!   (`TKOFF_DIST` ahead and a loiter around it) from the ground to its
//!   band; a go-to or a loiter flies to the centre and circles it; RTL and
//!   a return fly home in the band and loiter there (`RTL_ALTITUDE` -1).
//!   A plane flies its circles wider than asked (the L1 controller and
//!   the altitude's EAS2TAS², docs/autopilot.md), so its discs are
//!   [`PLANE_RADIUS_FACTOR`] times the radius with [`PLANE_SLACK_M`]
//!   beyond.

use super::shape::{Point, Reservation};
use crate::autopilot::{Family, Intent};
use crate::drone::launch::PLANE_CLIMB_OUT_M;
use crate::model::{GeoOrigin, Vec2};

/// How far a multicopter strays from its track horizontally, metres:
/// turning onto a new track under its acceleration limit (5 m/s at
/// 2.5 m/s² is 5 m) and the orbit flown a few metres off its radius.
pub const COPTER_SLACK_M: f64 = 5.0;

/// How far a plane strays from its track horizontally, metres: a turn at
/// cruise speed.
pub const PLANE_SLACK_M: f64 = 60.0;

/// How much wider than asked a plane flies its circles (92 to 110 m for
/// 80 m on ArduPlane SITL, PROTOCOL.md).
pub const PLANE_RADIUS_FACTOR: f64 = 1.4;

/// How far a plane strays from its band vertically, metres: half the
/// leaders' hold margin (`crate::model::mission::LEADER_HOLD_MARGIN_M`).
pub const PLANE_HOLD_M: f64 = crate::model::mission::LEADER_HOLD_MARGIN_M / 2.0;

/// ArduCopter's RTL altitude by default (`RTL_ALT` 1500 cm), metres.
pub const ARDUCOPTER_RTL_ALT_M: f64 = 15.0;

/// PX4's RTL return altitude by default (`RTL_RETURN_ALT`), metres.
pub const PX4_RTL_ALT_M: f64 = 60.0;

/// How far a multicopter moves while a cleared intent reaches its
/// autopilot and takes hold, metres: two seconds at an orbit's 5 m/s.
pub const COPTER_LAG_M: f64 = 10.0;

/// The same for a plane: two seconds at 25 m/s.
pub const PLANE_LAG_M: f64 = 50.0;

/// How far a vehicle of `family` strays from its track, and how far it
/// moves while a command takes hold, metres.
pub fn slack_of(family: Family) -> (f64, f64) {
    match family {
        Family::ArduPlane => (PLANE_SLACK_M, PLANE_LAG_M),
        _ => (COPTER_SLACK_M, COPTER_LAG_M),
    }
}

/// Where a vehicle is and what an intent of it needs to be reckoned.
#[derive(Debug, Clone, Copy)]
pub struct Context {
    /// Its autopilot.
    pub family: Family,
    /// Where it starts from, with the slack around it.
    pub from: Point,
    /// Its home, local metres.
    pub home: Vec2,
    /// A plane's loiter radius, metres.
    pub loiter_radius_m: f64,
}

/// The reservation `intent` needs from `ctx`, in `origin`'s frame; `None`
/// when it moves nothing (a landing or return on the ground).
pub fn reservation(
    intent: &Intent,
    ctx: &Context,
    origin: &GeoOrigin,
    airborne: bool,
) -> Option<Reservation> {
    let plane = ctx.family == Family::ArduPlane;
    let (base, _) = slack_of(ctx.family);
    let hold = if plane { PLANE_HOLD_M } else { 0.0 };
    let f = ctx.from;
    let at = |lat: f64, lon: f64| origin.to_local(lat, lon);
    let pt = |xy: Vec2, alt: f64| Point::new(xy, alt).with_slack(base);
    let disc = |r: f64| if plane { r * PLANE_RADIUS_FACTOR } else { r };
    // A circle at `c` of radius `r` flown at `alt` after a transit from
    // `f`: a plane flies the straight line until its circle's reach, so
    // the wide slack begins there.
    let circle = |c: Vec2, alt: f64, r: f64| -> Vec<Point> {
        let end = pt(c, alt).with_slack(base + r);
        let d = (c - f.xy).norm();
        if plane && d > 2.0 * (r + base) {
            let approach = c + (f.xy - c) * ((r + base) / d);
            vec![f, pt(approach, alt), end]
        } else {
            vec![f, end]
        }
    };
    let points: Vec<Point> = match *intent {
        Intent::Takeoff { alt_m } if plane && !airborne => {
            let reach = PLANE_CLIMB_OUT_M + disc(ctx.loiter_radius_m) + base;
            let s = reach.max(f.slack_m);
            vec![
                Point::new(f.xy, 0.0).with_slack(s),
                Point::new(f.xy, alt_m).with_slack(s),
            ]
        }
        Intent::Takeoff { alt_m } => vec![f, pt(f.xy, alt_m)],
        _ if !airborne => return None,
        Intent::GoTo {
            lat, lon, alt_m, ..
        } if plane => circle(at(lat, lon), alt_m, disc(ctx.loiter_radius_m)),
        Intent::GoTo {
            lat, lon, alt_m, ..
        } => vec![f, pt(at(lat, lon), alt_m)],
        Intent::Orbit {
            lat,
            lon,
            alt_m,
            radius_m,
            ..
        }
        | Intent::Loiter {
            lat,
            lon,
            alt_m,
            radius_m,
            ..
        } => circle(at(lat, lon), alt_m, disc(radius_m)),
        Intent::Rtl | Intent::Return { .. } | Intent::Land if plane => {
            circle(ctx.home, f.alt_m, disc(ctx.loiter_radius_m))
        }
        Intent::Return { alt_m } => {
            vec![f, pt(f.xy, alt_m), pt(ctx.home, alt_m), pt(ctx.home, 0.0)]
        }
        Intent::Rtl => {
            let rtl = match ctx.family {
                Family::Px4 => PX4_RTL_ALT_M,
                _ => ARDUCOPTER_RTL_ALT_M,
            };
            let a = f.alt_m.max(rtl);
            vec![f, pt(f.xy, a), pt(ctx.home, a), pt(ctx.home, 0.0)]
        }
        Intent::Land => vec![f, pt(f.xy, 0.0)],
    };
    Some(Reservation::new(&points, hold))
}

/// A multicopter's move flown another way when what another drone holds
/// is in its way, with the go-tos that fly it, in order; `None` for a
/// plane and for other intents.
///
/// - A go-to at another height, `variant_m`: straight up or down where it
///   starts, across at that height, and to the go-to's own height over
///   its target.
/// - A return that first flies `variant_m` towards home in its band (out
///   of a sector whose relief orbits under it), then comes down and
///   returns as asked.
pub fn detour(
    intent: &Intent,
    ctx: &Context,
    origin: &GeoOrigin,
    variant_m: f64,
) -> Option<(Reservation, Vec<Intent>)> {
    if ctx.family == Family::ArduPlane {
        return None;
    }
    let (base, _) = slack_of(ctx.family);
    let f = ctx.from;
    let pt = |xy: Vec2, alt: f64| Point::new(xy, alt).with_slack(base);
    match *intent {
        Intent::GoTo {
            lat,
            lon,
            alt_m: to_alt,
            speed_mps,
        } => {
            let alt_m = variant_m;
            let to = origin.to_local(lat, lon);
            let r = Reservation::new(&[f, pt(f.xy, alt_m), pt(to, alt_m), pt(to, to_alt)], 0.0);
            let (flat, flon) = origin.to_wgs84(f.xy);
            let go = |lat: f64, lon: f64, alt_m: f64| Intent::GoTo {
                lat,
                lon,
                alt_m,
                speed_mps,
            };
            Some((r, vec![go(flat, flon, alt_m), go(lat, lon, alt_m), *intent]))
        }
        Intent::Return { alt_m } => {
            let to_home = ctx.home - f.xy;
            let d = to_home.norm();
            if d <= variant_m {
                return None;
            }
            let out = f.xy + to_home * (variant_m / d);
            let r = Reservation::new(
                &[
                    f,
                    pt(out, f.alt_m),
                    pt(out, alt_m),
                    pt(ctx.home, alt_m),
                    pt(ctx.home, 0.0),
                ],
                0.0,
            );
            let (lat, lon) = origin.to_wgs84(out);
            let go = Intent::GoTo {
                lat,
                lon,
                alt_m: f.alt_m,
                speed_mps: crate::autopilot::intent::DEFAULT_LOITER_SPEED_MPS,
            };
            Some((r, vec![go, *intent]))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn origin() -> GeoOrigin {
        GeoOrigin {
            lat: 48.6,
            lon: -118.2,
            alt_m: 0.0,
        }
    }

    fn ctx(family: Family, from: Point) -> Context {
        Context {
            family,
            from: from.with_slack(slack_of(family).0),
            home: from.xy,
            loiter_radius_m: 80.0,
        }
    }

    #[test]
    fn a_copter_takeoff_is_its_column_and_a_return_comes_down_first() {
        let o = origin();
        let c = ctx(Family::ArduCopter, Point::new(Vec2::zeros(), 0.0));
        let r = reservation(&Intent::Takeoff { alt_m: 40.0 }, &c, &o, false).unwrap();
        assert_eq!(r.points().len(), 2);
        assert_eq!(r.points()[1].alt_m, 40.0);
        assert_eq!(r.points()[1].slack_m, COPTER_SLACK_M);
        // On the ground, a return moves nothing.
        assert!(reservation(&Intent::Return { alt_m: 25.0 }, &c, &o, false).is_none());
        let mut c = c;
        c.from = Point::new(Vec2::new(900.0, 0.0), 55.0).with_slack(COPTER_SLACK_M);
        c.home = Vec2::zeros();
        let r = reservation(&Intent::Return { alt_m: 25.0 }, &c, &o, true).unwrap();
        let alts: Vec<f64> = r.points().iter().map(|p| p.alt_m).collect();
        assert_eq!(alts, [55.0, 25.0, 25.0, 0.0]);
    }

    #[test]
    fn an_orbit_reserves_its_disc_and_a_plane_its_climb_out_and_its_circle() {
        let o = origin();
        let c = ctx(Family::Px4, Point::new(Vec2::zeros(), 40.0));
        let (lat, lon) = o.to_wgs84(Vec2::new(0.0, 0.0));
        let orbit = Intent::Orbit {
            lat,
            lon,
            alt_m: 40.0,
            radius_m: 30.0,
            speed_mps: 5.0,
            clockwise: true,
        };
        let r = reservation(&orbit, &c, &o, true).unwrap();
        assert_eq!(r.points().last().unwrap().slack_m, 30.0 + COPTER_SLACK_M);
        let p = ctx(Family::ArduPlane, Point::new(Vec2::zeros(), 0.0));
        let r = reservation(&Intent::Takeoff { alt_m: 120.0 }, &p, &o, false).unwrap();
        assert!(r.points()[0].slack_m > PLANE_CLIMB_OUT_M + 80.0);
        assert_eq!(r.hold_m, PLANE_HOLD_M);
        // A loiter 5 km away: the line at the plane's slack, the circle
        // at its reach.
        let (lat, lon) = o.to_wgs84(Vec2::new(5000.0, 0.0));
        let mut p = p;
        p.from = Point::new(Vec2::zeros(), 120.0).with_slack(PLANE_SLACK_M);
        let loiter = Intent::Loiter {
            lat,
            lon,
            alt_m: 120.0,
            radius_m: 80.0,
            clockwise: true,
        };
        let r = reservation(&loiter, &p, &o, true).unwrap();
        let slacks: Vec<f64> = r.points().iter().map(|q| q.slack_m).collect();
        assert_eq!(
            slacks,
            [PLANE_SLACK_M, PLANE_SLACK_M, PLANE_SLACK_M + 112.0]
        );
    }
}
