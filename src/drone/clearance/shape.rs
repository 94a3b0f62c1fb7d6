//! The air space a drone reserves: a chain of points, each leg between two
//! of them a horizontal segment flown at any height within the interval
//! of its ends' heights, with a horizontal slack (at each point; a leg has
//! the larger of its ends') and a vertical one for how far the vehicle
//! may stray from it.
//!
//! A leg is a horizontal segment with a height *interval*, not a 3-D line,
//! because multicopters (ArduCopter's position controller, PX4's, the
//! emulator's) change height and position under separate limits: between
//! two points at different heights the vehicle flies over the segment
//! between them at heights between theirs, on a curve that depends on its
//! climb rate and speed. The interval holds every such curve.
//!
//! Two reservations conflict when some leg of one and some leg of the
//! other come within `separation + slack_a + slack_b` horizontally while
//! their height intervals come within `separation + hold_a + hold_b`: two
//! vehicles inside reservations that do not conflict are a separation
//! apart in 3-D (they are apart horizontally, or apart vertically).

use crate::model::Vec2;

/// Legs a reservation holds at most (a return: down, across, down, and
/// a spare).
pub const MAX_LEGS: usize = 4;

/// One point of a reservation's chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// East/north, metres in the instance's local frame.
    pub xy: Vec2,
    /// Metres above home.
    pub alt_m: f64,
    /// How far the vehicle may stray horizontally around it, metres.
    pub slack_m: f64,
}

impl Point {
    /// The point at `xy`, `alt_m` above home, with no slack.
    pub fn new(xy: Vec2, alt_m: f64) -> Point {
        Point {
            xy,
            alt_m,
            slack_m: 0.0,
        }
    }

    /// The same point with `slack_m` around it.
    pub fn with_slack(self, slack_m: f64) -> Point {
        Point {
            slack_m: slack_m.max(0.0),
            ..self
        }
    }
}

/// The air space a vehicle may be in while it flies what it was cleared
/// for, to the end of it (the hover, orbit or landing it ends in).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reservation {
    /// The chain: `points[0]` to `points[n - 1]`; one point is a hover.
    points: [Point; MAX_LEGS + 1],
    n: usize,
    /// How far the vehicle may stray vertically from a leg's heights, metres.
    pub hold_m: f64,
}

impl Reservation {
    /// The chain through `points` (at least one, at most
    /// [`MAX_LEGS`] + 1: the rest is dropped), held within `hold_m`.
    pub fn new(points: &[Point], hold_m: f64) -> Reservation {
        let mut r = Reservation {
            points: [Point::new(Vec2::zeros(), 0.0); MAX_LEGS + 1],
            n: points.len().clamp(1, MAX_LEGS + 1),
            hold_m: hold_m.max(0.0),
        };
        for (i, p) in points.iter().take(r.n).enumerate() {
            r.points[i] = *p;
        }
        r
    }

    /// The chain's points.
    pub fn points(&self) -> &[Point] {
        &self.points[..self.n]
    }

    /// The same chain with `more_m` more slack at every point.
    pub fn widened(&self, more_m: f64) -> Reservation {
        let mut r = *self;
        for p in &mut r.points[..r.n] {
            p.slack_m += more_m.max(0.0);
        }
        r
    }

    /// The legs: each pair of consecutive points (a hover is one leg from
    /// its point to itself).
    fn legs(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let pts = self.points();
        let pairs = pts.len().saturating_sub(1).max(1);
        (0..pairs).map(move |i| (pts[i], pts[(i + 1).min(pts.len() - 1)]))
    }

    /// The reservation less what a vehicle at `p` has flown of it: the
    /// start moves to the point of the first leg nearest the vehicle
    /// (its height kept within the leg's), and a leg whose end the
    /// vehicle is within `done_m` of (in both directions) drops out
    /// while another follows. Every leg left lies on a leg of the old,
    /// with no more slack, so a clearance given against the old holds.
    pub fn flown_to(&self, p: Point, done_m: f64) -> Reservation {
        let mut r = *self;
        while r.n > 1 {
            let (a, b) = (r.points[0], r.points[1]);
            let near =
                |q: Point| (p.xy - q.xy).norm() < done_m && (p.alt_m - q.alt_m).abs() < done_m;
            if near(b) {
                r.points.copy_within(1..r.n, 0);
                r.n -= 1;
                continue;
            }
            let ab = b.xy - a.xy;
            let len2 = ab.norm_squared();
            let t = if len2 > 0.0 {
                ((p.xy - a.xy).dot(&ab) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (lo, hi) = (a.alt_m.min(b.alt_m), a.alt_m.max(b.alt_m));
            r.points[0] = Point {
                xy: a.xy + ab * t,
                alt_m: p.alt_m.clamp(lo, hi),
                slack_m: a.slack_m,
            };
            break;
        }
        r
    }

    /// True when a vehicle in `self` and one in `other` could come closer
    /// than `separation_m` (see the module).
    pub fn conflicts(&self, other: &Reservation, separation_m: f64) -> bool {
        let up = separation_m + self.hold_m + other.hold_m;
        self.legs().any(|(a0, a1)| {
            other.legs().any(|(b0, b1)| {
                let across = separation_m + a0.slack_m.max(a1.slack_m) + b0.slack_m.max(b1.slack_m);
                interval_gap(a0.alt_m, a1.alt_m, b0.alt_m, b1.alt_m) < up
                    && segment_distance(a0.xy, a1.xy, b0.xy, b1.xy) < across
            })
        })
    }
}

/// The gap between the height intervals spanned by `a0..a1` and
/// `b0..b1`, metres (0 when they overlap).
fn interval_gap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    let (alo, ahi) = (a0.min(a1), a0.max(a1));
    let (blo, bhi) = (b0.min(b1), b0.max(b1));
    (blo - ahi).max(alo - bhi).max(0.0)
}

/// Distance from `p` to the segment `a`-`b`.
fn point_segment(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return (p - a).norm();
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

/// The closest distance between the segments `a0`-`a1` and `b0`-`b1` in
/// the plane: 0 when they cross, else the least of the four
/// endpoint-to-segment distances.
pub fn segment_distance(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2) -> f64 {
    let cross = |o: Vec2, p: Vec2, q: Vec2| (p - o).perp(&(q - o));
    let d1 = cross(b0, b1, a0);
    let d2 = cross(b0, b1, a1);
    let d3 = cross(a0, a1, b0);
    let d4 = cross(a0, a1, b1);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return 0.0;
    }
    point_segment(a0, b0, b1)
        .min(point_segment(a1, b0, b1))
        .min(point_segment(b0, a0, a1))
        .min(point_segment(b1, a0, a1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64, z: f64) -> Point {
        Point::new(Vec2::new(x, y), z).with_slack(5.0)
    }

    #[test]
    fn segments_that_cross_are_at_zero_and_parallel_ones_at_their_gap() {
        let d = segment_distance(
            Vec2::new(0.0, 0.0),
            Vec2::new(10.0, 0.0),
            Vec2::new(5.0, -5.0),
            Vec2::new(5.0, 5.0),
        );
        assert_eq!(d, 0.0);
        let d = segment_distance(
            Vec2::new(0.0, 0.0),
            Vec2::new(10.0, 0.0),
            Vec2::new(0.0, 7.0),
            Vec2::new(10.0, 7.0),
        );
        assert!((d - 7.0).abs() < 1e-12);
        // A point (a hover) against a segment.
        let d = segment_distance(
            Vec2::new(3.0, 4.0),
            Vec2::new(3.0, 4.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 10.0),
        );
        assert!((d - 3.0).abs() < 1e-12);
    }

    #[test]
    fn two_climbs_from_adjacent_pads_conflict_and_pads_far_apart_do_not() {
        let a = Reservation::new(&[p(0.0, 0.0, 0.0), p(0.0, 0.0, 40.0)], 0.0);
        let near = Reservation::new(&[p(10.0, 0.0, 0.0), p(10.0, 0.0, 55.0)], 0.0);
        let far = Reservation::new(&[p(30.0, 0.0, 0.0), p(30.0, 0.0, 55.0)], 0.0);
        assert!(a.conflicts(&near, 15.0));
        assert!(!a.conflicts(&far, 15.0));
    }

    #[test]
    fn crossing_transits_conflict_only_within_a_separation_in_height() {
        let a = Reservation::new(&[p(-500.0, 0.0, 40.0), p(500.0, 0.0, 40.0)], 0.0);
        let b = |z: f64| Reservation::new(&[p(0.0, -500.0, z), p(0.0, 500.0, z)], 0.0);
        assert!(a.conflicts(&b(40.0), 15.0));
        assert!(a.conflicts(&b(54.0), 15.0));
        // Bands a separation apart are clear of each other.
        assert!(!a.conflicts(&b(55.0), 15.0));
        // A climb through the band is not.
        let climb = Reservation::new(&[p(0.0, 0.0, 0.0), p(0.0, 0.0, 70.0)], 0.0);
        assert!(a.conflicts(&climb, 15.0));
    }

    #[test]
    fn what_is_left_of_a_flight_shrinks_behind_the_vehicle() {
        let r = Reservation::new(
            &[p(0.0, 0.0, 0.0), p(0.0, 0.0, 40.0), p(800.0, 0.0, 40.0)],
            0.0,
        );
        // Climbing: the climb below it is flown.
        let climbing = r.flown_to(p(0.0, 0.0, 20.0), 3.0);
        assert_eq!(climbing.points().len(), 3);
        assert_eq!(climbing.points()[0].alt_m, 20.0);
        // At the top of the climb: the transit is left, and a climb from
        // a pad beside the first is clear of it once it is below it.
        let left = r.flown_to(p(0.5, 0.0, 39.0), 3.0);
        assert_eq!(left.points().len(), 2);
        let pad = Reservation::new(&[p(10.0, 0.0, 0.0), p(10.0, 0.0, 24.0)], 0.0);
        assert!(r.conflicts(&pad, 15.0));
        assert!(!left.conflicts(&pad, 15.0));
        // Half-way: the start follows the vehicle, off the track or not.
        let half = left.flown_to(p(400.0, 3.0, 40.0), 3.0);
        assert_eq!(half.points()[0].xy, Vec2::new(400.0, 0.0));
        assert!(!half.conflicts(&Reservation::new(&[p(0.0, 0.0, 40.0)], 0.0), 15.0));
        // Arrived: the hover at its end is left.
        let end = left.flown_to(p(800.0, 0.0, 40.0), 3.0);
        assert_eq!(end.points(), &[p(800.0, 0.0, 40.0)]);
    }
}
