//! Which events go out when, at rates a TAK network carries: asked once
//! a second of wall time ([`TICK_MS`]), the schedule sends each drone
//! that has a new position since its last event (so 1 Hz per drone, and
//! a vehicle that falls silent gets no more events and goes stale in
//! TAK), and each shape when it changed or [`SHAPE_REPEAT_MS`] after it
//! was last sent (a client that joins late has it within that). Pure:
//! wall time is a parameter.

use std::collections::BTreeMap;

use super::event::{self, Event};
use super::picture::Picture;

/// Wall milliseconds between two calls of [`Schedule::due`] by a driver.
pub const TICK_MS: u64 = 1000;
/// Wall milliseconds after which an unchanged shape is sent again.
pub const SHAPE_REPEAT_MS: u64 = 30_000;

/// What was sent last.
#[derive(Debug, Default)]
pub struct Schedule {
    /// Per drone, the fix sequence number of its last event.
    drones: BTreeMap<u8, u64>,
    /// Per shape uid, what it said and when it went out.
    shapes: BTreeMap<String, (Event, u64)>,
}

impl Schedule {
    /// A schedule that has sent nothing.
    pub fn new() -> Schedule {
        Schedule::default()
    }

    /// The events due at wall time `now_ms` (Unix milliseconds) for
    /// picture `p`: drones first, then shapes.
    pub fn due(&mut self, p: &Picture, now_ms: u64) -> Vec<Event> {
        let mut out = Vec::new();
        for d in &p.drones {
            if self.drones.get(&d.system_id) == Some(&d.fix) {
                continue;
            }
            self.drones.insert(d.system_id, d.fix);
            out.push(event::drone(d, now_ms));
        }
        for e in event::shapes(p, now_ms) {
            let content = e.content();
            let send = match self.shapes.get(&e.uid) {
                None => true,
                Some((said, at)) => *said != content || now_ms >= at + SHAPE_REPEAT_MS,
            };
            if send {
                self.shapes.insert(e.uid.clone(), (content, now_ms));
                out.push(e);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cot::picture::{Airframe, Drone, Sector};

    fn drone(id: u8, fix: u64) -> Drone {
        Drone {
            system_id: id,
            callsign: String::new(),
            airframe: Airframe::Rotary,
            duty: None,
            coalition: None,
            sector: None,
            phase: None,
            lat: 35.0,
            lon: -111.0,
            hae_m: 2100.0,
            alt_rel_m: 50.0,
            ce_m: 6.0,
            le_m: 10.0,
            course_deg: 0.0,
            speed_mps: 0.0,
            battery_pct: None,
            battery_s: None,
            age_s: 0.0,
            lost: false,
            track: Vec::new(),
            fix,
        }
    }

    fn picture(fix: u64, observer: Option<u8>) -> Picture {
        Picture {
            drones: vec![drone(4, fix), drone(5, 1)],
            sectors: vec![Sector {
                coalition: 0,
                sector: 0,
                lat: 35.0,
                lon: -111.0,
                observer,
            }],
            ..Picture::default()
        }
    }

    fn uids(es: &[Event]) -> Vec<&str> {
        es.iter().map(|e| e.uid.as_str()).collect()
    }

    #[test]
    fn a_drone_goes_out_once_per_new_fix_and_a_shape_on_change_or_every_30_s() {
        let mut s = Schedule::new();
        let first = s.due(&picture(1, Some(4)), 0);
        assert_eq!(
            uids(&first),
            ["firewatch.uav.4", "firewatch.uav.5", "firewatch.sector.0.0"]
        );
        // A second later drone 4 moved, drone 5 is silent, the sector
        // unchanged: only drone 4.
        assert_eq!(
            uids(&s.due(&picture(2, Some(4)), 1000)),
            ["firewatch.uav.4"]
        );
        // The sector loses its observer: it goes out at once, red.
        let lost = s.due(&picture(2, None), 2000);
        assert_eq!(uids(&lost), ["firewatch.sector.0.0"]);
        assert!(lost[0].detail.xml.contains("no observer"));
        // Unchanged: nothing until 30 s after it was last sent.
        assert!(s.due(&picture(2, None), 31_999).is_empty());
        assert_eq!(
            uids(&s.due(&picture(2, None), 32_000)),
            ["firewatch.sector.0.0"]
        );
    }
}
