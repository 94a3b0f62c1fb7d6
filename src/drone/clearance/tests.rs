//! Two and more drones exchanging their statuses: what they hold never
//! conflicts.

use super::path::{self, Context};
use super::*;
use crate::autopilot::Family;
use crate::model::{GeoOrigin, Vec2};

const SEP: f64 = 15.0;

struct Sim {
    origin: GeoOrigin,
    drones: Vec<(u8, Clearance, Point, Vec2)>,
}

impl Sim {
    /// Drones on pads `homes` (system ids from 11).
    fn new(homes: &[Vec2]) -> Sim {
        Sim {
            origin: GeoOrigin {
                lat: 48.6,
                lon: -118.2,
                alt_m: 0.0,
            },
            drones: homes
                .iter()
                .enumerate()
                .map(|(i, h)| {
                    let id = 11 + i as u8;
                    (id, Clearance::new(id, SEP), Point::new(*h, 0.0), *h)
                })
                .collect(),
        }
    }

    /// Every drone hears every other at `now`.
    fn exchange(&mut self, now: f64) {
        let said: Vec<_> = self
            .drones
            .iter()
            .map(|(id, c, p, _)| (*id, *p, c.held().copied(), c.pending().copied()))
            .collect();
        for (_, c, _, _) in &mut self.drones {
            for &(id, p, held, pending) in &said {
                c.heard(id, Some(p), p.alt_m > 3.0, held, pending, false, now);
            }
        }
    }

    /// Poll every drone at `now`: the intents cleared, by index.
    fn poll(&mut self, now: f64) -> Vec<(usize, Intent)> {
        let origin = self.origin;
        let mut out = Vec::new();
        for (i, (_, c, p, home)) in self.drones.iter_mut().enumerate() {
            let (at, home) = (*p, *home);
            let airborne = at.alt_m > 3.0;
            let slack = path::slack_of(Family::ArduCopter);
            let ctx = |from| Context {
                family: Family::ArduCopter,
                from,
                home,
                loiter_radius_m: 80.0,
            };
            if let Some(intent) = c.poll(
                now,
                at,
                airborne,
                slack,
                |intent, from| path::reservation(intent, &ctx(from), &origin, airborne),
                |intent, from, alt| path::detour(intent, &ctx(from), &origin, alt),
            ) {
                out.push((i, intent));
            }
        }
        out
    }

    fn assert_apart(&self) {
        for (a, (ia, ca, ..)) in self.drones.iter().enumerate() {
            for (ib, cb, ..) in &self.drones[a + 1..] {
                if let (Some(x), Some(y)) = (ca.held(), cb.held()) {
                    assert!(!x.conflicts(y, SEP), "{ia} and {ib} hold {x:?} and {y:?}");
                }
            }
        }
    }
}

#[test]
fn two_observers_from_adjacent_pads_to_opposite_sides_never_hold_crossing_air_space() {
    // Katy Creek's systems 11 and 12: pads 25 m apart east-west, one bound
    // 2 km east, the other 2 km west, both in the 40 m band.
    let mut sim = Sim::new(&[Vec2::new(0.0, 0.0), Vec2::new(20.0, 0.0)]);
    let o = sim.origin;
    let up = Intent::Takeoff { alt_m: 40.0 };
    let to = |x: f64| {
        let (lat, lon) = o.to_wgs84(Vec2::new(x, 0.0));
        Intent::GoTo {
            lat,
            lon,
            alt_m: 40.0,
            speed_mps: 10.0,
        }
    };
    sim.drones[0].1.ask(up, 0.0);
    sim.drones[1].1.ask(up, 0.0);
    let mut cleared = Vec::new();
    for k in 0..80 {
        let now = k as f64 * 0.5;
        if k % 2 == 0 {
            sim.exchange(now);
        }
        for (i, intent) in sim.poll(now) {
            cleared.push((i, now, intent));
            // The vehicle flies it at once (in this test it jumps to where
            // it goes), and once up asks for its transit: drone 0 east,
            // drone 1 west.
            let d = &mut sim.drones[i];
            match intent {
                Intent::Takeoff { alt_m } => {
                    d.2 = Point::new(d.2.xy, alt_m);
                    d.1.flown(d.2, true);
                    d.1.ask(to(if i == 0 { 2000.0 } else { -2000.0 }), now);
                }
                _ => {
                    let x = if i == 0 { 2000.0 } else { -2000.0 };
                    d.2 = Point::new(Vec2::new(x, 0.0), 40.0);
                    d.1.flown(d.2, true);
                }
            }
        }
        sim.assert_apart();
    }
    // The lower system id climbed and left first; the other waited on its
    // pad until the first had gone.
    let order: Vec<(usize, bool)> = cleared
        .iter()
        .map(|(i, _, intent)| (*i, matches!(intent, Intent::Takeoff { .. })))
        .collect();
    assert_eq!(
        order,
        [(0, true), (0, false), (1, true), (1, false)],
        "{cleared:?}"
    );
}

#[test]
fn a_request_waits_for_a_fresh_status_of_every_drone_that_flies() {
    let mut sim = Sim::new(&[Vec2::new(0.0, 0.0), Vec2::new(500.0, 0.0)]);
    // Drone 1 flies (it holds a hover far away) and is heard once at 0 s.
    sim.drones[1].2 = Point::new(Vec2::new(500.0, 0.0), 40.0);
    sim.drones[1].1.ask(Intent::Takeoff { alt_m: 40.0 }, 0.0);
    sim.exchange(0.0);
    sim.drones[0].1.ask(Intent::Takeoff { alt_m: 40.0 }, 0.0);
    assert!(sim.poll(0.0).iter().all(|(i, _)| *i != 0));
    assert!(sim.poll(5.0).iter().all(|(i, _)| *i != 0));
    assert_eq!(sim.drones[0].1.waiting(), Some(Wait::Fresh(12)));
    // A status sent after the request clears it.
    sim.exchange(5.0);
    assert!(sim.poll(5.5).iter().any(|(i, _)| *i == 0));
}

#[test]
fn what_another_drone_holds_keeps_a_crossing_transit_on_its_hover() {
    let mut sim = Sim::new(&[Vec2::new(0.0, 0.0), Vec2::new(0.0, 300.0)]);
    let o = sim.origin;
    // Drone 1 hovers at 40 m over (0, 300) and holds it.
    sim.drones[1].2 = Point::new(Vec2::new(0.0, 300.0), 40.0);
    sim.drones[1].1.ask(Intent::Land, 0.0);
    // Drone 0 at 40 m over its pad wants to fly north through it.
    sim.drones[0].2 = Point::new(Vec2::zeros(), 40.0);
    let (lat, lon) = o.to_wgs84(Vec2::new(0.0, 1000.0));
    let go = Intent::GoTo {
        lat,
        lon,
        alt_m: 40.0,
        speed_mps: 10.0,
    };
    // Drone 1's landing is cleared first (lower id takes its turn).
    sim.exchange(0.0);
    sim.poll(0.0);
    sim.exchange(2.0);
    let c = sim.poll(2.0);
    assert!(c.iter().any(|(i, _)| *i == 1), "{c:?}");
    sim.drones[0].1.ask(go, 2.0);
    sim.exchange(3.0);
    assert!(sim.poll(3.0).is_empty());
    sim.exchange(4.0);
    sim.exchange(5.0);
    assert!(sim.poll(5.0).is_empty());
    assert_eq!(sim.drones[0].1.waiting(), Some(Wait::Held(12)));
    // Drone 1 lands: it holds nothing, and drone 0 goes.
    sim.drones[1].2 = Point::new(Vec2::new(0.0, 300.0), 0.0);
    let p = sim.drones[1].2;
    sim.drones[1].1.flown(Point::new(p.xy, 20.0), true);
    sim.drones[1].1.flown(p, false);
    sim.exchange(6.0);
    assert!(sim.poll(6.0).iter().any(|(i, _)| *i == 0));
}
