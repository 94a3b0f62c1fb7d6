//! Separation between airborne vehicles: the closest 3-D approach of any
//! two of them over a flight, and the pairs that came closer than the
//! fleet's minimum (`fleet.separation_m`), from the positions the vehicles
//! report themselves (GLOBAL_POSITION_INT: latitude, longitude, altitude
//! above mean sea level, altitude above home).
//!
//! Each vehicle's track is its reports joined by straight lines (over gaps
//! of at most [`STALE_S`]); at every report of any vehicle, the other
//! airborne vehicles' tracks are interpolated to that instant, so every pair
//! is compared at each of both vehicles' report times, whatever the order
//! the reports arrive in (a pair's instant is taken when the later of the
//! reports around it arrives). A vehicle is airborne from [`AIRBORNE_M`]
//! above its home.

use std::collections::BTreeMap;

use serde::Serialize;

use super::GeoOrigin;

/// Height above home from which a vehicle counts as airborne, metres.
pub const AIRBORNE_M: f64 = 3.0;

/// A report older than this (seconds) says nothing about where a vehicle is now.
pub const STALE_S: f64 = 1.0;

/// One position report, local east/north/up metres (up above mean sea level).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fix {
    /// Simulated time of the report, seconds.
    pub t: f64,
    /// East, north, up, metres.
    pub p: [f64; 3],
    /// Above [`AIRBORNE_M`] over its home.
    pub airborne: bool,
}

impl Fix {
    /// A GLOBAL_POSITION_INT's fields in their MAVLink units (degE7, mm)
    /// at simulated time `t`, in `origin`'s frame.
    pub fn from_global_position_int(
        origin: &GeoOrigin,
        t: f64,
        lat_e7: i32,
        lon_e7: i32,
        alt_mm: i32,
        relative_alt_mm: i32,
    ) -> Fix {
        let en = origin.to_local(lat_e7 as f64 * 1e-7, lon_e7 as f64 * 1e-7);
        Fix {
            t,
            p: [en.x, en.y, alt_mm as f64 * 1e-3],
            airborne: relative_alt_mm as f64 * 1e-3 > AIRBORNE_M,
        }
    }
}

/// Where a vehicle was at `t`, on the straight line from `a` to `b`
/// (`a.t <= t <= b.t`), if it was airborne and reporting then.
fn between(a: &Fix, b: &Fix, t: f64) -> Option<[f64; 3]> {
    if !(a.airborne && b.airborne) || b.t - a.t > STALE_S || t < a.t || t > b.t {
        return None;
    }
    let w = if b.t > a.t {
        (t - a.t) / (b.t - a.t)
    } else {
        0.0
    };
    Some(std::array::from_fn(|k| a.p[k] + w * (b.p[k] - a.p[k])))
}

/// Two vehicles at their closest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Approach {
    /// System id of one vehicle (the lower).
    pub a: u8,
    /// System id of the other.
    pub b: u8,
    /// Simulated time, seconds.
    pub t_s: f64,
    /// 3-D distance, metres.
    pub distance_m: f64,
}

/// What the report says about separation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeparationReport {
    /// The minimum the fleet keeps, metres (`fleet.separation_m`).
    pub min_m: f64,
    /// The closest approach of any two airborne vehicles, if two ever flew.
    pub closest: Option<Approach>,
    /// Pairs (system ids) that came closer than `min_m`, each with its
    /// closest approach.
    pub pairs_closer: Vec<Approach>,
}

/// The separation watch over one flight.
#[derive(Debug, Clone)]
pub struct Separation {
    /// Each vehicle's last two reports, by system id (sorted).
    last: Vec<(u8, Option<Fix>, Fix)>,
    closer: Closest,
}

/// The approaches found: the closest, and each pair's under the minimum.
#[derive(Debug, Clone)]
struct Closest {
    min_m: f64,
    closest: Option<Approach>,
    pairs: BTreeMap<(u8, u8), Approach>,
}

impl Closest {
    fn record(&mut self, a: u8, b: u8, t: f64, d: f64) {
        let pair = (a.min(b), a.max(b));
        let here = Approach {
            a: pair.0,
            b: pair.1,
            t_s: t,
            distance_m: d,
        };
        if self.closest.is_none_or(|c| d < c.distance_m) {
            self.closest = Some(here);
        }
        if d < self.min_m {
            let e = self.pairs.entry(pair).or_insert(here);
            if d < e.distance_m {
                *e = here;
            }
        }
    }
}

impl Separation {
    /// A watch that counts pairs closer than `min_m` metres.
    pub fn new(min_m: f64) -> Separation {
        Separation {
            last: Vec::new(),
            closer: Closest {
                min_m,
                closest: None,
                pairs: BTreeMap::new(),
            },
        }
    }

    /// Vehicle `sysid` reported `fix` (each vehicle's reports in time order).
    pub fn observe(&mut self, sysid: u8, fix: Fix) {
        let prev = match self.last.binary_search_by_key(&sysid, |e| e.0) {
            Ok(k) => {
                let e = &mut self.last[k];
                let prev = e.2;
                (e.1, e.2) = (Some(prev), fix);
                Some(prev)
            }
            Err(k) => {
                self.last.insert(k, (sysid, None, fix));
                None
            }
        };
        for &(other, gp, g) in &self.last {
            if other == sysid {
                continue;
            }
            // The other's latest report lies on this vehicle's new segment.
            if let Some(p) = prev.filter(|p| g.t > p.t && g.airborne) {
                if let Some(q) = between(&p, &fix, g.t) {
                    self.closer.record(sysid, other, g.t, dist(&q, &g.p));
                }
            }
            // This report lies on the other's latest segment (reports of
            // different vehicles arriving out of time order).
            if let Some(gp) = gp.filter(|gp| fix.t > gp.t && fix.t < g.t && fix.airborne) {
                if let Some(q) = between(&gp, &g, fix.t) {
                    self.closer.record(sysid, other, fix.t, dist(&q, &fix.p));
                }
            }
        }
    }

    /// What was seen so far.
    pub fn report(&self) -> SeparationReport {
        SeparationReport {
            min_m: self.closer.min_m,
            closest: self.closer.closest,
            pairs_closer: self.closer.pairs.values().copied().collect(),
        }
    }
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix(t: f64, p: [f64; 3]) -> Fix {
        Fix {
            t,
            p,
            airborne: true,
        }
    }

    /// Two vehicles crossing at right angles, 10 m apart in height, each
    /// reporting at 2 Hz at different instants.
    #[test]
    fn crossing_tracks_give_the_height_difference_at_the_crossing() {
        let mut s = Separation::new(15.0);
        for k in 0..40 {
            let t = k as f64 * 0.5;
            // 1 flies east at 5 m/s through (0, 0) at t = 10 s, at 40 m.
            s.observe(1, fix(t, [5.0 * (t - 10.0), 0.0, 40.0]));
            // 2 flies north at 5 m/s through (0, 0) at t = 10.2 s, at 50 m.
            let t2 = t + 0.2;
            s.observe(2, fix(t2, [0.0, 5.0 * (t2 - 10.2), 50.0]));
        }
        let r = s.report();
        let c = r.closest.unwrap();
        assert_eq!((c.a, c.b), (1, 2));
        // Horizontally they pass 0.71 m apart at t = 10.1 s; compared at
        // the reports (t = 10.0 s and 10.2 s) they are sqrt(101) m apart.
        assert!((c.distance_m - 101f64.sqrt()).abs() < 1e-9, "{c:?}");
        assert!(c.t_s == 10.0 || c.t_s == 10.2, "{c:?}");
        assert_eq!(r.pairs_closer.len(), 1);
        assert_eq!(r.pairs_closer[0], c);
    }

    /// The order reports arrive in does not matter.
    #[test]
    fn the_same_tracks_in_another_order_give_the_same_approach() {
        let mut a = Separation::new(15.0);
        let mut b = Separation::new(15.0);
        let one = |t: f64| fix(t, [5.0 * (t - 10.0), 0.0, 40.0]);
        let two = |t: f64| fix(t, [0.0, 5.0 * (t - 10.2), 47.0]);
        for k in 0..40 {
            let t = k as f64 * 0.5;
            a.observe(1, one(t));
            a.observe(2, two(t + 0.2));
        }
        for k in 0..40 {
            let t = k as f64 * 0.5;
            b.observe(2, two(t - 0.3));
            b.observe(1, one(t));
        }
        let (ca, cb) = (a.report().closest.unwrap(), b.report().closest.unwrap());
        assert!(
            (ca.distance_m - cb.distance_m).abs() < 0.05,
            "{ca:?} {cb:?}"
        );
    }

    #[test]
    fn vehicles_on_the_ground_or_silent_do_not_count() {
        let mut s = Separation::new(15.0);
        let ground = |t| Fix {
            airborne: false,
            ..fix(t, [0.0, 0.0, 0.0])
        };
        s.observe(1, ground(0.0));
        s.observe(1, ground(0.5));
        s.observe(2, fix(0.1, [1.0, 0.0, 0.0]));
        s.observe(2, fix(0.6, [1.0, 0.0, 0.0]));
        assert_eq!(s.report().closest, None);
        // 3 reported at 2 s, then nothing until 5 s: a gap says nothing.
        s.observe(3, fix(2.0, [0.0, 2.0, 0.0]));
        s.observe(3, fix(5.0, [0.0, 2.0, 0.0]));
        assert_eq!(s.report().closest, None);
        // 2's segment 0.6..5.2 is longer than STALE_S; 2's next one,
        // 5.2..5.4, holds 3's report at 5.3 s (which arrives after it).
        s.observe(2, fix(5.2, [1.0, 0.0, 0.0]));
        s.observe(2, fix(5.4, [1.0, 0.0, 0.0]));
        s.observe(3, fix(5.3, [0.0, 2.0, 0.0]));
        let c = s.report().closest.unwrap();
        assert_eq!((c.a, c.b), (2, 3));
        assert!((c.distance_m - 5f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn mavlink_units_become_metres_east_north_up() {
        let o = GeoOrigin {
            lat: 35.0,
            lon: -111.0,
            alt_m: 2100.0,
        };
        let f =
            Fix::from_global_position_int(&o, 1.0, 350_000_000, -1_110_000_000, 2_140_000, 40_000);
        assert!(f.p[0].abs() < 1e-6 && f.p[1].abs() < 1e-6);
        assert_eq!(f.p[2], 2140.0);
        assert!(f.airborne);
    }
}
