//! What the runner counts on the swarm: every frame the radio medium
//! carries, decoded with the swarm dialect: negotiation frames sent by
//! followers, and frames a leader addressed to a leader (the design says
//! there are none; the report shows the count). Rosters keep its numbering
//! current, so that a successor's frames count as its coalition leader's;
//! a frame to a drone that took the lead less than [`IN_FLIGHT_S`] before
//! was sent before its sender could have heard of it, and is not counted.
//! Where the sender's own numbering is at hand (the simulation, which sees
//! every companion, [`SwarmObserver::observe_sent`]), that is decided by
//! what the sender had heard: a leader's frame to a drone it did not know
//! to lead (the roster that said so lost in a burst) is counted apart,
//! [`SwarmObserver::to_unknown_leader`], not as leader-to-leader.
//! The identity each follower first announced (where its vehicle said it
//! was, the flight time its battery had) gives the instance the report's
//! optimum is solved on ([`SwarmObserver::as_reported`]).

use std::collections::BTreeMap;

use crate::coalition::instance::Instance;
use crate::coalition::protocol::messages::Response;
use crate::coalition::protocol::{Addr, Message};
use crate::link::dialect::{SwarmMessage, FW_STATUS_DATA};
use crate::link::swarm::SwarmIds;
use crate::link::Deframer;
use crate::model::Vec2;

/// Seconds after a drone's first roster during which frames addressed to
/// it as a follower count as in flight: the medium's longest latency plus
/// its transmit queue (`network.tx_queue_s`, 1 s) and a margin.
pub const IN_FLIGHT_S: f64 = 1.5;

/// Counters of the swarm traffic.
pub struct SwarmObserver {
    ids: SwarmIds,
    /// Negotiation frames sent by followers.
    pub follower_frames: u64,
    /// Negotiation frames sent by leaders.
    pub leader_frames: u64,
    /// Frames from a leader to a leader.
    pub leader_to_leader: u64,
    /// Frames from a leader to a drone that led a coalition by then, which
    /// its sender had not heard of ([`SwarmObserver::observe_sent`]).
    pub to_unknown_leader: u64,
    /// The first identity each follower announced, by follower index.
    identities: BTreeMap<u16, Response>,
    /// When each system id was first heard lead a coalition.
    took_lead: BTreeMap<u8, f64>,
}

impl SwarmObserver {
    /// An observer for a fleet numbered by `ids`.
    pub fn new(ids: SwarmIds) -> SwarmObserver {
        SwarmObserver {
            ids,
            follower_frames: 0,
            leader_frames: 0,
            leader_to_leader: 0,
            to_unknown_leader: 0,
            identities: BTreeMap::new(),
            took_lead: BTreeMap::new(),
        }
    }

    /// `to` leads a coalition since less than [`IN_FLIGHT_S`] before `now`.
    fn just_took_lead(&self, to: &Addr, now: f64) -> bool {
        let Ok(s) = self.ids.system_id(*to) else {
            return false;
        };
        self.took_lead
            .get(&s)
            .is_some_and(|&t| now - t < IN_FLIGHT_S)
    }

    /// How many followers announced their identity.
    pub fn identities_heard(&self) -> usize {
        self.identities.len()
    }

    /// `inst` with each follower as it announced itself: position and
    /// flight time from its vehicle (the leaders solved with these). A
    /// follower never heard from keeps its place in the numbering with no
    /// flight time, so that it is eligible nowhere: nobody knew where it was.
    pub fn as_reported(&self, inst: &Instance) -> Instance {
        let mut out = inst.clone();
        for f in &mut out.scenario.followers {
            match self.identities.get(&(f.id as u16)) {
                Some(r) => {
                    f.pos = Vec2::new(r.x_m as f64, r.y_m as f64);
                    f.flight_time_s = r.flight_time_s as f64;
                }
                None => f.flight_time_s = 0.0,
            }
        }
        out
    }

    /// One datagram off the medium at `now` (simulated seconds); the
    /// FW_STATUS reports in it, by source system.
    pub fn observe(&mut self, datagram: &[u8], now: f64) -> Vec<(u8, FW_STATUS_DATA)> {
        self.observe_with(datagram, now, None)
    }

    /// One datagram as its sender sends it at `now`, with the sender's own
    /// numbering `sender` (who it had heard lead): a frame from a leader to
    /// a leader that its sender numbered a follower is
    /// [`SwarmObserver::to_unknown_leader`].
    pub fn observe_sent(
        &mut self,
        datagram: &[u8],
        now: f64,
        sender: &SwarmIds,
    ) -> Vec<(u8, FW_STATUS_DATA)> {
        self.observe_with(datagram, now, Some(sender))
    }

    fn observe_with(
        &mut self,
        datagram: &[u8],
        now: f64,
        sender: Option<&SwarmIds>,
    ) -> Vec<(u8, FW_STATUS_DATA)> {
        let mut statuses = Vec::new();
        let mut d = Deframer::<SwarmMessage>::new();
        d.push(datagram);
        for (h, _, msg) in d.by_ref() {
            if let SwarmMessage::FW_STATUS(st) = msg {
                statuses.push((h.system_id as u8, st));
                continue;
            }
            if let SwarmMessage::FW_ROSTER(w) = &msg {
                if self
                    .ids
                    .succeed(w.coalition as u16, h.system_id as u8, w.epoch)
                {
                    self.took_lead.entry(h.system_id as u8).or_insert(now);
                }
                continue;
            }
            let Ok(Some(r)) = self.ids.decode(h.system_id as u8, &msg) else {
                continue;
            };
            if let (Addr::Follower(j), Message::Response(id)) = (r.from, &r.msg) {
                if id.follower == j {
                    self.identities.entry(j).or_insert(*id);
                }
            }
            let unknown_to_sender = sender.is_some_and(|ids| {
                self.ids
                    .system_id(r.to)
                    .is_ok_and(|s| matches!(ids.addr(s), Some(Addr::Follower(_))))
            });
            match (r.from, r.to) {
                // Its sender had not heard that its recipient leads now.
                (Addr::Leader(_), Addr::Leader(_)) if unknown_to_sender => {
                    self.to_unknown_leader += 1;
                    self.leader_frames += 1;
                }
                // In flight: sent before its sender could know.
                (Addr::Leader(_), Addr::Leader(_))
                    if sender.is_none() && self.just_took_lead(&r.to, now) =>
                {
                    self.leader_frames += 1;
                }
                (Addr::Leader(_), Addr::Leader(_)) => {
                    tracing::warn!(from = ?r.from, to = ?r.to, system = h.system_id, msg = ?r.msg, "a leader's frame to a leader");
                    self.leader_to_leader += 1;
                    self.leader_frames += 1;
                }
                (Addr::Leader(_), _) => self.leader_frames += 1,
                _ => self.follower_frames += 1,
            }
        }
        statuses
    }
}
