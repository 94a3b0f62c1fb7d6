//! The companion's swarm endpoint without a socket: signed MAVLink 2 frames
//! of the swarm dialect in and out as bytes. Every frame sent is signed with
//! the fleet key, one frame per datagram; every datagram received is
//! deframed as a whole (the deframer's `finish()` at its end, so a frame it
//! leaves truncated is counted and cannot hold back the next datagram's),
//! verified (unsigned, forged, wrong-key and replayed frames counted and
//! dropped) and decoded (what does not decode is counted) before the drone
//! sees it. FW_ROSTER frames keep the endpoint's numbering current: a roster
//! of a newer epoch makes its sender the leader of its coalition
//! ([`SwarmIds::succeed`]).
//!
//! Time is a parameter: the signing [`Timestamp`] of each call, which the
//! caller keeps from its own clock (the system time in the tokio driver, a
//! fixed base plus simulated time in a simulation). The [`Signer`] keeps the
//! timestamps strictly increasing whatever it is given.

use std::collections::VecDeque;

use mavlink::MavHeader;

use crate::coalition::instance::Instance;
use crate::coalition::protocol::{Addr, Transmit};
use crate::drone::succession::RosterMsg;
use crate::drone::{Phase, Status};
use crate::link::dialect::SwarmMessage;
use crate::link::signing::{Key, Signer, Timestamp, Verifier, VerifyStats};
use crate::link::swarm::{Received, SwarmIds, COMPANION_COMPONENT};
use crate::link::{roster, status};
use crate::link::{DeframeStats, Deframer};

/// What the swarm endpoint hands the drone.
#[derive(Debug, Clone, PartialEq)]
pub enum SwarmIn {
    /// A negotiation message.
    Negotiation(Received),
    /// Another drone's FW_STATUS: who and in which phase.
    Status {
        /// The sender.
        from: Addr,
        /// Its phase.
        phase: Phase,
        /// Flight time left on its battery, seconds.
        battery_s: Option<f64>,
        /// The (coalition, sector) it reports holding, if any.
        station: Option<(usize, usize)>,
    },
    /// A leader's roster, news to this endpoint (a newer epoch, or the
    /// acting leader's own repeat).
    Roster {
        /// The sender, as the roster made it: its coalition's leader.
        from: Addr,
        /// The roster.
        roster: RosterMsg,
    },
}

/// Counters of one swarm endpoint.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SwarmCounters {
    /// Frames sent.
    pub sent: u64,
    /// Negotiation messages handed to the drone.
    pub received: u64,
    /// What the deframer dropped.
    pub deframe: DeframeStats,
    /// What the verifier dropped.
    pub verify: VerifyStats,
    /// Signed frames whose content did not decode into a message.
    pub undecodable: u64,
    /// Signed frames from this drone's own system id: an echo, or its own
    /// frames replayed (its verifier keeps no stream of its own frames, so
    /// they would pass as new).
    pub own: u64,
    /// Frames this drone, leading a coalition, did not send because their
    /// recipient leads one now (a follower that succeeded a leader): no
    /// leader talks to a leader.
    pub not_to_a_leader: u64,
}

impl SwarmCounters {
    /// Frames dropped for any reason.
    pub fn rejected(&self) -> u64 {
        self.deframe.total_bad() + self.verify.dropped() + self.undecodable + self.own
    }
}

/// The swarm endpoint of system `sysid`, sans IO.
#[derive(Debug)]
pub struct SwarmEndpoint {
    ids: SwarmIds,
    sysid: u8,
    seq: u8,
    signer: Signer,
    verifier: Verifier,
    deframer: Deframer<SwarmMessage>,
    counters: SwarmCounters,
    out: VecDeque<Vec<u8>>,
}

impl SwarmEndpoint {
    /// The endpoint of system `sysid` in the fleet numbered `ids`, signing
    /// and verifying with `key`.
    pub fn new(key: Key, ids: SwarmIds, sysid: u8) -> SwarmEndpoint {
        SwarmEndpoint {
            ids,
            sysid,
            seq: 0,
            // Link id: the system id, so that every sender has its own
            // timestamp stream.
            signer: Signer::new(key.clone(), sysid),
            verifier: Verifier::new(key),
            deframer: Deframer::new(),
            counters: SwarmCounters::default(),
            out: VecDeque::new(),
        }
    }

    /// The fleet's numbering as this endpoint knows it (successions
    /// included).
    pub fn ids(&self) -> &SwarmIds {
        &self.ids
    }

    fn queue(&mut self, msg: &SwarmMessage, ts: Timestamp) {
        let header = MavHeader {
            system_id: self.sysid as _,
            component_id: COMPANION_COMPONENT as _,
            sequence: self.seq as _,
        };
        self.seq = self.seq.wrapping_add(1);
        match self.signer.sign(header, msg, ts) {
            Ok(frame) => {
                self.counters.sent += 1;
                self.out.push_back(frame);
            }
            Err(e) => tracing::warn!(error = %e, "cannot sign a swarm frame"),
        }
    }

    /// Queue a negotiation message, signed at `ts`.
    pub fn send(&mut self, t: &Transmit, ts: Timestamp) {
        if self.leader_to_leader(t) {
            self.counters.not_to_a_leader += 1;
            tracing::debug!(to = ?t.to, "not sent: its recipient leads a coalition now");
            return;
        }
        match self.ids.encode(t) {
            Ok(m) => self.queue(&m, ts),
            Err(e) => tracing::warn!(error = %e, "swarm message without an address"),
        }
    }

    /// True when `t` goes from a leader to a drone that leads a coalition
    /// (by the rosters heard so far).
    fn leader_to_leader(&self, t: &Transmit) -> bool {
        let from_leader = matches!(self.ids.addr(self.sysid), Some(Addr::Leader(_)));
        let to_leader = match t.to {
            Addr::Leader(_) => true,
            Addr::Follower(_) => self
                .ids
                .system_id(t.to)
                .ok()
                .and_then(|s| self.ids.addr(s))
                .is_some_and(|a| matches!(a, Addr::Leader(_))),
            Addr::Followers | Addr::Leaders => false,
        };
        from_leader && to_leader
    }

    /// Queue this companion's FW_STATUS at simulated time `now`, signed at
    /// `ts`.
    pub fn send_status(&mut self, s: &Status, inst: &Instance, now: f64, ts: Timestamp) {
        let w = status::to_wire(s, inst, &self.ids, now);
        self.queue(&SwarmMessage::FW_STATUS(w), ts);
    }

    /// Queue a roster as the leader of its coalition (this endpoint's
    /// numbering learns it first), signed at `ts`.
    pub fn send_roster(&mut self, r: &RosterMsg, ts: Timestamp) {
        self.ids.succeed(r.coalition as u16, self.sysid, r.epoch);
        let w = roster::to_wire(r, &self.ids);
        self.queue(&SwarmMessage::FW_ROSTER(w), ts);
    }

    /// The next datagram to send (one signed frame).
    pub fn poll_datagram(&mut self) -> Option<Vec<u8>> {
        self.out.pop_front()
    }

    /// One datagram received, at local timestamp `ts` (the verifier's
    /// window for new streams): what it carries for the drone, in order.
    /// Anything else is counted and dropped; no input panics.
    pub fn receive(&mut self, datagram: &[u8], ts: Timestamp) -> Vec<SwarmIn> {
        let mut got = Vec::new();
        let ids = &mut self.ids;
        let counters = &mut self.counters;
        let own = self.sysid;
        // `feed` ends the datagram with the deframer's `finish()`.
        self.verifier
            .feed(&mut self.deframer, datagram, ts, |(h, _, msg), _sig| {
                if h.system_id as u8 == own {
                    counters.own += 1;
                    return;
                }
                match ids.decode(h.system_id as u8, &msg) {
                    Ok(Some(r)) => {
                        counters.received += 1;
                        got.push(SwarmIn::Negotiation(r));
                    }
                    Ok(None) => match &msg {
                        SwarmMessage::FW_STATUS(st) => {
                            // A failed leader's system speaks for nobody.
                            if let (Some(phase), Some(from)) =
                                (status::phase_from(st.phase), ids.addr(h.system_id as u8))
                            {
                                got.push(SwarmIn::Status {
                                    from,
                                    phase,
                                    battery_s: (st.battery_remaining != u16::MAX)
                                        .then_some(st.battery_remaining as f64),
                                    station: (st.coalition != 255 && st.sector != 255)
                                        .then_some((st.coalition as usize, st.sector as usize)),
                                });
                            }
                        }
                        SwarmMessage::FW_ROSTER(w)
                            if ids.succeed(w.coalition as u16, h.system_id as u8, w.epoch) =>
                        {
                            got.push(SwarmIn::Roster {
                                from: Addr::Leader(w.coalition as u16),
                                roster: roster::from_wire(w, ids),
                            });
                        }
                        _ => {}
                    },
                    Err(e) => {
                        counters.undecodable += 1;
                        tracing::debug!(error = %e, "swarm frame dropped");
                    }
                }
            });
        got
    }

    /// Counters so far.
    pub fn counters(&self) -> SwarmCounters {
        let mut c = self.counters;
        c.deframe = self.deframer.stats();
        c.verify = self.verifier.stats();
        c
    }
}
