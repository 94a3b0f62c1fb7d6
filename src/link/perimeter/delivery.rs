//! Paced, confirmed delivery of one perimeter update (docs/companion.md,
//! "The operator's channel"), sans IO: the sender's side of FW_PERIMETER
//! and FW_PERIMETER_ACK, driven by `firewatch perimeter` over a socket and
//! by the simulation in virtual time.
//!
//! - **Pacing.** Chunks go out one at a time, each after the one before has
//!   had its share of the air: a frame of `L` bytes is followed by a gap of
//!   `L * 8 / (bit_rate_bps * share)` seconds ([`Pacing`], from the
//!   mission's `network.bit_rate_bps` and `network.operator_share`), so
//!   the fleet's own traffic keeps the rest of the channel and no chunk
//!   waits behind the sender's own in the radio's transmit queue.
//! - **Acknowledgement.** Every drone answers with FW_PERIMETER_ACK
//!   (src/onboard/swarm/ack.rs): the update it holds, and the chunks it
//!   has of one in progress. Drones are known by their FW_STATUS: a system
//!   whose status was heard within [`LIVE_S`] of the newest status heard
//!   is live, signed with the key or not (a wrong key still sees the
//!   fleet, and says that nobody holds its update); while no status at all
//!   is heard for [`LIVE_S`], nobody is (and the update is not delivered).
//! - **Resending.** A round is the chunks some live drone is missing (the
//!   first round: all of them). [`ROUND_WAIT_S`] after a round's last
//!   chunk, the next round is what the live drones that do not hold the
//!   update still miss by their last acknowledgement (every chunk for a
//!   drone never heard from; all of them while no drone is heard); at
//!   least one chunk, which asks every drone for its answer again. While
//!   every live drone holds it, nothing is sent.
//! - **The end.** Done when every live drone holds the update (after
//!   listening for at least [`LISTEN_S`], with at least one drone heard),
//!   or when the deadline passes.
//!
//! Every chunk sent again is signed again ([`Publisher::sign`]), so that a
//! drone's verifier takes it as new; acknowledgements count only when they
//! verify with the key.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use super::Publisher;
use crate::link::dialect::{SwarmMessage, FW_PERIMETER_DATA};
use crate::link::signing::{Key, SignError, Timestamp, Verifier};
use crate::link::Deframer;
use crate::model::mission::NetworkSection;

/// A drone whose FW_STATUS was heard within this of the newest status
/// heard is live, seconds (ten of its statuses).
pub const LIVE_S: f64 = 10.0;

/// The sender listens at least this long before it judges that every live
/// drone holds the update, seconds (five statuses of every drone).
pub const LISTEN_S: f64 = 5.0;

/// How long after a round's last chunk the sender waits for the answers
/// before the next round, seconds (a drone answers at most every
/// [`crate::onboard::swarm::ACK_EVERY_S`]).
pub const ROUND_WAIT_S: f64 = 3.0;

/// The sender's share of the channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pacing {
    /// The channel's bit rate, bits per second.
    pub bit_rate_bps: f64,
    /// The share of it the sender may use, in (0, 1].
    pub share: f64,
}

impl Pacing {
    /// The pacing of a mission's `[network]`.
    pub fn of(n: &NetworkSection) -> Pacing {
        Pacing {
            bit_rate_bps: n.bit_rate_bps,
            share: n.operator_share,
        }
    }

    /// The gap after a frame of `bytes`, seconds.
    pub fn gap_s(&self, bytes: usize) -> f64 {
        bytes as f64 * 8.0 / (self.bit_rate_bps * self.share)
    }
}

/// Where a delivery stands ([`Delivery::report`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The update.
    pub update: u32,
    /// Its chunks.
    pub chunks: usize,
    /// System ids of the live drones.
    pub live: Vec<u8>,
    /// System ids that hold it (or a newer update), live or not.
    pub holders: Vec<u8>,
    /// Live drones that do not hold it.
    pub missing: Vec<u8>,
    /// Rounds begun.
    pub rounds: u32,
    /// Frames sent.
    pub frames: u64,
    /// Bytes sent.
    pub bytes: u64,
    /// Seconds from the start until every live drone held it.
    pub all_held_after_s: Option<f64>,
    /// Frames heard that did not verify with the key.
    pub unverified: u64,
    /// Frames heard that did.
    pub verified: u64,
}

impl Report {
    /// Every live drone holds it, and there is one.
    pub fn delivered(&self) -> bool {
        !self.live.is_empty() && self.missing.is_empty()
    }
}

/// The sending side of one update.
#[derive(Debug)]
pub struct Delivery {
    publisher: Publisher,
    update: u32,
    chunks: Vec<FW_PERIMETER_DATA>,
    pacing: Pacing,
    started_s: f64,
    deadline_s: f64,
    next_send_s: f64,
    queue: VecDeque<usize>,
    rounds: u32,
    round_end_s: Option<f64>,
    verifier: Verifier,
    deframer: Deframer<SwarmMessage>,
    heard: BTreeMap<u8, f64>,
    holders: BTreeSet<u8>,
    bitmaps: BTreeMap<u8, [u8; 32]>,
    frames: u64,
    bytes: u64,
    unverified: u64,
    verified: u64,
    all_held_s: Option<f64>,
}

impl Delivery {
    /// The delivery of `chunks` (of one update, as
    /// [`Publisher::chunks`] made them) by `publisher`, signed with the
    /// same `key`, started at `now` and given up `deadline_s` later.
    pub fn new(
        publisher: Publisher,
        key: Key,
        chunks: Vec<FW_PERIMETER_DATA>,
        pacing: Pacing,
        now: f64,
        deadline_s: f64,
    ) -> Delivery {
        let update = chunks.first().map_or(0, |c| c.update);
        Delivery {
            publisher,
            update,
            queue: (0..chunks.len()).collect(),
            chunks,
            pacing,
            started_s: now,
            deadline_s: now + deadline_s,
            next_send_s: now,
            rounds: 1,
            round_end_s: None,
            verifier: Verifier::new(key),
            deframer: Deframer::new(),
            heard: BTreeMap::new(),
            holders: BTreeSet::new(),
            bitmaps: BTreeMap::new(),
            frames: 0,
            bytes: 0,
            unverified: 0,
            verified: 0,
            all_held_s: None,
        }
    }

    /// The update delivered.
    pub fn update(&self) -> u32 {
        self.update
    }

    /// The live drones: heard within [`LIVE_S`] of the newest status
    /// heard from any, so that a fleet that falls silent at once (the
    /// sender's socket or the fleet's clock stalled) does not shrink the
    /// set to nobody; none when no status was heard for [`LIVE_S`] before
    /// `now`.
    fn live(&self, now: f64) -> impl Iterator<Item = u8> + '_ {
        let newest = self
            .heard
            .values()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let hearing = now - newest <= LIVE_S;
        self.heard
            .iter()
            .filter(move |(_, &t)| hearing && newest - t <= LIVE_S)
            .map(|(&s, _)| s)
    }

    /// Where it stands at `now`.
    pub fn report(&self, now: f64) -> Report {
        let live: Vec<u8> = self.live(now).collect();
        let missing = live
            .iter()
            .copied()
            .filter(|s| !self.holders.contains(s))
            .collect();
        Report {
            update: self.update,
            chunks: self.chunks.len(),
            live,
            holders: self.holders.iter().copied().collect(),
            missing,
            rounds: self.rounds,
            frames: self.frames,
            bytes: self.bytes,
            all_held_after_s: self.all_held_s.map(|t| t - self.started_s),
            unverified: self.unverified,
            verified: self.verified,
        }
    }

    /// True once every live drone holds it (see the module) or the deadline
    /// passed at `now`.
    pub fn finished(&mut self, now: f64) -> bool {
        self.check(now);
        self.all_held_s.is_some() || now >= self.deadline_s
    }

    fn check(&mut self, now: f64) {
        if self.all_held_s.is_some() || now < self.started_s + LISTEN_S {
            return;
        }
        let r = self.report(now);
        if r.delivered() {
            self.all_held_s = Some(now);
        }
    }

    /// The next signed frame to send at `now` (stamped `ts`), if the
    /// pacing allows one.
    pub fn poll_transmit(&mut self, now: f64, ts: Timestamp) -> Result<Option<Vec<u8>>, SignError> {
        if self.finished(now) {
            return Ok(None);
        }
        if self.queue.is_empty() {
            match self.round_end_s {
                Some(end) if now >= end + ROUND_WAIT_S => self.next_round(now),
                _ => return Ok(None),
            }
            if self.queue.is_empty() {
                return Ok(None);
            }
        }
        if now < self.next_send_s {
            return Ok(None);
        }
        let Some(k) = self.queue.pop_front() else {
            return Ok(None);
        };
        let frame = self.publisher.sign(&self.chunks[k], ts)?;
        self.frames += 1;
        self.bytes += frame.len() as u64;
        self.next_send_s = now + self.pacing.gap_s(frame.len());
        if self.queue.is_empty() {
            self.round_end_s = Some(now);
        }
        Ok(Some(frame))
    }

    /// The chunks the live drones that do not hold the update miss.
    fn next_round(&mut self, now: f64) {
        let n = self.chunks.len();
        let live: Vec<u8> = self.live(now).collect();
        let lacking: Vec<u8> = live
            .iter()
            .copied()
            .filter(|s| !self.holders.contains(s))
            .collect();
        if !live.is_empty() && lacking.is_empty() {
            // Every live drone holds it: nothing to send, look again later.
            self.round_end_s = Some(now);
            return;
        }
        let mut want = BTreeSet::new();
        if live.is_empty() {
            // Nobody heard yet: everything again.
            want.extend(0..n);
        }
        for s in lacking {
            let bits = self.bitmaps.get(&s).copied().unwrap_or([0; 32]);
            want.extend((0..n).filter(|&k| bits[k / 8] & (1 << (k % 8)) == 0));
        }
        if want.is_empty() {
            want.insert(0);
        }
        self.queue = want.into_iter().collect();
        self.rounds += 1;
        self.round_end_s = None;
    }

    /// When [`Delivery::poll_transmit`] may next have a frame, or the
    /// delivery next needs a look, from `now`.
    pub fn poll_timeout(&self, now: f64) -> f64 {
        let mut next = if self.queue.is_empty() {
            self.round_end_s
                .map_or(self.deadline_s, |e| e + ROUND_WAIT_S)
        } else {
            self.next_send_s
        };
        next = next.min(self.deadline_s);
        // The first judgement of who holds it.
        if now < self.started_s + LISTEN_S {
            next = next.min(self.started_s + LISTEN_S);
        }
        next
    }

    /// A datagram heard on the swarm at `now` (local timestamp `ts`): the
    /// statuses make drones live, the verified acknowledgements for this
    /// sender make holders. Nothing here panics on what peers send.
    pub fn handle_datagram(&mut self, datagram: &[u8], now: f64, ts: Timestamp) {
        self.deframer.push(datagram);
        self.deframer.finish();
        let me = self.publisher.system_id();
        while let Some((h, _, msg)) = self.deframer.next() {
            let Some(raw) = self.deframer.frame_bytes() else {
                continue;
            };
            let from = h.system_id as u8;
            if from == 0 || from == me {
                continue;
            }
            if matches!(msg, SwarmMessage::FW_STATUS(_)) {
                self.heard.insert(from, now);
            }
            if self.verifier.verify(raw, ts).is_err() {
                self.unverified += 1;
                continue;
            }
            self.verified += 1;
            if let SwarmMessage::FW_PERIMETER_ACK(a) = msg {
                if a.target_system != me {
                    continue;
                }
                if a.held >= self.update {
                    self.holders.insert(from);
                    self.bitmaps.remove(&from);
                } else if a.update == self.update {
                    self.bitmaps.insert(from, a.chunks);
                }
            }
        }
        self.check(now);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::perimeter::to_chunks;
    use crate::link::signing::Signer;
    use crate::link::swarm::SwarmIds;
    use crate::onboard::swarm::SwarmEndpoint;
    use geo::{LineString, MultiPolygon, Polygon};
    use mavlink::MavHeader;
    use rand::rngs::ChaCha8Rng;
    use rand::{RngExt, SeedableRng};

    const KEY: [u8; 32] = [7; 32];

    fn fire(n: usize) -> MultiPolygon<f64> {
        let ring: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                (-111.7 + 0.02 * a.cos(), 35.1 + 0.02 * a.sin())
            })
            .collect();
        MultiPolygon::new(vec![Polygon::new(LineString::from(ring), vec![])])
    }

    fn stamp(t: f64) -> Timestamp {
        Timestamp::from_units(175_000_000_000_000 + (t * 1e5) as u64)
    }

    /// `drones` endpoints (system ids 1..) and a delivery of a 300-vertex
    /// fire from system 255, every frame lost with `loss` on its way to
    /// each receiver; `silent` drones never answer (a wrong key's). Steps
    /// of 10 ms to `until`: the report then.
    fn fly(drones: u8, loss: f64, key: [u8; 32], until: f64) -> (Report, Vec<Option<u32>>) {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let chunks = to_chunks(42, &fire(300)).unwrap();
        let publisher = Publisher::new(Key::new(key), 255).unwrap();
        let pacing = Pacing {
            bit_rate_bps: 64_000.0,
            share: 0.25,
        };
        let mut d = Delivery::new(publisher, Key::new(key), chunks, pacing, 0.0, 60.0);
        let mut eps: Vec<SwarmEndpoint> = (1..=drones)
            .map(|s| SwarmEndpoint::new(Key::new(KEY), SwarmIds::new(1), s))
            .collect();
        let mut signers: Vec<Signer> = (1..=drones)
            .map(|s| Signer::new(Key::new(KEY), s))
            .collect();
        let mut t = 0.0;
        let mut next_status = 0.0;
        while t < until && !d.finished(t) {
            while let Some(f) = d.poll_transmit(t, stamp(t)).unwrap() {
                for e in &mut eps {
                    if !rng.random_bool(loss) {
                        e.receive(&f, stamp(t));
                    }
                }
            }
            let status = t >= next_status;
            if status {
                next_status += 1.0;
            }
            for (i, e) in eps.iter_mut().enumerate() {
                e.poll_acks(stamp(t));
                let mut out = Vec::new();
                while let Some(f) = e.poll_datagram() {
                    out.push(f);
                }
                if status {
                    let h = MavHeader {
                        system_id: (i + 1) as _,
                        component_id: 191,
                        sequence: 0,
                    };
                    let st = SwarmMessage::FW_STATUS(Default::default());
                    out.push(signers[i].sign(h, &st, stamp(t)).unwrap());
                }
                for f in out {
                    if !rng.random_bool(loss) {
                        d.handle_datagram(&f, t, stamp(t));
                    }
                }
            }
            t += 0.01;
        }
        (
            d.report(t),
            eps.iter().map(|e| e.perimeter_held()).collect(),
        )
    }

    #[test]
    fn every_drone_holds_it_in_one_paced_round_without_loss() {
        let (r, held) = fly(5, 0.0, KEY, 120.0);
        assert!(r.delivered(), "{r:?}");
        assert_eq!(r.holders, vec![1, 2, 3, 4, 5]);
        assert_eq!(held, vec![Some(42); 5]);
        assert_eq!((r.rounds, r.frames as usize), (1, r.chunks), "{r:?}");
        // 10 chunks of 276 bytes at a quarter of 64 kbit/s: 138 ms apart,
        // judged once the sender listened for LISTEN_S.
        let after = r.all_held_after_s.unwrap();
        assert!((LISTEN_S..LISTEN_S + 0.1).contains(&after), "{after}");
    }

    #[test]
    fn at_30_percent_loss_it_resends_only_what_is_missing_until_all_hold() {
        let (r, held) = fly(5, 0.3, KEY, 120.0);
        assert!(r.delivered(), "{r:?}");
        assert_eq!(held, vec![Some(42); 5]);
        assert!(r.rounds > 1, "{r:?}");
        // Not every chunk every round.
        assert!((r.frames as usize) < r.rounds as usize * r.chunks, "{r:?}");
    }

    #[test]
    fn with_the_wrong_key_nobody_holds_it_by_the_deadline() {
        let (r, held) = fly(3, 0.0, [8; 32], 120.0);
        assert!(!r.delivered());
        assert_eq!(r.live, vec![1, 2, 3], "the fleet is heard");
        assert!(r.holders.is_empty() && r.missing == vec![1, 2, 3], "{r:?}");
        assert_eq!(r.verified, 0);
        assert!(r.unverified > 0);
        assert_eq!(held, vec![None; 3]);
        // Every round resent everything (the last cut by the deadline).
        assert!(
            r.frames as usize > (r.rounds as usize - 1) * r.chunks,
            "{r:?}"
        );
        assert!(r.rounds > 10, "{r:?}");
    }
}
