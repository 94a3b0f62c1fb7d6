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
//! FW_PERIMETER chunks may come from any system id (an operator's ground
//! station, any other publisher): they are not checked against the fleet's
//! shape. The endpoint's [`Reassembler`] puts each update together and
//! hands the drone the perimeter once every chunk of it has arrived
//! ([`SwarmIn::Perimeter`]); what it refuses is counted in
//! [`SwarmCounters::perimeter`]. The endpoint answers each publisher with
//! FW_PERIMETER_ACK (src/onboard/swarm/ack.rs): the update it holds, the
//! chunks it has of one in progress ([`SwarmEndpoint::poll_acks`]).
//!
//! The decoder refuses numbers no drone sends (src/link/swarm.rs); with
//! the fleet's [`FleetShape`] ([`SwarmEndpoint::with_shape`]) the endpoint
//! also refuses indices no drone of this fleet sends: a sender, follower or
//! leader past the fleet, a sector past its coalition's, a roster member
//! that is not a follower. Every frame the verifier accepts is counted once
//! ([`SwarmCounters::accepted_accounted`]).
//!
//! Time is a parameter: the signing [`Timestamp`] of each call, which the
//! caller keeps from its own clock (the system time in the tokio driver, a
//! fixed base plus simulated time in a simulation). The [`Signer`] keeps the
//! timestamps strictly increasing whatever it is given.

mod ack;
mod rejects;

pub use ack::{ACK_EVERY_S, ACK_HOLDOFF_S};

use std::collections::VecDeque;

use mavlink::MavHeader;

use crate::coalition::instance::Instance;
use crate::coalition::protocol::{Addr, Message, Transmit, ALL_LEADERS};
use crate::drone::clearance::Clearance;
use crate::drone::succession::RosterMsg;
use crate::drone::{Phase, Status};
use crate::link::dialect::SwarmMessage;
use crate::link::dialect::FW_ROSTER_DATA;
use crate::link::perimeter::{PerimeterCounters, Reassembler, Refused as ChunkRefused};
use crate::link::signing::{Key, Signer, Timestamp, Verifier, VerifyStats};
use crate::link::swarm::{DecodeError, Received, SwarmIds, COMPANION_COMPONENT};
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
        /// Where it is: latitude, longitude (degrees) and altitude above
        /// its home (metres), if it has a position.
        position: Option<(f64, f64, f64)>,
        /// Its sector point (or a leader's centre): latitude, longitude.
        point: Option<(f64, f64)>,
        /// Its system id.
        sysid: u8,
        /// The frame, for what it holds and asks for
        /// ([`crate::link::status::reservations`]).
        wire: Box<crate::link::dialect::FW_STATUS_DATA>,
    },
    /// A leader's roster, news to this endpoint (a newer epoch, or the
    /// acting leader's own repeat).
    Roster {
        /// The sender, as the roster made it: its coalition's leader.
        from: Addr,
        /// The roster.
        roster: RosterMsg,
    },
    /// A fire perimeter whose every FW_PERIMETER chunk arrived, of an
    /// update above the last one this endpoint handed over.
    Perimeter {
        /// Its update number.
        update: u32,
        /// The system id of its publisher.
        sender: u8,
        /// The perimeter: x longitude, y latitude, degrees; rings closed.
        perimeter: geo::MultiPolygon<f64>,
    },
}

/// Counters of one swarm endpoint.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SwarmCounters {
    /// Frames sent.
    pub sent: u64,
    /// Negotiation messages handed to the drone.
    pub received: u64,
    /// FW_STATUS frames handed to the drone.
    pub statuses: u64,
    /// FW_ROSTER frames handed to the drone (news to this endpoint).
    pub rosters: u64,
    /// Signed frames that carry nothing for the drone: a roster of an older
    /// epoch (or of the same epoch from a higher system id), a frame for a
    /// failed leader's system, a status from it.
    pub stale: u64,
    /// What the deframer dropped.
    pub deframe: DeframeStats,
    /// What the verifier dropped.
    pub verify: VerifyStats,
    /// Signed frames whose content did not decode into a message (a flag
    /// neither 0 nor 1, a sender that is not who the message says).
    pub undecodable: u64,
    /// Signed frames with a number no drone sends ([`DecodeError::OutOfRange`]:
    /// NaN, infinite, a speed of 0) or, with a [`FleetShape`], an index past
    /// the fleet's ([`FleetShape::check`]).
    pub out_of_range: u64,
    /// Signed frames from this drone's own system id: an echo, or its own
    /// frames replayed (its verifier keeps no stream of its own frames, so
    /// they would pass as new).
    pub own: u64,
    /// Frames this drone, leading a coalition, did not send because their
    /// recipient leads one now (a follower that succeeded a leader): no
    /// leader talks to a leader.
    pub not_to_a_leader: u64,
    /// What became of the FW_PERIMETER chunks the verifier accepted: taken,
    /// repeated, malformed or stale, one each; and the perimeters handed to
    /// the drone (`accepted`), refused once complete (`invalid`) or
    /// discarded incomplete (`superseded`).
    pub perimeter: PerimeterCounters,
    /// FW_PERIMETER_ACKs sent (counted in `sent` too).
    pub perimeter_acks: u64,
}

impl SwarmCounters {
    /// Frames dropped for any reason (perimeter chunks: malformed or
    /// stale ones).
    pub fn rejected(&self) -> u64 {
        self.deframe.total_bad()
            + self.verify.dropped()
            + self.undecodable
            + self.out_of_range
            + self.own
            + self.perimeter.refused()
    }

    /// Frames the verifier accepted, each counted by what became of it:
    /// handed to the drone, stale, own, undecodable, out of range, or a
    /// perimeter chunk ([`PerimeterCounters::frames`]). Equal
    /// to `verify.accepted` always.
    pub fn accepted_accounted(&self) -> u64 {
        self.received
            + self.statuses
            + self.rosters
            + self.stale
            + self.own
            + self.undecodable
            + self.out_of_range
            + self.perimeter.frames()
    }
}

/// The fleet's size as every drone knows it from the mission: what the
/// indices a peer sends must stay within.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FleetShape {
    /// Followers in the fleet (follower indices `0..followers`).
    pub followers: u16,
    /// Sectors of each coalition, by coalition index.
    pub sectors: Vec<usize>,
}

/// An index from a peer outside the fleet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{message}.{field} is {value}, past the fleet's {limit}")]
pub struct OutOfFleet {
    /// Message name.
    pub message: &'static str,
    /// Field name.
    pub field: &'static str,
    /// The value received.
    pub value: u32,
    /// The first value past the fleet's (its count).
    pub limit: u32,
}

impl FleetShape {
    /// The shape of the fleet flying `inst`.
    pub fn of(inst: &Instance) -> FleetShape {
        FleetShape {
            followers: inst.scenario.followers.len().min(u16::MAX as usize) as u16,
            sectors: inst.coalitions.iter().map(|c| c.sectors.len()).collect(),
        }
    }

    /// Leaders (coalitions) in the fleet.
    pub fn leaders(&self) -> usize {
        self.sectors.len()
    }

    fn within(
        message: &'static str,
        field: &'static str,
        value: usize,
        limit: usize,
    ) -> Result<(), OutOfFleet> {
        if value < limit {
            Ok(())
        } else {
            Err(OutOfFleet {
                message,
                field,
                value: value.min(u32::MAX as usize) as u32,
                limit: limit.min(u32::MAX as usize) as u32,
            })
        }
    }

    fn node(&self, message: &'static str, addr: Addr) -> Result<(), OutOfFleet> {
        match addr {
            Addr::Leader(k) => Self::within(message, "leader", k as usize, self.leaders()),
            Addr::Follower(j) => {
                Self::within(message, "follower", j as usize, self.followers as usize)
            }
            Addr::Followers | Addr::Leaders => Ok(()),
        }
    }

    fn sector(&self, message: &'static str, leader: u16, sector: u8) -> Result<(), OutOfFleet> {
        let n = self.sectors.get(leader as usize).copied().unwrap_or(0);
        Self::within(message, "sector", sector as usize, n)
    }

    /// A negotiation message from a peer names only nodes and sectors of
    /// this fleet: its sender, the leader or follower it is about, the
    /// sector of that leader's coalition (a proposal: from 1 to the
    /// coalition's sectors, a replacement round proposing fewer).
    pub fn check(&self, r: &Received) -> Result<(), OutOfFleet> {
        let name = message_name(&r.msg);
        self.node(name, r.from)?;
        let leader = |k: u16| self.node(name, Addr::Leader(k));
        let follower = |j: u16| self.node(name, Addr::Follower(j));
        match r.msg {
            Message::Proposal(p) => {
                let n = self.sectors.get(p.leader as usize).copied().unwrap_or(0);
                if p.sectors == 0 {
                    return Err(OutOfFleet {
                        message: name,
                        field: "sectors",
                        value: 0,
                        limit: n as u32 + 1,
                    });
                }
                Self::within(name, "sectors", p.sectors as usize, n + 1)
            }
            Message::Response(m) if m.leader == ALL_LEADERS => Ok(()),
            Message::Response(m) => leader(m.leader),
            Message::Answer(m) => leader(m.leader),
            Message::Outbid(m) => leader(m.leader).and(self.sector(name, m.leader, m.sector)),
            Message::AssignAck(m) => leader(m.leader).and(self.sector(name, m.leader, m.sector)),
            Message::Bid(m) => follower(m.follower).and(self.sector(name, m.leader, m.sector)),
            Message::Assign(m) => follower(m.follower).and(self.sector(name, m.leader, m.sector)),
            Message::OutbidAck(m) => follower(m.follower),
        }
    }

    /// A roster names its coalition's sectors and followers of this fleet
    /// (by system id, in the numbering of `ids`), at most
    /// [`roster::ROSTER_CAPACITY`] of them.
    pub fn check_roster(&self, w: &FW_ROSTER_DATA, ids: &SwarmIds) -> Result<(), OutOfFleet> {
        let n = "FW_ROSTER";
        let k = w.coalition as usize;
        Self::within(n, "coalition", k, self.leaders())?;
        Self::within(n, "count", w.count as usize, roster::ROSTER_CAPACITY + 1)?;
        let first = ids.leaders as usize + 1;
        for i in 0..w.count as usize {
            let s = w.members[i] as usize;
            if s < first {
                return Err(OutOfFleet {
                    message: n,
                    field: "members",
                    value: s as u32,
                    limit: first as u32,
                });
            }
            Self::within(n, "members", s, first + self.followers as usize)?;
            Self::within(n, "sectors", w.sectors[i] as usize, self.sectors[k])?;
        }
        Ok(())
    }
}

fn message_name(m: &Message) -> &'static str {
    match m {
        Message::Proposal(_) => "FW_PROPOSAL",
        Message::Response(_) => "FW_RESPONSE",
        Message::Bid(_) => "FW_BID",
        Message::Answer(_) => "FW_ANSWER",
        Message::Outbid(_) => "FW_OUTBID",
        Message::OutbidAck(_) => "FW_OUTBID_ACK",
        Message::Assign(_) => "FW_ASSIGN",
        Message::AssignAck(_) => "FW_ASSIGN_ACK",
    }
}

/// Why a verified frame is not handed to the drone.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
enum Refused {
    #[error(transparent)]
    Decode(#[from] DecodeError),
    #[error(transparent)]
    Shape(#[from] OutOfFleet),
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
    shape: Option<FleetShape>,
    perimeters: Reassembler,
    acks: ack::Acks,
    rejects: rejects::Rejects,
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
            shape: None,
            perimeters: Reassembler::new(),
            acks: ack::Acks::default(),
            rejects: rejects::Rejects::default(),
        }
    }

    /// The endpoint refuses (and counts as out of range) what names a node
    /// or sector outside `shape`.
    pub fn with_shape(mut self, shape: FleetShape) -> SwarmEndpoint {
        self.shape = Some(shape);
        self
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
    /// What the drone holds and asks for ([`crate::drone::clearance`]) go
    /// with it.
    pub fn send_status(
        &mut self,
        s: &Status,
        clearance: &Clearance,
        inst: &Instance,
        now: f64,
        ts: Timestamp,
    ) {
        let mut w = status::to_wire(s, inst, &self.ids, now);
        status::put_reservations(
            &mut w,
            clearance.held(),
            clearance.pending(),
            &inst.scenario.origin,
        );
        self.queue(&SwarmMessage::FW_STATUS(w), ts);
    }

    /// Queue a roster as the leader of its coalition (this endpoint's
    /// numbering learns it first), signed at `ts`.
    pub fn send_roster(&mut self, r: &RosterMsg, ts: Timestamp) {
        self.ids.succeed(r.coalition as u16, self.sysid, r.epoch);
        let w = roster::to_wire(r, &self.ids);
        self.queue(&SwarmMessage::FW_ROSTER(w), ts);
    }

    /// Queue the FW_PERIMETER_ACKs due at `ts` (src/onboard/swarm/ack.rs).
    pub fn poll_acks(&mut self, ts: Timestamp) {
        for a in self.acks.due(&self.perimeters, ts) {
            self.counters.perimeter_acks += 1;
            self.queue(&SwarmMessage::FW_PERIMETER_ACK(a), ts);
        }
    }

    /// The last perimeter update this endpoint handed over.
    pub fn perimeter_held(&self) -> Option<u32> {
        self.perimeters.applied()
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
        let shape = self.shape.as_ref();
        let own = self.sysid;
        let perimeters = &mut self.perimeters;
        let acks = &mut self.acks;
        let rejects = &mut self.rejects;
        // The datagram is whole: `finish()` ends it (as `Verifier::feed`).
        self.deframer.push(datagram);
        self.deframer.finish();
        let mut verified = Vec::new();
        while let Some(frame) = self.deframer.next() {
            let Some(raw) = self.deframer.frame_bytes() else {
                continue;
            };
            match self.verifier.verify(raw, ts) {
                Ok(_) => verified.push(frame),
                Err(e) => {
                    // The source system of a MAVLink 2 frame: byte 5.
                    let source = raw.get(5).copied().unwrap_or(0);
                    rejects.rejected(own, source, ts, "swarm frame rejected", &e);
                }
            }
        }
        for (h, _, msg) in verified {
            {
                let source = h.system_id as u8;
                if source == own {
                    counters.own += 1;
                    continue;
                }
                // From anyone (an operator, the runner): the reassembler
                // counts what it refuses.
                if let (SwarmMessage::FW_PERIMETER(chunk), 1..) = (&msg, source) {
                    match perimeters.push(source, chunk) {
                        Ok(Some(p)) => {
                            acks.applied(source, p.update, ts);
                            got.push(SwarmIn::Perimeter {
                                update: p.update,
                                sender: source,
                                perimeter: p.perimeter,
                            })
                        }
                        Ok(None) | Err(ChunkRefused::Duplicate { .. }) => {
                            acks.heard(source, chunk.update, ts)
                        }
                        // The publisher resends what this drone holds (or
                        // has passed): it is told so.
                        Err(ChunkRefused::Stale { .. })
                            if perimeters.applied().is_some_and(|a| chunk.update <= a) =>
                        {
                            acks.heard(source, chunk.update, ts)
                        }
                        Err(e) => tracing::debug!(error = %e, "perimeter chunk dropped"),
                    }
                    continue;
                }
                match Self::admit(ids, shape, source, &msg) {
                    Ok(Some(item)) => {
                        match item {
                            SwarmIn::Negotiation(_) => counters.received += 1,
                            SwarmIn::Status { .. } => counters.statuses += 1,
                            SwarmIn::Roster { .. } => counters.rosters += 1,
                            // Counted by the reassembler (handled above).
                            SwarmIn::Perimeter { .. } => {}
                        }
                        got.push(item);
                    }
                    Ok(None) => counters.stale += 1,
                    Err(e) => {
                        match e {
                            Refused::Decode(DecodeError::OutOfRange { .. }) | Refused::Shape(_) => {
                                counters.out_of_range += 1
                            }
                            Refused::Decode(_) => counters.undecodable += 1,
                        }
                        rejects.rejected(own, source, ts, "swarm frame refused", &e);
                    }
                }
            }
        }
        got
    }

    /// What a verified frame from system `source` carries for the drone:
    /// `None` when it is stale or for nobody.
    fn admit(
        ids: &mut SwarmIds,
        shape: Option<&FleetShape>,
        source: u8,
        msg: &SwarmMessage,
    ) -> Result<Option<SwarmIn>, Refused> {
        if source == 0 {
            return Err(DecodeError::NoSource.into());
        }
        if let Some(r) = ids.decode(source, msg)? {
            if let Some(shape) = shape {
                shape.check(&r)?;
            }
            return Ok(Some(SwarmIn::Negotiation(r)));
        }
        Ok(match msg {
            SwarmMessage::FW_STATUS(st) => {
                // A failed leader's system speaks for nobody.
                let (Some(phase), Some(from)) = (status::phase_from(st.phase), ids.addr(source))
                else {
                    return Ok(None);
                };
                if let Some(shape) = shape {
                    shape.node("FW_STATUS", from)?;
                }
                let deg = |x: i32| x as f64 * 1e-7;
                let fix = |lat: i32, lon: i32| {
                    let (lat, lon) = (deg(lat), deg(lon));
                    ((lat, lon) != (0.0, 0.0)).then_some((lat, lon))
                };
                for (field, v, max) in [
                    ("lat", st.lat, 90.0),
                    ("lon", st.lon, 180.0),
                    ("sector_lat", st.sector_lat, 90.0),
                    ("sector_lon", st.sector_lon, 180.0),
                ] {
                    if deg(v).abs() > max {
                        return Err(DecodeError::OutOfRange {
                            message: "FW_STATUS",
                            field,
                            value: deg(v),
                            want: "a latitude within 90 and a longitude within 180 degrees",
                        }
                        .into());
                    }
                }
                Some(SwarmIn::Status {
                    from,
                    phase,
                    battery_s: (st.battery_remaining != u16::MAX)
                        .then_some(st.battery_remaining as f64),
                    station: (st.coalition != 255 && st.sector != 255)
                        .then_some((st.coalition as usize, st.sector as usize)),
                    position: fix(st.lat, st.lon)
                        .map(|(lat, lon)| (lat, lon, st.relative_alt as f64 * 1e-3)),
                    point: fix(st.sector_lat, st.sector_lon),
                    sysid: source,
                    wire: Box::new(st.clone()),
                })
            }
            SwarmMessage::FW_ROSTER(w) => {
                // Checked before the numbering learns from it.
                if let Some(shape) = shape {
                    shape.check_roster(w, ids)?;
                }
                // A leader sends its own coalition's roster, a successor (a
                // follower) the one it took over; never another leader's.
                let s = source as u16;
                if s <= ids.leaders && s != w.coalition as u16 + 1 {
                    return Err(DecodeError::WrongSender {
                        message: "FW_ROSTER",
                        source_system: source,
                        claimed: Addr::Leader(w.coalition as u16),
                    }
                    .into());
                }
                ids.succeed(w.coalition as u16, source, w.epoch)
                    .then(|| SwarmIn::Roster {
                        from: Addr::Leader(w.coalition as u16),
                        roster: roster::from_wire(w, ids),
                    })
            }
            // A negotiation message for a failed leader's system.
            _ => None,
        })
    }

    /// Counters so far.
    pub fn counters(&self) -> SwarmCounters {
        let mut c = self.counters;
        c.deframe = self.deframer.stats();
        c.verify = self.verifier.stats();
        c.perimeter = self.perimeters.counters();
        c
    }
}
