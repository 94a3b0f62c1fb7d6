//! The record of the perimeters in force (report.json `perimeters`):
//! every frame the swarm carries, verified with the fleet key as a drone
//! verifies it, goes through a [`Reassembler`] as a drone's; an update it
//! completes that the runner's own growing fire did not publish was pushed
//! (`firewatch perimeter`, the simulation's operator), and is recorded
//! with its area, its vertices and each coalition zone's overlap with it
//! as the zones' leaders held them when it was complete. FW_PERIMETER_ACKs
//! say who holds what: a record's `held_by` is every system that
//! acknowledged holding it or a newer update. A push with the wrong key
//! fails the verification and is recorded nowhere.

use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;

use super::fire::PerimeterRecord;
use crate::link::dialect::SwarmMessage;
use crate::link::perimeter::Reassembler;
use crate::link::signing::{Key, Timestamp, Verifier};
use crate::link::Deframer;
use crate::model::{FireZone, GeoOrigin, Vec2};

/// FW_PERIMETER_ACK's message id (a frame worth verifying here).
pub const FW_PERIMETER_ACK_ID: u32 = 44011;

/// FW_PERIMETER's message id.
pub const FW_PERIMETER_ID: u32 = 44010;

/// Where a perimeter in force came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// The runner's growing fire (`[fire.spread]`), as mapping flights
    /// bring it.
    Grown,
    /// Pushed by an operator.
    Pushed,
}

/// The perimeters seen on the swarm and who holds them.
pub struct PerimeterLog {
    verifier: Verifier,
    deframer: Deframer<SwarmMessage>,
    reassembler: Reassembler,
    origin: GeoOrigin,
    pushed: Vec<PerimeterRecord>,
    /// The highest update each system acknowledged holding.
    held: BTreeMap<u8, u32>,
}

impl PerimeterLog {
    /// A log verifying with the fleet `key`, for a mission at `origin`.
    pub fn new(key: Key, origin: GeoOrigin) -> PerimeterLog {
        PerimeterLog {
            verifier: Verifier::new(key),
            deframer: Deframer::new(),
            reassembler: Reassembler::new(),
            origin,
            pushed: Vec::new(),
            held: BTreeMap::new(),
        }
    }

    /// A datagram on the swarm at `now` (local timestamp `ts`); `zones`
    /// gives the coalition zones (centre, radius) in force, asked only when
    /// an update completes.
    pub fn observe(
        &mut self,
        datagram: &[u8],
        now: f64,
        ts: Timestamp,
        zones: impl FnOnce() -> Vec<(Vec2, f64)>,
    ) {
        self.deframer.push(datagram);
        self.deframer.finish();
        let mut zones = Some(zones);
        while let Some((h, _, msg)) = self.deframer.next() {
            let Some(raw) = self.deframer.frame_bytes() else {
                continue;
            };
            if self.verifier.verify(raw, ts).is_err() {
                continue;
            }
            let from = h.system_id as u8;
            match msg {
                SwarmMessage::FW_PERIMETER_ACK(a) => {
                    let e = self.held.entry(from).or_insert(0);
                    *e = (*e).max(a.held);
                }
                SwarmMessage::FW_PERIMETER(c) if from != 0 => {
                    let Ok(Some(p)) = self.reassembler.push(from, &c) else {
                        continue;
                    };
                    let fire = FireZone::from_perimeter(&p.perimeter, &self.origin);
                    let overlaps = zones
                        .take()
                        .map(|z| z())
                        .unwrap_or_default()
                        .iter()
                        .map(|(c, r)| fire.overlap(*c, *r))
                        .collect();
                    self.pushed.push(PerimeterRecord {
                        t_s: now,
                        update: p.update,
                        source: Source::Pushed,
                        area_m2: fire.area_m2(),
                        vertices: c.total_vertices as usize,
                        frames: c.chunk_count as usize,
                        overlaps,
                        held_by: Vec::new(),
                    });
                }
                _ => {}
            }
        }
    }

    /// Every perimeter in force, the runner's own `grown` ones with the
    /// pushed ones, in time order, each with the systems that hold it (or
    /// a newer update).
    pub fn records(&self, grown: &[PerimeterRecord]) -> Vec<PerimeterRecord> {
        let own: BTreeSet<u32> = grown.iter().map(|r| r.update).collect();
        let pushed = self.pushed.iter().filter(|r| !own.contains(&r.update));
        let mut all: Vec<PerimeterRecord> = grown.iter().chain(pushed).cloned().collect();
        all.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        for r in &mut all {
            r.held_by = self
                .held
                .iter()
                .filter(|(_, &h)| h >= r.update)
                .map(|(&s, _)| s)
                .collect();
        }
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::dialect::FW_PERIMETER_ACK_DATA;
    use crate::link::perimeter::Publisher;
    use crate::link::signing::Signer;
    use geo::{polygon, MultiPolygon};
    use mavlink::MavHeader;

    fn fire() -> MultiPolygon<f64> {
        MultiPolygon::new(vec![polygon![
            (x: -111.70, y: 35.10),
            (x: -111.69, y: 35.10),
            (x: -111.69, y: 35.11),
            (x: -111.70, y: 35.11),
        ]])
    }

    fn at(s: f64) -> Timestamp {
        Timestamp::from_units(1_750_000_000 * 100_000 + (s * 1e5) as u64)
    }

    #[test]
    fn a_push_is_recorded_with_its_holders_and_one_with_a_wrong_key_nowhere() {
        let key = Key::new([5; 32]);
        let origin = GeoOrigin {
            lat: 35.1,
            lon: -111.7,
            alt_m: 2100.0,
        };
        let mut log = PerimeterLog::new(key.clone(), origin);
        let zones = || vec![(Vec2::new(450.0, 550.0), 300.0)];
        // A wrong key's push: nothing.
        let mut wrong = Publisher::new(Key::new([6; 32]), 255).unwrap();
        for f in wrong.frames(7, &fire(), at(1.0)).unwrap().frames {
            log.observe(&f, 1.0, at(1.0), zones);
        }
        assert!(log.records(&[]).is_empty());
        // The right key's, and drone 3's acknowledgement of it.
        let mut right = Publisher::new(key.clone(), 255).unwrap();
        for f in right.frames(8, &fire(), at(2.0)).unwrap().frames {
            log.observe(&f, 2.0, at(2.0), zones);
        }
        let mut drone = Signer::new(key, 3);
        let h = MavHeader {
            system_id: 3,
            component_id: 191,
            sequence: 0,
        };
        let ack = SwarmMessage::FW_PERIMETER_ACK(FW_PERIMETER_ACK_DATA {
            update: 8,
            held: 8,
            target_system: 255,
            ..Default::default()
        });
        log.observe(&drone.sign(h, &ack, at(3.0)).unwrap(), 3.0, at(3.0), zones);
        let r = log.records(&[]);
        assert_eq!(r.len(), 1);
        assert_eq!(
            (r[0].update, r[0].source, r[0].vertices),
            (8, Source::Pushed, 4)
        );
        assert_eq!(r[0].held_by, vec![3]);
        assert!(
            r[0].area_m2 > 800_000.0 && r[0].area_m2 < 1_100_000.0,
            "{}",
            r[0].area_m2
        );
        assert_eq!(r[0].overlaps.len(), 1);
        assert!(r[0].overlaps[0] > 0.99, "{:?}", r[0].overlaps);
    }
}
