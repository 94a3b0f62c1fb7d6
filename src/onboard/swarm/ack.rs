//! FW_PERIMETER_ACK: what a drone tells a perimeter publisher, so that the
//! publisher knows who holds its update and resends only the chunks that
//! are missing (docs/companion.md, "The operator's channel").
//!
//! A drone answers only a publisher it hears: once at once when it applies
//! an update of that publisher's, and then, while chunks of the
//! publisher's keep arriving (of an update in progress, or of one it holds
//! or has passed: the publisher is resending), at most once every
//! [`ACK_EVERY_S`], the first [`ACK_HOLDOFF_S`] after the chunk that asked
//! for it, so that a round of chunks is answered once it is through, with
//! the chunks held. Nothing is sent while no chunk arrives: an idle fleet
//! pays no airtime for the channel. Sans IO: time is the endpoint's signing
//! timestamp.

use std::collections::BTreeMap;

use crate::link::dialect::FW_PERIMETER_ACK_DATA;
use crate::link::perimeter::{Reassembler, GROUND_STATION_COMPONENT};
use crate::link::signing::Timestamp;

/// Shortest time between two acknowledgements to one publisher, seconds.
pub const ACK_EVERY_S: f64 = 2.0;

/// How long after a chunk of an update in progress its acknowledgement
/// waits for the chunks behind it, seconds.
pub const ACK_HOLDOFF_S: f64 = 0.5;

/// Signing timestamp units (10 µs) per second.
const UNITS_PER_S: f64 = 100_000.0;

fn units(s: f64) -> u64 {
    (s * UNITS_PER_S) as u64
}

/// One publisher's answer state.
#[derive(Debug, Clone, Copy, Default)]
struct Publisher {
    /// When the last acknowledgement went to it.
    last: Option<u64>,
    /// An acknowledgement due: its update and when.
    due: Option<(u32, u64)>,
}

/// The acknowledgements an endpoint owes, by publisher system id.
#[derive(Debug, Clone, Default)]
pub(super) struct Acks {
    by_publisher: BTreeMap<u8, Publisher>,
}

impl Acks {
    /// Update `update` of `publisher` was applied at `ts`: answered at
    /// once.
    pub(super) fn applied(&mut self, publisher: u8, update: u32, ts: Timestamp) {
        let p = self.by_publisher.entry(publisher).or_default();
        p.due = Some((update, ts.units()));
    }

    /// A chunk of update `update` of `publisher` arrived at `ts` and did
    /// not complete anything: answered once the holdoff and the spacing
    /// allow (an answer already due keeps its time).
    pub(super) fn heard(&mut self, publisher: u8, update: u32, ts: Timestamp) {
        let p = self.by_publisher.entry(publisher).or_default();
        let earliest = ts.units() + units(ACK_HOLDOFF_S);
        let spaced = p.last.map_or(0, |l| l + units(ACK_EVERY_S));
        let at = match p.due {
            Some((u, at)) if u >= update => at,
            _ => earliest.max(spaced),
        };
        p.due = Some((update.max(p.due.map_or(0, |d| d.0)), at));
    }

    /// The acknowledgements due at `ts`, made from what `r` holds.
    pub(super) fn due(&mut self, r: &Reassembler, ts: Timestamp) -> Vec<FW_PERIMETER_ACK_DATA> {
        let now = ts.units();
        let mut out = Vec::new();
        for (&publisher, p) in self.by_publisher.iter_mut() {
            let Some((update, _)) = p.due.filter(|d| d.1 <= now) else {
                continue;
            };
            p.due = None;
            p.last = Some(now);
            let held = r.applied().unwrap_or(0);
            let chunks = if held >= update {
                [0; 32]
            } else {
                r.held_chunks(publisher, update).unwrap_or([0; 32])
            };
            out.push(FW_PERIMETER_ACK_DATA {
                update,
                held,
                target_system: publisher,
                target_component: GROUND_STATION_COMPONENT,
                chunks,
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::perimeter::to_chunks;
    use geo::{polygon, MultiPolygon};

    fn at(s: f64) -> Timestamp {
        Timestamp::from_units(1_000_000_000 + units(s))
    }

    fn square(n: usize) -> MultiPolygon<f64> {
        // A ring of n vertices on a circle: n / 30 chunks and more.
        let ring: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                (-111.7 + 0.01 * a.cos(), 35.1 + 0.01 * a.sin())
            })
            .collect();
        MultiPolygon::new(vec![geo::Polygon::new(ring.into(), vec![])])
    }

    #[test]
    fn a_round_is_answered_after_it_with_the_chunks_held_and_spaced() {
        let chunks = to_chunks(9, &square(90)).unwrap();
        assert_eq!(chunks.len(), 3);
        let mut r = Reassembler::new();
        let mut a = Acks::default();
        r.push(255, &chunks[0]).unwrap();
        a.heard(255, 9, at(0.0));
        r.push(255, &chunks[2]).unwrap();
        a.heard(255, 9, at(0.2));
        assert!(a.due(&r, at(0.4)).is_empty(), "held off");
        let got = a.due(&r, at(0.5));
        assert_eq!(got.len(), 1);
        assert_eq!(
            (got[0].update, got[0].held, got[0].target_system),
            (9, 0, 255)
        );
        assert_eq!(got[0].chunks[0], 0b101, "chunks 0 and 2, not 1");
        // Resent chunk 0 again at 1 s: the next answer waits for 2.5 s.
        a.heard(255, 9, at(1.0));
        assert!(a.due(&r, at(2.4)).is_empty());
        // Chunk 1 completes it: answered at once, whole.
        assert!(r.push(255, &chunks[1]).unwrap().is_some());
        a.applied(255, 9, at(1.5));
        let got = a.due(&r, at(1.5));
        assert_eq!((got[0].update, got[0].held, got[0].chunks), (9, 9, [0; 32]));
        assert!(a.due(&r, at(10.0)).is_empty(), "nothing more unasked");
    }

    #[test]
    fn a_publisher_resending_what_is_held_is_told_so() {
        let fire = MultiPolygon::new(vec![polygon![
            (x: -111.70, y: 35.10),
            (x: -111.60, y: 35.10),
            (x: -111.60, y: 35.20),
        ]]);
        let c = to_chunks(4, &fire).unwrap();
        let mut r = Reassembler::new();
        r.push(200, &c[0]).unwrap();
        let mut a = Acks::default();
        // Another publisher's older update is stale here: told what is held.
        a.heard(201, 3, at(0.0));
        let got = a.due(&r, at(1.0));
        assert_eq!(
            (got[0].update, got[0].held, got[0].target_system),
            (3, 4, 201)
        );
    }
}
